# A Monte Carlo study as a Kubernetes Indexed Job: pod I of `completions`
# runs shard I/K (JOB_COMPLETION_INDEX) and writes its part to the shared
# volume; merge-job.yaml, applied once this job has completed, merges them
# (kubectl wait --for=condition=complete job/esosmc-montecarlo).
# SHARDS must equal `completions`. The image holds the esosmc binary and the
# scenario (build one FROM a Rust image with `cargo install --path .`).
apiVersion: batch/v1
kind: Job
metadata:
  name: esosmc-montecarlo
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimit: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          image: esosmc:latest
          resources:
            requests: { cpu: "2" }
          env:
            - { name: SHARDS, value: "8" }
            - { name: SCENARIO, value: scenarios/study/case2_uncertain.toml }
            - { name: SAMPLES, value: "100000" }
            - { name: SEED, value: "1" }
            - { name: OUT, value: /results/montecarlo }
          command: ["/bin/sh", "-c"]
          args:
            - |
              set -eu
              # >>> esosmc shard
              "${ESOSMC:-esosmc}" montecarlo "$SCENARIO" --samples "$SAMPLES" --seed "$SEED" \
                  --shard "${JOB_COMPLETION_INDEX}/${SHARDS}" \
                  --out "$OUT/part-${JOB_COMPLETION_INDEX}"
              # <<< esosmc shard
          volumeMounts:
            - { name: results, mountPath: /results }
      volumes:
        - name: results
          persistentVolumeClaim: { claimName: esosmc-results }
