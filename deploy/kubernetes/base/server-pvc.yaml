# The server's state (SQLite): sessions, applications, keys, reservations.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: tessera-server-data
spec:
  accessModes:
    - ReadWriteOnce
  resources:
    requests:
      storage: 1Gi
