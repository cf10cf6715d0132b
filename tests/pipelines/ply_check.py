#!/usr/bin/env python3
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
"""Checks a PLY that pointcloudsink recorded, with its own reader (not the writer's code).

  ply_check.py FILE [--radius MM --tolerance MM] [--min-frames N] [--require-frames] [--finished]

Reads the header (format, `comment frames F`, `element vertex N`, the properties) and exactly N
records (binary little-endian or ASCII). Fails (exit 1, one line saying why) when:
  - the header or a record is malformed, or the file is shorter than its N records;
  - a coordinate is not finite;
  - with a `frame` property (indices=true): the frames present are not exactly 0..F-1 (a ring
    missing, or a ring counted by the header but absent: a snapshot that claimed more than it
    wrote);
  - --radius: the median of sqrt(x^2 + y^2) (camera frame: the pipe axis along z) is not within
    --tolerance of it, or fewer than 99 % of the points are within 5 x --tolerance of it;
  - --min-frames: F is smaller;
  - --require-frames: the vertices have no `frame` property (so the frame check above cannot be
    skipped silently for a recording made with indices=true);
  - --finished: bytes follow the N records (a finished recording has none; a file left by SIGKILL
    may, from the snapshot being written at that instant).
Prints one line: vertices, frames, median radius, trailing bytes."""
import math
import struct
import sys


def fail(message):
    print(f"ply_check: {sys.argv[1]}: {message}")
    sys.exit(1)


def main():
    args = sys.argv[1:]
    if not args:
        print(__doc__)
        sys.exit(2)
    path = args[0]
    radius = tolerance = None
    min_frames = 0
    finished = False
    require_frames = False
    i = 1
    while i < len(args):
        if args[i] == "--radius":
            radius = float(args[i + 1]); i += 2
        elif args[i] == "--tolerance":
            tolerance = float(args[i + 1]); i += 2
        elif args[i] == "--min-frames":
            min_frames = int(args[i + 1]); i += 2
        elif args[i] == "--finished":
            finished = True; i += 1
        elif args[i] == "--require-frames":
            require_frames = True; i += 1
        else:
            print(f"ply_check: unknown option {args[i]}"); sys.exit(2)
    if radius is not None and tolerance is None:
        tolerance = 1.0

    try:
        data = open(path, "rb").read()
    except OSError as e:
        fail(f"cannot read: {e}")
    end = data.find(b"end_header\n")
    if not data.startswith(b"ply\n") or end < 0:
        fail("no PLY header")
    body = end + len(b"end_header\n")
    fmt = None
    vertices = None
    frames = None
    props = []
    for line in data[:end].decode("ascii", "replace").split("\n")[1:]:
        words = line.split()
        if not words:
            continue
        if words[0] == "format":
            fmt = words[1]
        elif words[0] == "element":
            if words[1] != "vertex":
                fail(f"unexpected element {words[1]}")
            vertices = int(words[2])
        elif words[0] == "property":
            props.append((words[1], words[2]))
        elif words[0] == "comment" and len(words) == 3 and words[1] == "frames":
            frames = int(words[2])
    if fmt not in ("binary_little_endian", "ascii") or vertices is None or frames is None:
        fail(f"header lacks format/element vertex/comment frames (format {fmt})")
    sizes = {"float": ("f", 4), "double": ("d", 8), "uint": ("I", 4)}
    names = [n for _, n in props]
    rows = []
    if fmt == "binary_little_endian":
        layout = "<" + "".join(sizes[t][0] for t, _ in props)
        record = struct.calcsize(layout)
        need = body + vertices * record
        if len(data) < need:
            fail(f"{vertices} vertices need {need} bytes, the file has {len(data)}")
        trailing = len(data) - need
        rows = list(struct.iter_unpack(layout, data[body:need]))
    else:
        lines = data[body:].split(b"\n")
        if len(lines) - 1 < vertices:
            fail(f"{vertices} vertices declared, {len(lines) - 1} lines")
        for k in range(vertices):
            values = lines[k].split()
            if len(values) != len(props):
                fail(f"vertex {k}: {len(values)} values for {len(props)} properties")
            rows.append(tuple(float(v) for v in values))
        trailing = len(b"\n".join(lines[vertices:]))
    x, y, z = (names.index(c) for c in ("x", "y", "z"))
    for k, r in enumerate(rows):
        if not (math.isfinite(r[x]) and math.isfinite(r[y]) and math.isfinite(r[z])):
            fail(f"vertex {k} is not finite: {r[x]} {r[y]} {r[z]}")
    if require_frames and "frame" not in names:
        fail(f"no `frame` property (properties {names}): the ring check needs indices=true")
    if "frame" in names:
        f = names.index("frame")
        present = sorted(set(int(r[f]) for r in rows))
        if present != list(range(frames)):
            missing = sorted(set(range(frames)) - set(present))
            extra = sorted(set(present) - set(range(frames)))
            fail(f"frames present are not 0..{frames - 1}: missing {missing[:10]}, beyond {extra[:10]}")
    median = float("nan")
    if rows:
        radii = sorted(math.hypot(r[x], r[y]) for r in rows)
        median = radii[len(radii) // 2]
    if radius is not None:
        if not rows or abs(median - radius) > tolerance:
            fail(f"median radius {median:.3f} mm, expected {radius} +- {tolerance} mm")
        near = sum(1 for r in rows if abs(math.hypot(r[x], r[y]) - radius) <= 5 * tolerance)
        if near < 0.99 * len(rows):
            fail(f"only {near} of {len(rows)} points within {5 * tolerance} mm of the pipe")
    if frames < min_frames:
        fail(f"{frames} frames, expected at least {min_frames}")
    if finished and trailing:
        fail(f"{trailing} bytes after the last vertex of a finished recording")
    print(f"ply_check: {path}: {vertices} vertices, {frames} frames, median radius {median:.3f} mm, "
          f"{trailing} trailing bytes")


main()
