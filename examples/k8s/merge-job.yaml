# Merge the shards of examples/k8s/mc-indexed-job.yaml into /campaign/merged (mc_summary.json,
# mc_runs.csv). Missing or duplicated runs are named and the pod fails (exit 2).
apiVersion: batch/v1
kind: Job
metadata:
  name: nadir-merge
  labels:
    app.kubernetes.io/name: nadir
spec:
  backoffLimit: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: nadir:0.1.0
          command: ["/bin/sh", "-c"]
          args:
            - exec nadir merge /campaign/shard-* --out /campaign/merged
          volumeMounts:
            - name: campaign
              mountPath: /campaign
      volumes:
        - name: campaign
          persistentVolumeClaim:
            claimName: nadir-campaign
