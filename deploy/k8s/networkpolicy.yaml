# SPDX-License-Identifier: Apache-2.0
# Ingress to the pods only on the gRPC port (clients; the kubelet's gRPC probes use it too) and the metrics
# port (Prometheus); everything else is dropped. Clients may be anywhere in the cluster, so any peer may
# reach those two ports: narrow each rule with `from` to your clients' and Prometheus' namespaces if you can.
# Egress is not restricted (the server opens no connections).
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: meshadapt
  labels:
    app.kubernetes.io/name: meshadapt
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: meshadapt
  policyTypes:
    - Ingress
  ingress:
    - ports:
        - port: grpc
          protocol: TCP
        - port: metrics
          protocol: TCP
