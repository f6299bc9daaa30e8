# lift on Kubernetes: kustomize base (kubectl apply -k deploy/k8s/base).
# Scaling actors = the one number under `replicas:` below (lift-actor).
# An overlay changes the image, the run config and the counts; see
# docs/deployment.md.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: lift
labels:
  - pairs:
      app.kubernetes.io/part-of: lift
    includeSelectors: false
resources:
  - namespace.yaml
  - head-services.yaml
  - run-volume.yaml
  - learner.yaml
  - proposer.yaml
  - reward-server.yaml
  - actor.yaml
  - network-policy.yaml
configMapGenerator:
  # The run id of every pod (overrides run.textproto's) and its run dir
  # /runs/<run id>: change it here to start a new run.
  - name: lift-run-id
    literals:
      - run_id=k8s
  - name: lift-run-config
    files:
      - run.textproto
      - cyclonedds.xml
images:
  - name: lift
    newName: lift
    newTag: 0.1.0
replicas:
  - name: lift-actor
    count: 2
