# SPDX-License-Identifier: Apache-2.0
# The pods' identity. meshadapt-server never calls the Kubernetes API, so no token is mounted (here and in
# the Deployment's pod spec) and no Role is bound.
apiVersion: v1
kind: ServiceAccount
metadata:
  name: meshadapt
  labels:
    app.kubernetes.io/name: meshadapt
automountServiceAccountToken: false
