# The workers' stable network identity (tessera-worker-0.tessera-worker, ...);
# headless, as peers and the server reach each worker at its own address.
apiVersion: v1
kind: Service
metadata:
  name: tessera-worker
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: tessera-worker
