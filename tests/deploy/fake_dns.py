#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
# A DNS server for scale_out_test.sh, standing in for the Kubernetes headless Service's DNS: on UDP
# 127.0.0.1:0 it answers A queries for NAME with the IPv4 addresses listed (one a line) in ADDRESSES_FILE,
# re-read on every query, so the test adds a replica by appending its address. Other names: NXDOMAIN;
# other types of NAME (AAAA, TXT, ...): no records. Writes the bound port to PORT_FILE, then serves until
# killed.
#   fake_dns.py NAME ADDRESSES_FILE PORT_FILE
import os
import socket
import struct
import sys


def answer(query, name, addresses_file):
    (ident, _flags, qdcount) = struct.unpack('!HHH', query[:6])
    if qdcount != 1:
        return None
    # The question: labels, then type and class.
    at, labels = 12, []
    while query[at] != 0:
        length = query[at]
        labels.append(query[at + 1:at + 1 + length].decode('ascii', 'replace').lower())
        at += 1 + length
    question_end = at + 5
    qtype = struct.unpack('!H', query[at + 1:at + 3])[0]
    question = query[12:question_end]
    records = []
    if '.'.join(labels) == name:
        rcode = 0
        if qtype == 1:  # A
            with open(addresses_file) as f:
                addresses = [line.strip() for line in f if line.strip()]
            for address in addresses:
                # A pointer to the question's name, type A, class IN, TTL 0, 4 bytes.
                records.append(struct.pack('!HHHIH', 0xC00C, 1, 1, 0, 4) + socket.inet_aton(address))
    else:
        rcode = 3  # NXDOMAIN
    flags = 0x8180 | rcode  # response, recursion desired and available
    header = struct.pack('!HHHHHH', ident, flags, 1, len(records), 0, 0)
    return header + question + b''.join(records)


def main():
    name, addresses_file, port_file = sys.argv[1].lower().rstrip('.'), sys.argv[2], sys.argv[3]
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(('127.0.0.1', 0))
    with open(port_file + '.tmp', 'w') as f:
        f.write('%d\n' % sock.getsockname()[1])
    os.rename(port_file + '.tmp', port_file)
    while True:
        query, peer = sock.recvfrom(4096)
        try:
            reply = answer(query, name, addresses_file)
        except (IndexError, struct.error, OSError):
            reply = None
        if reply:
            sock.sendto(reply, peer)


if __name__ == '__main__':
    main()
