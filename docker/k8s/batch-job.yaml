# One batch rendered across K pods: pod i renders every K-th frame from frame i
# (`terrell batch --shard $JOB_COMPLETION_INDEX/K`) into a shared volume. A rescheduled pod
# skips the frames already written, so retries render nothing twice. Put the batch JSON (the
# POST /v1/batches body) and, if it names files, the scene in the ConfigMap / volume first:
#   kubectl create configmap terrell-batch --from-file=batch.json --from-file=scene.glb
apiVersion: batch/v1
kind: Job
metadata:
  name: terrell-batch
spec:
  completionMode: Indexed
  completions: 8      # K
  parallelism: 8
  backoffLimitPerIndex: 3
  template:
    spec:
      restartPolicy: Never
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        fsGroup: 10001
      containers:
        - name: shard
          image: registry.example.com/terrell:0.1.0
          args: ["batch", "/batch/batch.json", "--scene", "/batch/scene.glb",
                 "--out", "/frames", "--shard", "$(JOB_COMPLETION_INDEX)/8"]
          env:
            - {name: LP_NUM_THREADS, value: "2"}
            - name: JOB_COMPLETION_INDEX
              valueFrom:
                fieldRef:
                  fieldPath: metadata.annotations['batch.kubernetes.io/job-completion-index']
          resources:
            requests: {cpu: "2", memory: 1Gi}
            limits: {cpu: "2", memory: 4Gi}
          volumeMounts:
            - {name: batch, mountPath: /batch, readOnly: true}
            - {name: frames, mountPath: /frames}
      volumes:
        - name: batch
          configMap: {name: terrell-batch}
        - name: frames
          persistentVolumeClaim: {claimName: terrell-frames}
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: terrell-frames
spec:
  accessModes: [ReadWriteMany]
  resources:
    requests: {storage: 20Gi}
