# SPDX-License-Identifier: Apache-2.0
# meshadapt-server pods. Replicas are the HorizontalPodAutoscaler's (hpa.yaml: 3 to 12), so none are set here.
#
# Memory sizing, from the peak RSS measured on the server (VmHWM, 2-core development machine, docs/deployment.md
# "Sizing"): idle 18 MB; one coarsening of a 1M-cell quad mesh 255 MB above idle (the server's estimate,
# 6 x the 44 MB of mesh arrays, is 264 MB); one 1M-cell hex mesh 317 MB (estimate 364 MB); 4 admitted 1M-quad
# requests on 2 workers 687 MB in all (estimate 1056 MB). The estimate is an upper bound on what a request
# holds, so the admission budget MESHADAPT_MAX_MEMORY (kustomization.yaml: 1536 MiB, which admits one request of up to
# MESHADAPT_MAX_CELLS = 4M cells, hex or quad) plus 512 MiB for the idle server, gRPC buffers (4 MiB
# messages) and allocator slack is the limit: 2 GiB. Requests equal limits (Guaranteed QoS): a pod is never
# OOM-killed for a neighbour's burst, and requests over the budget are refused (RESOURCE_EXHAUSTED), not
# swapped or killed. The default budget, half the RAM, would read the node's RAM, not the limit.
# CPU: one worker per requested core (MESHADAPT_WORKERS=2); the core is CPU-bound, so the HPA scales on it.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: meshadapt
  labels:
    app.kubernetes.io/name: meshadapt
spec:
  selector:
    matchLabels:
      app.kubernetes.io/name: meshadapt
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxSurge: 1
      maxUnavailable: 0
  template:
    metadata:
      labels:
        app.kubernetes.io/name: meshadapt
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
        prometheus.io/path: /metrics
    spec:
      # preStop (5 s) + the server's drain (MESHADAPT_GRACE_PERIOD = 45 s) + 10 s to close: SIGKILL only
      # comes after the server has let every open request finish or stopped it with UNAVAILABLE.
      terminationGracePeriodSeconds: 60
      # The pods need no Kubernetes API access: their own ServiceAccount, without a token mounted.
      serviceAccountName: meshadapt
      automountServiceAccountToken: false
      # Replicas on different nodes where the cluster has them (a node's loss takes one replica, not all);
      # ScheduleAnyway, so a small cluster still runs every replica the HPA asks for.
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: meshadapt
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: meshadapt
          image: meshadapt
          imagePullPolicy: IfNotPresent
          envFrom:
            - configMapRef:
                name: meshadapt-flags
          ports:
            - name: grpc
              containerPort: 50051
            - name: metrics
              containerPort: 9464
          resources:
            requests:
              cpu: "2"
              memory: 2Gi
            limits:
              cpu: "2"
              memory: 2Gi
          # Native gRPC probes (Kubernetes >= 1.24) on grpc.health.v1. Readiness fails as soon as a drain
          # starts (health NOT_SERVING), which takes the pod out of the headless Service's DNS answer.
          startupProbe:
            grpc:
              port: 50051
            periodSeconds: 1
            failureThreshold: 30
          readinessProbe:
            grpc:
              port: 50051
            periodSeconds: 5
            failureThreshold: 1
          # Restarts a server that stops answering. 6 x 10 s >= terminationGracePeriodSeconds, so a drain's
          # NOT_SERVING can never get the container killed before its open requests finish.
          livenessProbe:
            grpc:
              port: 50051
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 6
          lifecycle:
            # Endpoints and DNS caches take a moment to drop a terminating pod; it keeps serving meanwhile,
            # then SIGTERM starts the drain.
            preStop:
              exec:
                command: ["sleep", "5"]
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
