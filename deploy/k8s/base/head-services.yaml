# Headless Services: their DNS names resolve to the pod IPs themselves
# (no NAT), which DDS needs because participants announce their own
# addresses. They are the unicast peers in cyclonedds.xml; actors and other
# late joiners are learnt from their discovery messages. Ports: 7410-7443
# (domain 0, participant indices 0..16), see docs/deployment.md.
apiVersion: v1
kind: Service
metadata:
  name: lift-learner
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: lift-learner
  ports:
    - name: dds
      protocol: UDP
      port: 7410
---
apiVersion: v1
kind: Service
metadata:
  name: lift-proposer
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: lift-proposer
  ports:
    - name: dds
      protocol: UDP
      port: 7410
---
apiVersion: v1
kind: Service
metadata:
  name: lift-reward
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: lift-reward
  ports:
    - name: dds
      protocol: UDP
      port: 7410
---
# Stable DNS names for actor pods (lift-actor-0.lift-actor, ...).
apiVersion: v1
kind: Service
metadata:
  name: lift-actor
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: lift-actor
  ports:
    - name: dds
      protocol: UDP
      port: 7410
