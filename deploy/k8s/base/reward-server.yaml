# Reward server shard 0 (reward_shards: 1 in run.textproto). For M shards,
# make this a StatefulSet like actor.yaml (the shard is the pod ordinal).
# The init container trains the embedded video-text model once into the
# run volume (skipped when the file exists).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: lift-reward
spec:
  replicas: 1
  strategy:
    type: Recreate
  selector:
    matchLabels:
      app.kubernetes.io/name: lift-reward
  template:
    metadata:
      labels:
        app.kubernetes.io/name: lift-reward
    spec:
      initContainers:
        - name: train-vlm
          image: lift
          securityContext:
            allowPrivilegeEscalation: false
            capabilities: {drop: [ALL]}
          command: [/bin/sh, -c]
          args:
            - test -f /runs/models/vlm.pt || (mkdir -p /runs/models &&
              /opt/lift/bin/lift-vlm train --config /etc/lift/run.textproto --out /runs/models/vlm.pt.partial &&
              mv /runs/models/vlm.pt.partial /runs/models/vlm.pt)
          volumeMounts:
            - {name: config, mountPath: /etc/lift}
            - {name: run, mountPath: /runs}
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile: {type: RuntimeDefault}
      containers:
        - name: reward
          image: lift
          command: [/opt/lift/bin/lift-reward]
          args: [--config, /etc/lift/run.textproto, --id, "0",
                 --set, run_dir=/runs/$(LIFT_RUN_ID), --set, run_id=$(LIFT_RUN_ID), --set, reward.model_path=/runs/models/vlm.pt]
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
            requests: {cpu: "2", memory: 2Gi}
          volumeMounts:
            - {name: config, mountPath: /etc/lift}
            - {name: run, mountPath: /runs}
      volumes:
        - name: config
          configMap: {name: lift-run-config}
        - name: run
          persistentVolumeClaim: {claimName: lift-run}
