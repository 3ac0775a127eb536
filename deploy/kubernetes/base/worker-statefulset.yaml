# Render workers: each pod is one agent named after the pod, so a restarted
# pod comes back under its old name.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: tessera-worker
  labels:
    app.kubernetes.io/name: tessera-worker
spec:
  serviceName: tessera-worker
  replicas: 3
  podManagementPolicy: Parallel
  selector:
    matchLabels:
      app.kubernetes.io/name: tessera-worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: tessera-worker
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
      containers:
        - name: worker
          image: tessera-worker
          # Peers and the server connect to this pod's render clients on
          # ports of their own choosing: the pod's address.
          args:
            - join
            - tcp://tessera-server:7000
            - --name
            - $(POD_NAME)
            - --advertise
            - $(POD_IP)
            - --pipes
            - "1"
            - --backend
            - osmesa
          env:
            - name: POD_NAME
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
            - name: POD_IP
              valueFrom:
                fieldRef:
                  fieldPath: status.podIP
            # The join token is all a worker holds: its keys derive from it.
            - name: TESSERA_JOIN_TOKEN
              valueFrom:
                secretKeyRef:
                  name: tessera-join
                  key: token
          resources:
            requests:
              cpu: "1"
              memory: 1Gi
          securityContext:
            allowPrivilegeEscalation: false
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            # The data sets, read-only: a folder each node holds
            # (deploy/fetch-data.sh there), or a ReadOnlyMany volume in an
            # overlay.
            - name: datasets
              mountPath: /var/cache/tessera/data
              readOnly: true
      volumes:
        - name: datasets
          hostPath:
            path: /var/cache/tessera/data
            type: Directory
