# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
"""Free ports for one laser3d-rig host on loopback (test_rig_*.sh): prints CONTROL CLOCK FILES
PREVIEW where CONTROL and CLOCK are free UDP ports, FILES a free TCP port and PREVIEW .. PREVIEW+4
free UDP ports (all bound while choosing, then released)."""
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
    try:
        for i in range(1, 5):
            bind(socket.SOCK_DGRAM, preview + i)
        break
    except OSError:
        continue
print(control, clock, files, preview)
