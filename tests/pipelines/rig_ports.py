# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
"""Free ports for one laser3d-rig host on loopback (test_rig_*.sh): prints CONTROL CLOCK FILES
PREVIEW where CONTROL and CLOCK are free UDP ports, FILES a free TCP port and PREVIEW .. PREVIEW+24
free UDP ports (the previews' RTP, RTCP and receiver-report ports: docs/rig.md "Previews"), all
bound while choosing, then released."""
import random
import socket

held = []
# below the kernel's ephemeral range (/proc/sys/net/ipv4/ip_local_port_range, 32768 and up by
# default), so the ports any process binds as "any free port" (udpsink's source ports, the net
# clocks' sockets, the boards' command sockets) never take the ones chosen here
LOW, HIGH = 20000, 32700


def bind(kind, port=None):
    if port is None:
        port = random.randint(LOW, HIGH)
    s = socket.socket(socket.AF_INET, kind)
    s.bind(('127.0.0.1', port))
    held.append(s)
    return s.getsockname()[1]


def bind_free(kind):
    while True:
        try:
            return bind(kind)
        except OSError:
            continue


control = bind_free(socket.SOCK_DGRAM)
clock = bind_free(socket.SOCK_DGRAM)
files = bind_free(socket.SOCK_STREAM)
while True:
    try:
        preview = bind(socket.SOCK_DGRAM)
        for i in range(1, 25):
            bind(socket.SOCK_DGRAM, preview + i)
        break
    except OSError:
        continue
print(control, clock, files, preview)
