# Actors: the replica count is the actor count (kustomization.yaml
# "replicas"). A StatefulSet rather than a Deployment because every actor
# needs a unique, dense id 0..N-1 (its shard is id mod reward_shards): the
# pod ordinal is that id. Pods start in parallel and need no volume: model,
# weights, tasks and embeddings arrive over DDS (transient-local).
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: lift-actor
spec:
  serviceName: lift-actor
  replicas: 2
  podManagementPolicy: Parallel
  selector:
    matchLabels:
      app.kubernetes.io/name: lift-actor
  template:
    metadata:
      labels:
        app.kubernetes.io/name: lift-actor
    spec:
      terminationGracePeriodSeconds: 15
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile: {type: RuntimeDefault}
      containers:
        - name: actor
          image: lift
          securityContext:
            allowPrivilegeEscalation: false
            capabilities: {drop: [ALL]}
          command: [/bin/sh, -c]
          # The ordinal from the pod name (lift-actor-7 -> 7); num_actors
          # must match the replica count (the overlay sets both).
          args:
            - exec /opt/lift/bin/lift-actor --config /etc/lift/run.textproto --id "${HOSTNAME##*-}"
              --set run_dir=/tmp/lift --set run_id="$LIFT_RUN_ID"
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
            requests: {cpu: "1", memory: 1Gi}
          volumeMounts:
            - {name: config, mountPath: /etc/lift}
      volumes:
        - name: config
          configMap: {name: lift-run-config}
