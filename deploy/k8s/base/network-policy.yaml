# Only lift's own pods may reach lift's pods (DDS discovery and data over
# UDP, unicast peers): nothing else in the cluster can publish into or read
# from a run. Egress stays open (the proposer may call an LLM server
# elsewhere). Needs a network plugin that enforces NetworkPolicy.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: lift-only-lift
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/part-of: lift
  policyTypes: [Ingress]
  ingress:
    - from:
        - podSelector:
            matchLabels:
              app.kubernetes.io/part-of: lift
