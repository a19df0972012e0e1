# syntax=docker/dockerfile:1
# SPDX-License-Identifier: Apache-2.0
# meshadapt container image: meshadapt-server as the entrypoint, plus the `meshadapt` CLI (health checks,
# one-off jobs) and `meshadapt-load`. Build from the repository root:
#   docker build -f deploy/docker/Dockerfile -t meshadapt:0.1.0 .
# The build stage runs the same two scripts CI runs on the host (tests/deploy/docker_build_stage_test.sh):
# deploy/install-deps.sh and deploy/docker/build-stage.sh, which also checks that the runtime stage's package
# list (runtime-packages.txt) is exactly what the executables link.

FROM debian:12 AS build
WORKDIR /src
# Dependencies first, in their own layer, so a source change does not reinstall them.
COPY deploy/install-deps.sh deploy/install-deps.sh
RUN bash deploy/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
RUN bash deploy/docker/build-stage.sh /opt/meshadapt

FROM debian:12-slim
# OCI annotations. VERSION is the CMake project version (the lint checks they agree); pass SOURCE_URL, the
# repository this image is built from: --build-arg SOURCE_URL="$(git remote get-url origin)".
ARG VERSION=0.1.0
ARG SOURCE_URL=unknown
LABEL org.opencontainers.image.title="meshadapt" \
      org.opencontainers.image.description="Localized conforming coarsening of all-quad and all-hex meshes as a gRPC service (meshadapt-server), with the meshadapt CLI and meshadapt-load" \
      org.opencontainers.image.version="${VERSION}" \
      org.opencontainers.image.licenses="Apache-2.0" \
      org.opencontainers.image.source="${SOURCE_URL}"
COPY deploy/docker/runtime-packages.txt /tmp/runtime-packages.txt
# Versions are the Debian 12 archive's (its point releases keep the sonames the build stage linked).
RUN apt-get update \
 && apt-get install -y -qq --no-install-recommends $(sed -e 's/#.*//' /tmp/runtime-packages.txt) \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages.txt \
 && useradd --system --uid 10001 --user-group --no-create-home --shell /usr/sbin/nologin meshadapt
COPY --from=build /opt/meshadapt/bin/ /usr/local/bin/

# Every server flag can be set as MESHADAPT_<FLAG> (see docs/service.md, "Flags"); these are the image's
# defaults, and the Kubernetes ConfigMap (deploy/k8s/kustomization.yaml) overrides them.
ENV MESHADAPT_LISTEN=0.0.0.0:50051 \
    MESHADAPT_METRICS_LISTEN=0.0.0.0:9464 \
    MESHADAPT_LOG_FORMAT=json \
    MESHADAPT_GRACE_PERIOD=45
EXPOSE 50051 9464
USER 10001:10001
# grpc.health.v1 on the gRPC port: exit 0 when SERVING (1 while draining). A server moved to another port
# (MESHADAPT_LISTEN) or given TLS needs its own check: `meshadapt health --server ... --tls-ca ...`. Failures
# in the first 10 s (the server starting) do not count against the retries.
HEALTHCHECK --start-period=10s --interval=10s --timeout=3s --retries=3 \
  CMD ["meshadapt", "health", "--server", "127.0.0.1:50051", "--timeout", "2"]
# SIGTERM drains (health NOT_SERVING, new calls UNAVAILABLE, open calls get MESHADAPT_GRACE_PERIOD seconds).
STOPSIGNAL SIGTERM
ENTRYPOINT ["meshadapt-server"]
