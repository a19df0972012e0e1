# SPDX-License-Identifier: Apache-2.0
# Three meshadapt-server replicas and a one-shot load test balancing over them, on one Docker host:
#   docker compose -f deploy/compose.yaml up --build --exit-code-from load
# The load service resolves the service name `meshadapt` to every replica (Docker's DNS) and spreads its
# calls round-robin, as a client does over the Kubernetes headless Service. Stop with
#   docker compose -f deploy/compose.yaml down      (SIGTERM: each replica drains, then exits)
name: meshadapt
services:
  meshadapt:
    build:
      context: ..
      dockerfile: deploy/docker/Dockerfile
    image: meshadapt:0.1.0
    deploy:
      replicas: 3
      resources:
        limits:
          cpus: "2"
          memory: 2G
    environment:
      MESHADAPT_WORKERS: "2"
      MESHADAPT_QUEUE: "2"
      MESHADAPT_MAX_CELLS: "4000000"
      MESHADAPT_MAX_MEMORY: 1536MiB
      MESHADAPT_GRACE_PERIOD: "45"
    # Host ports for the three replicas: gRPC 50051-50053, metrics 9464-9466.
    ports:
      - "50051-50053:50051"
      - "9464-9466:9464"
    # The image's HEALTHCHECK (`meshadapt health`) applies; the drain needs the grace period plus a margin.
    stop_grace_period: 50s
    read_only: true
    security_opt:
      - no-new-privileges:true

  load:
    image: meshadapt:0.1.0
    depends_on:
      meshadapt:
        condition: service_healthy
    entrypoint: ["meshadapt-load"]
    command:
      - --server=dns:///meshadapt:50051
      - --generate=quad:300x300
      - --concurrency=6
      - --requests=300
      - --timeout=60
    restart: "no"
    read_only: true
