# lift on Kubernetes with DDS Security: the base plus one Secret per role
# (its identity, the signed governance and permissions, its Cyclone security
# section) mounted at /etc/lift-security in that role's pods. Make the files
# first, into this directory (security/ is git-ignored; security/ca/ holds
# the CA key and is not put in any Secret):
#   ./deploy/lift config --security deploy/k8s/secure/security --domain 0
#   kubectl apply -k deploy/k8s/secure
# Re-running config --security (new keys with --renew, a new CA with
# --new-ca, a revocation with --revoke NAME) changes the Secrets' names (hash
# suffix): apply rolls every pod.
# See docs/reliability.md ("Security") and docs/deployment.md.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: lift
resources:
  - ../base
secretGenerator:
  - name: lift-dds-learner
    files:
      - security/learner/ca.pem
      - security/learner/cert.pem
      - security/learner/key.pem
      - security/learner/crl.pem
      - security/learner/governance.p7s
      - security/learner/permissions.p7s
      - security/learner/cyclonedds.xml
  - name: lift-dds-proposer
    files:
      - security/proposer/ca.pem
      - security/proposer/cert.pem
      - security/proposer/key.pem
      - security/proposer/crl.pem
      - security/proposer/governance.p7s
      - security/proposer/permissions.p7s
      - security/proposer/cyclonedds.xml
  - name: lift-dds-reward
    files:
      - security/reward/ca.pem
      - security/reward/cert.pem
      - security/reward/key.pem
      - security/reward/crl.pem
      - security/reward/governance.p7s
      - security/reward/permissions.p7s
      - security/reward/cyclonedds.xml
  - name: lift-dds-actor
    files:
      - security/actor/ca.pem
      - security/actor/cert.pem
      - security/actor/key.pem
      - security/actor/crl.pem
      - security/actor/governance.p7s
      - security/actor/permissions.p7s
      - security/actor/cyclonedds.xml
  - name: lift-dds-monitor
    files:
      - security/monitor/ca.pem
      - security/monitor/cert.pem
      - security/monitor/key.pem
      - security/monitor/crl.pem
      - security/monitor/governance.p7s
      - security/monitor/permissions.p7s
      - security/monitor/cyclonedds.xml
patches:
  - path: security-patch.yaml
