apiVersion: apps/v1
kind: Deployment
metadata:
  name: lift-proposer
spec:
  replicas: 1
  strategy:
    type: Recreate
  selector:
    matchLabels:
      app.kubernetes.io/name: lift-proposer
  template:
    metadata:
      labels:
        app.kubernetes.io/name: lift-proposer
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile: {type: RuntimeDefault}
      containers:
        - name: proposer
          image: lift
          securityContext:
            allowPrivilegeEscalation: false
            capabilities: {drop: [ALL]}
          command: [/opt/lift/bin/lift-proposer]
          args: [--config, /etc/lift/run.textproto,
                 --set, run_dir=/runs/$(LIFT_RUN_ID), --set, run_id=$(LIFT_RUN_ID)]
          env:
            - name: LIFT_RUN_ID
              valueFrom:
                configMapKeyRef: {name: lift-run-id, key: run_id}
            # The Cyclone config (the secure overlay appends its security section).
            - name: CYCLONEDDS_URI
              value: file:///etc/lift/cyclonedds.xml
            # The LLM server's key (proposer.openai.api_key_env), from a Secret
            # the operator creates: kubectl -n lift create secret generic
            # lift-llm --from-literal=api-key=...  (optional: none, no key).
            - name: OPENAI_API_KEY
              valueFrom:
                secretKeyRef: {name: lift-llm, key: api-key, optional: true}
            - name: OPENBLAS_NUM_THREADS
              value: "1"
            - name: LIFT_LOG_LEVEL
              value: info
          resources:
            requests: {cpu: 500m, memory: 512Mi}
          volumeMounts:
            - {name: config, mountPath: /etc/lift}
            - {name: run, mountPath: /runs}
      volumes:
        - name: config
          configMap: {name: lift-run-config}
        - name: run
          persistentVolumeClaim: {claimName: lift-run}
