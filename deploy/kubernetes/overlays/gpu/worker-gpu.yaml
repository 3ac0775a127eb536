# Where the NVIDIA runtime is not the nodes' default, the pods also need its
# RuntimeClass (spec.template.spec.runtimeClassName: nvidia).
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: tessera-worker
spec:
  template:
    spec:
      tolerations:
        - key: nvidia.com/gpu
          operator: Exists
          effect: NoSchedule
      containers:
        - name: worker
          env:
            # The driver's EGL and OpenGL libraries, not only CUDA's.
            - name: NVIDIA_DRIVER_CAPABILITIES
              value: graphics,utility
          resources:
            limits:
              nvidia.com/gpu: 1
