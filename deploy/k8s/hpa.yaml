# SPDX-License-Identifier: Apache-2.0
# Coarsening is CPU-bound (one worker thread per requested CPU), so CPU utilisation tracks load. Scale-down
# is slow: a removed pod drains for up to the grace period, and clients re-resolve DNS lazily.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: meshadapt
  labels:
    app.kubernetes.io/name: meshadapt
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: meshadapt
  minReplicas: 3
  maxReplicas: 12
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleDown:
      stabilizationWindowSeconds: 300
      policies:
        - type: Pods
          value: 1
          periodSeconds: 60
