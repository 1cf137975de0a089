# One shard of a pgrad sweep per index: pod i runs `pgrad sweep --shard auto`, which reads
# JOB_COMPLETION_INDEX (0-based) and PGRAD_SHARDS, so index i is shard i + 1 of 4. Keep
# completions, parallelism and PGRAD_SHARDS equal. A failed pod's index is retried (up to
# backoffLimitPerIndex times) and resumes its killed runs from their checkpoints.
apiVersion: batch/v1
kind: Job
metadata:
  name: pgrad-sweep
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimitPerIndex: 3
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: pgrad:latest
          env:
            - name: PGRAD_SHARDS
              value: "4"
          args:
            - sweep
            - --shard
            - auto
            - --jobs
            - "2"
            - --vectorise
            - auto
            - --quiet
            - --out
            - /results/sweep
            # The sweep itself: the same flags on every index.
            - --env
            - acrobot
            - --algo
            - actor-critic
            - --alpha-theta
            - 1e-3,3e-3
            - --alpha-w
            - 1e-3,3e-3
            - --fourier-order
            - "5,10"
            - --seeds
            - 0..10
          resources:
            requests:
              cpu: "2"
              memory: 4Gi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: pgrad-results
