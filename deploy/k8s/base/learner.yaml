# The learner: one replica (Recreate: never two learners of one run).
# Restarted by Kubernetes after a crash; --resume continues from the last
# checkpoint in the run volume (a fresh run starts from scratch).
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
      containers:
        - name: learner
          image: lift
          command: [/opt/lift/bin/lift-learner]
          args: [--config, /etc/lift/run.textproto, --resume,
                 --set, run_dir=/runs/lift, --set, dds.cyclone_config=/etc/lift/cyclonedds.xml]
          env:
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
