# The run directory of the head (checkpoints, metrics, logs, the trained
# video-text model). Actors need none: they get model, weights and tasks
# over DDS.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: lift-run
spec:
  accessModes: [ReadWriteOnce]
  resources:
    requests:
      storage: 20Gi
