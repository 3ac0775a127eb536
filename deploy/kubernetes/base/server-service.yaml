# Where workers join and clients reach the API, over HTTP and gRPC.
apiVersion: v1
kind: Service
metadata:
  name: tessera-server
spec:
  selector:
    app.kubernetes.io/name: tessera-server
  ports:
    - name: workers
      port: 7000
      targetPort: workers
    - name: http
      port: 8080
      targetPort: http
    - name: grpc
      port: 9090
      targetPort: grpc
