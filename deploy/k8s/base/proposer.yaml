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
      containers:
        - name: proposer
          image: lift
          command: [/opt/lift/bin/lift-proposer]
          args: [--config, /etc/lift/run.textproto,
                 --set, run_dir=/runs/lift, --set, dds.cyclone_config=/etc/lift/cyclonedds.xml]
          env:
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
