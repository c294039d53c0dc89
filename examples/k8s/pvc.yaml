# The shared volume the shards and the merge write to (ReadWriteMany: pods on several nodes).
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: nadir-campaign
spec:
  accessModes: ["ReadWriteMany"]
  resources:
    requests:
      storage: 1Gi
