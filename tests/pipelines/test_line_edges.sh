#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# The line scanner at part edges (issue 14) and its defaults in the shadows (issue 15, item 3):
#  - the default pipelines/conveyor-scan.sh run: no point and no height-map cell below -5 mm
#    (dim surfaces in the laser's shadow, lit by ambient light only, gave points down to
#    -160 mm before laserpeak's strength-floor), and laser3d-bud-tops finds no top on a scan
#    without buds;
#  - laserscenesrc's `edges` preset (10, 25, 40 mm boxes) seen by the `oblique` camera (200 mm to
#    the side: it looks across the boxes' x faces, into the camera's and the laser's shadows),
#    stripe sigma 0.45, 0.85, 1.25 and 1.5 px, laserpeak peak=nearest ! linetriangulate with the
#    scene's true sheet: every block's height within 0.05 mm, its ends along the motion within
#    0.3 mm, no frame where the profile alternates between the top and another surface at an
#    edge, no point between the surfaces beside an edge (the 10 mm block's lit face merges with
#    the top's and the belt's stripes: laserpeak's merge rule), and its ends along the line
#    within 0.3 mm (median over the frames, per edge; three exceptions at sigma >= 1.25 px below); the
#    same scan without the stripe-end rule (min-relative-strength=0) must be worse than 1 mm at
#    an edge (the check can fail).
set -euo pipefail
root=${LASER3D_SOURCE_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }

echo "== the default conveyor scan"
"$root/pipelines/conveyor-scan.sh" "$work/scan" > scan.log 2>&1 || { cat scan.log; fail "conveyor-scan.sh"; }
status=0
laser3d-bud-tops --map scan/scan-map.png --grid scan/scan-map.yaml --csv tops.csv > tops.log || status=$?
cat tops.log
[ "$status" -eq 3 ] || fail "laser3d-bud-tops: exit status $status, expected 3 (no top found)"
PYTHONPATH="$root/tests/pipelines" python3 - <<'PY' || fail "default scan"
import csv, struct
from pngread import read_map_yaml, read_png, sample16
data = open("scan/scan.ply", "rb").read()
end = data.index(b"end_header\n") + len(b"end_header\n")
header = data[:end].decode().splitlines()
count = next(int(l.split()[2]) for l in header if l.startswith("element vertex"))
props = [l.split()[2] for l in header if l.startswith("property")]
assert all(l.split()[1] == "float" for l in header if l.startswith("property")), header
size = 4 * len(props)
z = [struct.unpack_from("<f", data, end + i * size + 8)[0] for i in range(count)]
below = sum(1 for v in z if v < -5)
print("scan.ply: %d points, lowest z %.2f mm, %d below -5 mm" % (count, min(z), below))
grid = read_map_yaml("scan/scan-map.yaml")
w, h, depth, channels, rows = read_png("scan/scan-map.png")
assert depth == 16 and channels == 1, "a 16-bit height map"
zo, zs = float(grid["z_offset_mm"]), float(grid["z_scale_mm"])
values = [sample16(line, c) for line in rows for c in range(w)]
cells = [zo + zs * v for v in values if v != 0]
low_cells = sum(1 for v in cells if v < -5)
tops = list(csv.DictReader(open("tops.csv")))
print("scan-map.png: %d cells with data, %d below -5 mm; bud tops found: %d" % (len(cells), low_cells, len(tops)))
assert count > 80000, "the scan has its points"
assert below == 0 and low_cells == 0, "points below the belt"
assert not tops, "bud tops on a scan without buds"
PY

# the scene's true sheet as a plane-model file (camera pose = CameraPose::conveyor_oblique())
python3 - <<'PY'
import math
yaw, pitch = math.atan2(200, 220), math.atan2(330 - 20, math.hypot(200, 220))
def rz(a): return [[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]]
def rx(a): return [[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]]
def mul(a, b): return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
r = mul(mul(rz(yaw), rx(-pitch)), [[1, 0, 0], [0, 0, 1], [0, -1, 0]])
t = [200, -220, 330]
fmt = lambda v: ", ".join("%.17g" % x for x in v)
matrix = lambda rows, v: "!!opencv-matrix\n   rows: %d\n   cols: %d\n   dt: d\n   data: [ %s ]" % (
    rows, len(v) // rows, fmt(v))
open("plane.yaml", "w").write("%%YAML:1.0\n---\nmodel: plane\nlaser_plane_normal: %s\n"
    "laser_plane_distance_mm: %.17g\ncamera_to_world_rotation: %s\n"
    "camera_to_world_translation_mm: %s\n" % (matrix(3, r[1]), -t[1], matrix(3, r[0] + r[1] + r[2]),
                                               matrix(3, t)))
PY

speed=10
scan() { # name stripe-sigma laserpeak-properties
  gst-launch-1.0 -q -e laserscenesrc scene=conveyor conveyor-preset=edges camera=oblique \
    speed=$speed seed=3 stripe-sigma="$2" num-buffers=260 ! laserpeak axis=columns $3 ! \
    linetriangulate calibration-file=plane.yaml \
    camera-file="$root/pipelines/calib/conveyor-camera-640x480.yaml" speed=$speed ! \
    pointcloudsink format=csv location="$1.csv"
}
echo "== the edges scene, oblique camera"
# stripe sigmas 0.45, 0.85, 1.25 px = FWHM 1.06, 2.0, 2.94 px (the issue's widths 1-3 px) and
# 1.5 px (FWHM 3.5 px, beyond them)
for sigma in 0.45 0.85 1.25 1.5; do scan "sigma$sigma" "$sigma" "peak=nearest part-edges=true"; done
scan sigma1.5-off 1.5 "peak=nearest min-relative-strength=0"

python3 - "$speed" <<'PY' || fail "edges"
import csv, statistics as st, sys
speed = float(sys.argv[1])
step = speed / 30.0
# the `edges` preset: x, y (centre at t = 0), length (y), width (x), height, mm
blocks = [(-100, -40, 40, 36, 10), (-10, -45, 44, 36, 25), (85, -50, 50, 40, 40)]
def measure(name):
    frames = {}
    for r in csv.DictReader(open(name + ".csv")):
        if r["x_mm"] != "nan":
            frames.setdefault(int(r["frame"]), []).append(
                (int(r["index"]), float(r["x_mm"]), float(r["y_mm"]), float(r["z_mm"])))
    out = []
    for cx, cy, l, w, h in blocks:
        x0, x1, y0, y1 = cx - w / 2, cx + w / 2, cy - l / 2, cy + l / 2
        on_top = lambda p: abs(p[3] - h) < 2
        lo, hi, ys, zs, interleaved, between = [], [], [], [], 0, 0
        for pts in frames.values():
            top = [p for p in pts if on_top(p) and x0 - 3 < p[1] < x1 + 3 and y0 - 1 < p[2] < y1 + 1]
            if len(top) < 5:
                continue
            y = st.median(p[2] for p in top)
            ys.append(y)
            if not (y0 + 1 < y < y1 - 1):
                continue
            lo.append(min(p[1] for p in top) - x0)
            hi.append(max(p[1] for p in top) - x1)
            zs += [p[3] for p in top if x0 + 2 < p[1] < x1 - 2]
            for e in (x0, x1):  # along the profile across the edge: top, then not, once
                seq = [on_top(p) for p in sorted(pts) if abs(p[1] - e) < 5]
                interleaved += sum(1 for a, b in zip(seq, seq[1:]) if a != b) > 1
            # never a point between the surfaces beside the high x edge (the face toward the
            # camera; the 10 mm block's is lit and merges): a point is on the top or the belt
            # (within the 2 mm of on_top), or on the face itself (within 0.5 mm of its x)
            if y0 + 3 < y < y1 - 3:  # away from the faces along the motion
                between += sum(1 for p in pts if 0.5 < abs(p[1] - x1) < 5 and 2 < p[3] < h - 2)
        out.append(dict(h=h, x_low=st.median(lo), x_high=st.median(hi),
                        y_low=min(ys) - step / 2 - y0, y_high=max(ys) + step / 2 - y1,
                        height=st.median(zs) - h, interleaved=interleaved, between=between,
                        frames=len(lo)))
    return out
ok = True
def check(label, value, limit):
    global ok
    good = abs(value) <= limit
    ok &= good
    print("  %-40s %+8.3f mm (limit %.2f) %s" % (label, value, limit, "ok" if good else "FAIL"))
# along-line limit per sigma: 0.3 mm at every edge for the stripe widths of the issue (FWHM 1-3
# px: sigma 0.45, 0.85, 1.25) but one; the exceptions are today's figures (docs/peak-methods.md,
# "Part edges": at those ends the rendered image's own half-light crossing lies outside the
# geometric end): the 25 mm block's high x end (in the laser's shadow) at sigma 1.25 / 1.5 px,
# +0.304 / +0.378 mm, and the 10 mm block's low x end at sigma 1.5 px, -0.314 mm
limits = {"sigma0.45": [(0.3, 0.3)] * 3, "sigma0.85": [(0.3, 0.3)] * 3,
          "sigma1.25": [(0.3, 0.3), (0.3, 0.32), (0.3, 0.3)],
          "sigma1.5": [(0.35, 0.3), (0.3, 0.40), (0.3, 0.3)]}
for name, lim in limits.items():
    print(name, "(peak=nearest):")
    for b, (l_lo, l_hi) in zip(measure(name), lim):
        tag = "block %g mm" % b["h"]
        check(tag + ": end along the line, low x", b["x_low"], l_lo)
        check(tag + ": end along the line, high x", b["x_high"], l_hi)
        check(tag + ": end along the motion, low y", b["y_low"], 0.3)
        check(tag + ": end along the motion, high y", b["y_high"], 0.3)
        check(tag + ": height", b["height"], 0.05)
        # the 40 mm block: one sample per scan, ambiguous, 4-5 mm past its high x end in the
        # laser's shadow at z 33-38 mm (one frame; docs/peak-methods.md)
        good = b["interleaved"] == 0 and b["between"] <= (1 if b["h"] == 40 else 0) and b["frames"] > 80
        ok &= good
        print("  %-40s %d of %d frames, %d points between the surfaces %s" % (
            tag + ": interleaved at an edge", b["interleaved"], b["frames"], b["between"],
            "ok" if good else "FAIL"))
off = measure("sigma1.5-off")
worst = max(max(abs(b["x_low"]), abs(b["x_high"])) for b in off[1:])
print("without the stripe-end rule: worst end of the 25 and 40 mm blocks %.3f mm" % worst)
print("without the stripe-end and merge rules: the 10 mm block's high x end %+.3f mm, %d points "
      "between the surfaces" % (off[0]["x_high"], off[0]["between"]))
ok &= worst > 1.0 and abs(off[0]["x_high"]) > 1.0 and off[0]["between"] > 50
sys.exit(0 if ok else 1)
PY
echo "PASS"
