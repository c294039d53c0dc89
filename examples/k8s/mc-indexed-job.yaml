# A nadir Monte Carlo as a Kubernetes Indexed Job: one shard per completion index
# (docs/outputs.md#sharded-campaigns), then a merge Job.
#
#   docker build -f examples/k8s/Dockerfile -t <registry>/nadir:0.1.0 .   # and push it
#   kubectl apply -f examples/k8s/mc-indexed-job.yaml
#   kubectl wait --for=condition=complete job/nadir-mc --timeout=2h   # (a failed Job: condition=failed)
#   kubectl apply -f examples/k8s/merge-job.yaml
#
# Pod K runs shard K of 4 (JOB_COMPLETION_INDEX, 0-based) into /campaign/shard-K on a
# shared volume; a pod that is retried resumes from its records (--resume).
apiVersion: batch/v1
kind: Job
metadata:
  name: nadir-mc
  labels:
    app.kubernetes.io/name: nadir
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimitPerIndex: 2
  maxFailedIndexes: 0
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: nadir:0.1.0
          command: ["/bin/sh", "-c"]
          args:
            - >-
              exec nadir mc --runs "$RUNS" --shard "$JOB_COMPLETION_INDEX/$SHARDS"
              --jobs 2 --out "/campaign/shard-$JOB_COMPLETION_INDEX" --resume --yes
          env:
            - name: RUNS
              value: "400"
            - name: SHARDS
              value: "4"
          resources:
            requests:
              cpu: "2"
              memory: 1Gi
            limits:
              memory: 2Gi
          volumeMounts:
            - name: campaign
              mountPath: /campaign
      volumes:
        - name: campaign
          persistentVolumeClaim:
            claimName: nadir-campaign
