# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
"""A reader of the rig host's capture folders (test_rig_capture.sh): while the host (PID) runs,
opens every file that appears (not the hidden temporaries of the atomic writer) at once and checks
it is whole: a PGM of WIDTHxHEIGHT with all its bytes, a JSON sidecar that parses. Writes
"opened partial [paths...]" to RESULT.

usage: rig_poll.py CAPTURE_DIR RESULT PID WIDTH HEIGHT
"""
import json
import os
import sys
import time


def alive(pid):
    try:
        os.kill(pid, 0)
        return True
    except OSError:
        return False


def whole(path, data, width, height):
    if path.endswith('.pgm'):
        header = b'P5\n%d %d\n255\n' % (width, height)
        return data.startswith(header) and len(data) == len(header) + width * height
    try:
        json.loads(data)
        return True
    except ValueError:
        return False


def main():
    out, result, host = sys.argv[1], sys.argv[2], int(sys.argv[3])
    width, height = int(sys.argv[4]), int(sys.argv[5])
    seen, partial, done = set(), [], set()
    while alive(host):
        folders = sorted(os.listdir(out)) if os.path.isdir(out) else []
        for folder in folders:
            if folder in done:
                continue
            for name in os.listdir(os.path.join(out, folder)):
                path = os.path.join(out, folder, name)
                if name.startswith('.') or path in seen:
                    continue
                seen.add(path)
                with open(path, 'rb') as f:
                    if not whole(path, f.read(), width, height):
                        partial.append(path)
            names = os.listdir(os.path.join(out, folder))
            if len([n for n in names if not n.startswith('.')]) == 10:
                done.add(folder)  # all five pairs: nothing more will appear here
        time.sleep(0.01)
    with open(result, 'w') as f:
        f.write('%d %d %s\n' % (len(seen), len(partial), ' '.join(partial)))


main()
