apiVersion: apps/v1
kind: Deployment
metadata:
  name: tessera-server
  labels:
    app.kubernetes.io/name: tessera-server
spec:
  # One writer of the SQLite volume: the old pod stops before the new starts.
  replicas: 1
  strategy:
    type: Recreate
  selector:
    matchLabels:
      app.kubernetes.io/name: tessera-server
  template:
    metadata:
      labels:
        app.kubernetes.io/name: tessera-server
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
      containers:
        - name: server
          image: tessera-server
          # Render clients send final images straight to this pod, on a port
          # of its own choosing: the pod's address, not the Service's.
          args:
            - --workers
            - tcp://0.0.0.0:7000
            - --advertise
            - $(POD_IP)
            - --listen
            - 0.0.0.0:8080
            - --grpc-listen
            - 0.0.0.0:9090
            - --data
            - /var/lib/tessera
          env:
            - name: POD_IP
              valueFrom:
                fieldRef:
                  fieldPath: status.podIP
            - name: TESSERA_ADMIN_TOKEN
              valueFrom:
                secretKeyRef:
                  name: tessera-admin
                  key: token
            - name: TESSERA_JOIN_TOKEN
              valueFrom:
                secretKeyRef:
                  name: tessera-join
                  key: token
          ports:
            - name: workers
              containerPort: 7000
            - name: http
              containerPort: 8080
            - name: grpc
              containerPort: 9090
          readinessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 5
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 10
            failureThreshold: 3
          resources:
            requests:
              cpu: 500m
              memory: 256Mi
          securityContext:
            allowPrivilegeEscalation: false
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: data
              mountPath: /var/lib/tessera
            # The data sets, read-only: a folder each node holds
            # (deploy/fetch-data.sh there), or a ReadOnlyMany volume in an
            # overlay.
            - name: datasets
              mountPath: /var/cache/tessera/data
              readOnly: true
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: tessera-server-data
        - name: datasets
          hostPath:
            path: /var/cache/tessera/data
            type: Directory
