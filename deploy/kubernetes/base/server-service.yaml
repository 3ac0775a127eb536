# Where workers join and clients reach the HTTP API.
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
