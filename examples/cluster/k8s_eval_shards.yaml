# A large evaluation in shards as a Kubernetes Indexed Job: each of the 8 pods plays one block of
# the trials (--shards 8 reads JOB_COMPLETION_INDEX, which Kubernetes sets in every pod of an
# Indexed Job) into a shared volume; then, once the Job has completed,
#
#   kubectl apply -f examples/cluster/k8s_eval_shards.yaml
#   kubectl wait --for=condition=complete job/soccer-eval --timeout=2h
#   kubectl run soccer-merge --rm -i --restart=Never --image=soccer-engine:latest \
#       --overrides='{"spec":{"volumes":[{"name":"runs","persistentVolumeClaim":{"claimName":"soccer-runs"}}],
#                    "containers":[{"name":"merge","image":"soccer-engine:latest",
#                    "volumeMounts":[{"name":"runs","mountPath":"/runs"}],
#                    "command":["sh","-c","engine merge /runs/shards/*.csv --out /runs/eval_200.csv"]}]}}'
#
# The image is the repository with the engine built on PATH (cargo build --release), run from
# the repository root; the claim `soccer-runs` is any ReadWriteMany volume.
apiVersion: batch/v1
kind: Job
metadata:
  name: soccer-eval
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      volumes:
        - name: runs
          persistentVolumeClaim:
            claimName: soccer-runs
      containers:
        - name: eval
          image: soccer-engine:latest
          resources:
            requests:
              cpu: "2"
              memory: 2Gi
          volumeMounts:
            - name: runs
              mountPath: /runs
          command:
            - sh
            - -c
            - >-
              mkdir -p /runs/shards &&
              engine eval scenarios/eval_200.ron --policy policies/walk_prior.bin
              --time-limit 30 --shards 8 --out /runs/shards/$JOB_COMPLETION_INDEX.csv
