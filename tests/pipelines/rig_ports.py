# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
"""Free ports for one laser3d-rig host on loopback (test_rig_*.sh): prints CONTROL CLOCK FILES
PREVIEW where CONTROL and CLOCK are free UDP ports, FILES a free TCP port and PREVIEW .. PREVIEW+24
free UDP ports (the previews' RTP, RTCP and receiver-report ports: docs/rig.md "Previews"), all
bound while choosing, then released."""
import socket

held = []


def bind(kind, port=0):
    s = socket.socket(socket.AF_INET, kind)
    s.bind(('127.0.0.1', port))
    held.append(s)
    return s.getsockname()[1]


control = bind(socket.SOCK_DGRAM)
clock = bind(socket.SOCK_DGRAM)
files = bind(socket.SOCK_STREAM)
while True:
    preview = bind(socket.SOCK_DGRAM)
    if preview > 65535 - 24:
        continue
    try:
        for i in range(1, 25):
            bind(socket.SOCK_DGRAM, preview + i)
        break
    except OSError:
        continue
print(control, clock, files, preview)
