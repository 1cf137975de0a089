# The table of the shared sweep folder, once every index of pgrad-sweep has completed
# (submit.sh applies it after `kubectl wait`; Jobs have no dependency of their own).
apiVersion: batch/v1
kind: Job
metadata:
  name: pgrad-table
spec:
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: table
          image: pgrad:latest
          args: [table, /results/sweep, --out, /results/sweep]
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: pgrad-results
