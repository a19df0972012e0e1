# SPDX-License-Identifier: Apache-2.0
# Headless: DNS returns one A record per ready pod, so a gRPC client with round_robin opens a connection to
# every replica and spreads calls over them (a ClusterIP would pin each long-lived HTTP/2 connection, and so
# all of a client's calls, to one pod). A pod leaves the answer when its readiness probe fails, which is the
# first thing a drain does.
apiVersion: v1
kind: Service
metadata:
  name: meshadapt
  labels:
    app.kubernetes.io/name: meshadapt
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: meshadapt
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      appProtocol: grpc
    - name: metrics
      port: 9464
      targetPort: metrics
