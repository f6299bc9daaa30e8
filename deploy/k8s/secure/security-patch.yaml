# Each role's pods: its Secret at /etc/lift-security and the Cyclone config
# followed by that security section (Cyclone merges a comma-separated list).
# The learner's pod also holds the monitor identity, for
#   kubectl -n lift exec deploy/lift-learner -- env LIFT_DDS_SECURITY=/etc/lift-monitor-security \
#     CYCLONEDDS_URI=file:///etc/lift/cyclonedds.xml,file:///etc/lift-monitor-security/cyclonedds.xml \
#     /opt/lift/bin/lift-monitor --run-id k8s status
apiVersion: apps/v1
kind: Deployment
metadata:
  name: lift-learner
spec:
  template:
    spec:
      containers:
        - name: learner
          env:
            - name: CYCLONEDDS_URI
              value: file:///etc/lift/cyclonedds.xml,file:///etc/lift-security/cyclonedds.xml
            - name: LIFT_DDS_SECURITY
              value: /etc/lift-security
          volumeMounts:
            - {name: dds-security, mountPath: /etc/lift-security, readOnly: true}
            - {name: dds-security-monitor, mountPath: /etc/lift-monitor-security, readOnly: true}
      volumes:
        - name: dds-security
          secret: {secretName: lift-dds-learner, defaultMode: 0440}
        - name: dds-security-monitor
          secret: {secretName: lift-dds-monitor, defaultMode: 0440}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: lift-proposer
spec:
  template:
    spec:
      containers:
        - name: proposer
          env:
            - name: CYCLONEDDS_URI
              value: file:///etc/lift/cyclonedds.xml,file:///etc/lift-security/cyclonedds.xml
            - name: LIFT_DDS_SECURITY
              value: /etc/lift-security
          volumeMounts:
            - {name: dds-security, mountPath: /etc/lift-security, readOnly: true}
      volumes:
        - name: dds-security
          secret: {secretName: lift-dds-proposer, defaultMode: 0440}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: lift-reward
spec:
  template:
    spec:
      containers:
        - name: reward
          env:
            - name: CYCLONEDDS_URI
              value: file:///etc/lift/cyclonedds.xml,file:///etc/lift-security/cyclonedds.xml
            - name: LIFT_DDS_SECURITY
              value: /etc/lift-security
          volumeMounts:
            - {name: dds-security, mountPath: /etc/lift-security, readOnly: true}
      volumes:
        - name: dds-security
          secret: {secretName: lift-dds-reward, defaultMode: 0440}
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: lift-actor
spec:
  template:
    spec:
      containers:
        - name: actor
          env:
            - name: CYCLONEDDS_URI
              value: file:///etc/lift/cyclonedds.xml,file:///etc/lift-security/cyclonedds.xml
            - name: LIFT_DDS_SECURITY
              value: /etc/lift-security
          volumeMounts:
            - {name: dds-security, mountPath: /etc/lift-security, readOnly: true}
      volumes:
        - name: dds-security
          secret: {secretName: lift-dds-actor, defaultMode: 0440}
