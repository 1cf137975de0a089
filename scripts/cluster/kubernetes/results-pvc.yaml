# The shared sweep folder: every shard's pod mounts it (ReadWriteMany, e.g. NFS or CephFS).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: pgrad-results
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 10Gi
