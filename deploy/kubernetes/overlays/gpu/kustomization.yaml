# Workers on GPU nodes: one GPU each, rendered through EGL, which the NVIDIA
# device plugin's container runtime points at the GPU's driver.
#
#   kubectl apply -k deploy/kubernetes/overlays/gpu
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - ../../base
patches:
  - path: worker-gpu.yaml
  # The backend is the base's last argument; the test op makes the build
  # fail, not switch another argument, if the base's arguments move.
  - target:
      kind: StatefulSet
      name: tessera-worker
    patch: |-
      - op: test
        path: /spec/template/spec/containers/0/args/8
        value: --backend
      - op: replace
        path: /spec/template/spec/containers/0/args/9
        value: egl
