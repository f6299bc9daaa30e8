# The learner: one replica (Recreate: never two learners of one run).
# Restarted by Kubernetes after a crash; --resume continues from the last
# checkpoint of this run: its run dir is /runs/<run id> (the lift-run-id
# ConfigMap), so a new run id starts from scratch instead of resuming
# another run's checkpoint.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: lift-learner
spec:
  replicas: 1
  strategy:
    type: Recreate
  selector:
    matchLabels:
      app.kubernetes.io/name: lift-learner
  template:
    metadata:
      labels:
        app.kubernetes.io/name: lift-learner
    spec:
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile: {type: RuntimeDefault}
      containers:
        - name: learner
          image: lift
          securityContext:
            allowPrivilegeEscalation: false
            capabilities: {drop: [ALL]}
          command: [/opt/lift/bin/lift-learner]
          args: [--config, /etc/lift/run.textproto, --resume,
                 --set, run_dir=/runs/$(LIFT_RUN_ID), --set, run_id=$(LIFT_RUN_ID)]
          env:
            - name: LIFT_RUN_ID
              valueFrom:
                configMapKeyRef: {name: lift-run-id, key: run_id}
            # The Cyclone config (the secure overlay appends its security section).
            - name: CYCLONEDDS_URI
              value: file:///etc/lift/cyclonedds.xml
            - name: OPENBLAS_NUM_THREADS
              value: "1"
            - name: LIFT_LOG_LEVEL
              value: info
          resources:
            requests: {cpu: "2", memory: 4Gi}
          volumeMounts:
            - {name: config, mountPath: /etc/lift}
            - {name: run, mountPath: /runs}
      volumes:
        - name: config
          configMap: {name: lift-run-config}
        - name: run
          persistentVolumeClaim: {claimName: lift-run}
