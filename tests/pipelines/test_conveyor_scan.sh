#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# The line-laser conveyor scanner of 000 end to end, as a user runs it (issue 5 targets):
#  - pipelines/calibrate-camera.sh calibrates the conveyor camera from checkerboard views, and
#    pipelines/calibrate-line-laser.sh both models with that camera file, from calibration frames
#    only (slabs of known size, checkerboards), never from the scene's true parameters; the scan
#    uses the calibrated camera file too;
#  - a scene of three blocks (listed here, so the truth is known) is scanned once; the same
#    profiles go through the polynomial and the plane model;
#  - every block's height is within 0.1 mm, its width and length within 0.5 mm, for both
#    models (000: 2 mm and 3 mm);
#  - both models agree within 0.2 mm (95th percentile) point by point over the calibrated
#    volume (0..60 mm, |x| <= 140 mm), and within 0.3 mm everywhere in it;
#  - the height map holds the block tops at their heights;
#  - a missing calibration file stops the pipeline with a one-line error naming it.
set -euo pipefail
root=${LASER3D_SOURCE_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }
scene_camera="$root/pipelines/calib/conveyor-camera-640x480.yaml"  # what laserscenesrc renders with
camera="$work/camera.yaml"

echo "== camera calibration (checkerboard views of the scene's camera)"
SCENE_CAMERA="$scene_camera" "$root/pipelines/calibrate-camera.sh" "$camera" > camera.log || {
  cat camera.log; fail "camera calibration"; }
grep -E "^camera|reprojection" camera.log
echo "== calibration (left camera)"
CAMERA="$camera" SIDE=left "$root/pipelines/calibrate-line-laser.sh" "$work/calib" > calibration.log || {
  cat calibration.log; fail "calibration"; }
grep -E "height RMS|laser plane:|camera centre" calibration.log

# the blocks: x, y (centre at t = 0), length (y), width (x), height, mm
cat > blocks.yaml <<'EOF'
%YAML:1.0
---
objects:
  - { type: "box", x_mm: -75, y_mm: -40.1, length_mm: 50, width_mm: 40, height_mm: 20 }
  - { type: "box", x_mm: 10, y_mm: -55.2, length_mm: 40, width_mm: 30, height_mm: 45 }
  - { type: "box", x_mm: 85, y_mm: -35.15, length_mm: 30, width_mm: 34, height_mm: 58 }
EOF
speed=10
echo "== scan at $speed mm/s, one profile stream into both models"
gst-launch-1.0 -q -e laserscenesrc scene=conveyor scene-file=blocks.yaml camera=left \
  speed=$speed num-buffers=270 ! laserpeak axis=columns ! tee name=t \
  t. ! queue ! linetriangulate calibration-file=calib/line-plane-left.yaml camera-file="$camera" \
    speed=$speed ! pointcloudsink format=csv location=plane.csv \
  t. ! queue ! linetriangulate calibration-file=calib/line-poly-left.yaml camera-file="$camera" \
    speed=$speed ! tee name=p p. ! queue ! pointcloudsink format=csv location=poly.csv \
  p. ! queue ! heightmap pixel-size=0.5 location=map.yaml ! pngenc ! \
    filesink location=map.png async=false

PYTHONPATH="$root/tests/pipelines" python3 - "$speed" <<'PY' || fail "measurements"
import csv, math, struct, sys
from pngread import read_map_yaml, read_png, sample16
speed, fps = float(sys.argv[1]), 30.0
blocks = [(-75, -40.1, 50, 40, 20), (10, -55.2, 40, 30, 45), (85, -35.15, 30, 34, 58)]
def load(name):
    pts = {}
    for r in csv.DictReader(open(name)):
        pts[(int(r["frame"]), int(r["index"]))] = (float(r["x_mm"]), float(r["y_mm"]),
                                                   float(r["z_mm"]), float(r["strength"]))
    return pts
def median(v):
    v = sorted(v)
    return v[len(v) // 2]
ok = True
def check(label, value, truth, tol):
    global ok
    good = abs(value - truth) <= tol
    ok &= good
    print("  %-34s %8.3f  truth %7.2f  error %+6.3f  (limit %.2f) %s"
          % (label, value, truth, value - truth, tol, "ok" if good else "FAIL"))
for model in ("plane", "poly"):
    pts = load(model + ".csv")
    print(model, "model:", len(pts), "points")
    frames = {}
    for (f, i), p in pts.items():
        frames.setdefault(f, []).append((i, p))
    for (cx, cy, length, width, height) in blocks:
        top = [p[2] for p in pts.values()
               if abs(p[0] - cx) < width / 2 - 2 and abs(p[1] - cy) < length / 2 - 2]
        # docs/calibration.md quotes "within 0.05 mm" (measured 0.000-0.045 with the chained
        # camera); the median over the top's ~1000 points has ~0.004 mm of noise (height RMS
        # 0.11 mm per point), so what is left is calibration bias: 0.1 mm is 2x the worst seen
        check("block %g mm: height" % height, median(top), height, 0.1)
        # width, per profile: at a wall the laser lights (the side facing the laser), the wall's
        # points stand at the edge; at a side in the laser's shadow the stripe on the top fades
        # out past the edge: laserpeak's stripe-end rule (min-relative-strength) cuts the blurred
        # tail where the stripe's light falls to half its plateau and linetriangulate puts the
        # end point at that sub-sample end, so the run's outermost point is the edge
        widths, ys = [], []
        for f, samples in frames.items():
            by_index = dict(samples)
            run = sorted((i, p) for i, p in samples
                         if abs(p[2] - height) < 2 and abs(p[0] - cx) < width / 2 + 4
                         and abs(p[1] - cy) < length / 2 + 1)
            if len(run) < 10:
                continue
            ys.append(run[0][1][1])
            if abs(run[0][1][1] - cy) > length / 2 - 2:
                continue
            ends = []
            for end, step in ((run[0][0], -1), (run[-1][0], 1)):
                wall = [by_index[end + step * k][0] for k in range(1, 12)
                        if end + step * k in by_index and 2 < by_index[end + step * k][2] < height - 2]
                if len(wall) >= 3:
                    ends.append(median(wall))
                else:
                    ends.append(run[0][1][0] if step < 0 else run[-1][1][0])
            widths.append(abs(ends[1] - ends[0]))
        check("block %g mm: width" % height, median(widths), width, 0.5)
        # length: first and last profile on the top, each edge half a profile step beyond
        check("block %g mm: length" % height, max(ys) - min(ys) + speed / fps, length, 0.5)
# both models, point by point, over the calibrated volume
plane, poly = load("plane.csv"), load("poly.csv")
d = []
for key, p in plane.items():
    q = poly.get(key)
    if q and -1 <= p[2] <= 61 and abs(p[0]) <= 140:
        d.append(math.dist(p[:3], q[:3]))
d.sort()
p95, worst = d[int(0.95 * len(d))], d[-1]
print("models: %d common points, median %.3f, 95th percentile %.3f, max %.3f mm"
      % (len(d), d[len(d) // 2], p95, worst))
ok &= p95 <= 0.2 and worst <= 0.3 and len(d) > 50000
# the height map: block tops at their heights
grid = read_map_yaml("map.yaml")
w, h, depth, channels, rows = read_png("map.png")
assert depth == 16 and channels == 1, "a 16-bit map"
px, x0, y0 = float(grid["pixel_size_mm"]), float(grid["x_first_mm"]), float(grid["y_first_mm"])
zo, zs = float(grid["z_offset_mm"]), float(grid["z_scale_mm"])
for (cx, cy, length, width, height) in blocks:
    c, r = round((cx - x0) / px), round((y0 - cy) / px)
    v = sample16(rows[r], c)
    check("map at block %g mm" % height, zo + v * zs, height, 0.25)
sys.exit(0 if ok else 1)
PY

echo "== a missing calibration file"
if gst-launch-1.0 -q laserscenesrc scene=conveyor num-buffers=1 ! laserpeak ! \
    linetriangulate calibration-file=nowhere.yaml ! fakesink > err.log 2>&1; then
  fail "a missing calibration file must stop the pipeline"
fi
grep -q "nowhere.yaml" err.log || { cat err.log; fail "the error names the file"; }
echo "PASS"
