# Merges the parts of montecarlo-job.yaml into /results/montecarlo/merged:
# the files of the unsharded run, byte for byte.
apiVersion: batch/v1
kind: Job
metadata:
  name: esosmc-merge
spec:
  backoffLimit: 1
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: merge
          image: esosmc:latest
          env:
            - { name: OUT, value: /results/montecarlo }
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -eu
              # >>> esosmc merge
              "${ESOSMC:-esosmc}" merge "$OUT"/part-* --out "$OUT/merged"
              # <<< esosmc merge
          volumeMounts:
            - { name: results, mountPath: /results }
      volumes:
        - name: results
          persistentVolumeClaim: { claimName: esosmc-results }
