# Fit a fleet of sessions as a Kubernetes Indexed Job: pod i fits its share of the manifest
# (every N-th session, N = completions) into /data/results, skipping sessions already fitted
# by the same software version. Reduce afterwards with
#   imurig-analyze report /data/results/report-inputs --out /data/report
# The image needs imurig-analyze on its PATH (`cargo install --locked --path analyze`); the
# volume holds the manifest, the sessions and the results.
apiVersion: batch/v1
kind: Job
metadata:
  name: imurig-fit
spec:
  completionMode: Indexed
  completions: 16        # N: the shard count (keep equal to --shard env/N below)
  parallelism: 16
  backoffLimit: 3        # a retried pod skips the sessions it already finished
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: fit
          image: ghcr.io/example/imurig:latest   # your image with imurig-analyze
          command: ["imurig-analyze", "fit", "--manifest", "/data/fleet.txt",
                    "--shard", "env/16", "--out", "/data/results", "--jobs", "2"]
          # JOB_COMPLETION_INDEX is set by Kubernetes for Indexed Jobs.
          resources:
            requests: {cpu: "2", memory: 1Gi}
            limits: {memory: 2Gi}
          volumeMounts:
            - {name: data, mountPath: /data}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: imurig-data}
