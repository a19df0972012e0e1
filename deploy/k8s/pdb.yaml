# SPDX-License-Identifier: Apache-2.0
# Voluntary disruptions (node drains, upgrades) take one pod at a time; each drains before it goes.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: meshadapt
  labels:
    app.kubernetes.io/name: meshadapt
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: meshadapt
