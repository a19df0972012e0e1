#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# The long-lived client of scale_out_test.sh: ONE gRPC channel for its whole life, round_robin over what
# the dns resolver returns, calling MeshAdaptService/GetServerInfo every 20 ms until STOP_FILE exists (or
# 30 s pass). gRPC resolves the name when the channel starts and again only when a connection is lost
# (a GOAWAY included), as any gRPC client does; the one setting changed is the minimum time between
# resolutions (default 30 s; a production client sees connections age out after minutes, not seconds).
# Prints one JSON line at the end: {"ok": N, "failed": N, "errors": {...}}.
#   long_lived_client.py TARGET STOP_FILE          (TARGET: dns://DNS_HOST:PORT/NAME:PORT)
import json
import os
import sys
import time

import grpc


def main():
    target, stop_file = sys.argv[1], sys.argv[2]
    options = [('grpc.lb_policy_name', 'round_robin'), ('grpc.dns_min_time_between_resolutions_ms', 200)]
    ok, failed, errors = 0, 0, {}
    with grpc.insecure_channel(target, options=options) as channel:
        # An empty GetServerInfoRequest is zero bytes on the wire, and the response is only counted.
        info = channel.unary_unary('/meshadapt.v1.MeshAdaptService/GetServerInfo',
                                   request_serializer=lambda b: b, response_deserializer=lambda b: b)
        end = time.monotonic() + 30
        while not os.path.exists(stop_file) and time.monotonic() < end:
            try:
                info(b"", timeout=5)
                ok += 1
            except grpc.RpcError as e:
                failed += 1
                key = '%s: %s' % (e.code().name, e.details())
                errors[key] = errors.get(key, 0) + 1
            time.sleep(0.02)
    print(json.dumps({'ok': ok, 'failed': failed, 'errors': errors}))


if __name__ == '__main__':
    main()
