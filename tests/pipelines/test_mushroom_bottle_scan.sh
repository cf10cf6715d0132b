#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# 000's application end to end: pipelines/mushroom-bottle-scan.sh scans a bottle with buds with
# two cameras (calibrated by pipelines/calibrate-line-laser.sh from calibration frames only),
# merges them, makes the height map and lists the bud tops. The bottle is described here, so
# the truth is known: every bud's top (its apex, the buds do not touch) must be found within
# 1 mm in position and height (issue 5; 000 reached 2 mm), nothing else may be reported, and the
# picture must be a PNG of the map.
set -euo pipefail
root=${LASER3D_SOURCE_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }

# a bottle of radius 42 mm, 105 mm high, at (10, -55): five buds (dx, dy, radius, height)
cat > bottle.yaml <<'EOF'
%YAML:1.0
---
objects:
  - type: "bottle"
    x_mm: 10
    y_mm: -55
    radius_mm: 42
    height_mm: 105
    buds:
      - { dx_mm: -14, dy_mm: 8, radius_mm: 10, height_mm: 22 }
      - { dx_mm: 12, dy_mm: -6, radius_mm: 9, height_mm: 17 }
      - { dx_mm: 16, dy_mm: 19, radius_mm: 7, height_mm: 12 }
      - { dx_mm: -9, dy_mm: -22, radius_mm: 6, height_mm: 9 }
      - { dx_mm: 2, dy_mm: 28, radius_mm: 5, height_mm: 7 }
EOF
for side in left right; do
  SIDE=$side "$root/pipelines/calibrate-line-laser.sh" calib > "calibration-$side.log" || {
    cat "calibration-$side.log"; fail "calibration of the $side camera"; }
done
SCENE_FILE=$work/bottle.yaml CALIB=$work/calib EXTENT="-45 65 -110 0" \
  "$root/pipelines/mushroom-bottle-scan.sh" "$work/out" | tee scan.log
[ -s out/scan.ply ] || fail "no PLY"

PYTHONPATH="$root/tests/pipelines" python3 - <<'PY' || fail "bud tops"
import csv, math, struct
from pngread import read_png
bottle = (10.0, -55.0, 105.0)
buds = [(-14, 8, 22), (12, -6, 17), (16, 19, 12), (-9, -22, 9), (2, 28, 7)]
truth = [(bottle[0] + dx, bottle[1] + dy, bottle[2] + h) for dx, dy, h in buds]
found = [(float(r["x_mm"]), float(r["y_mm"]), float(r["z_mm"])) for r in csv.DictReader(open("out/bud-tops.csv"))]
print("found %d tops, %d buds" % (len(found), len(truth)))
ok = len(found) == len(truth)
for t in truth:
    best = min(found, key=lambda f: math.dist(f, t)) if found else None
    err = math.dist(best, t) if best else float("inf")
    good = err <= 1.0
    ok &= good
    print("  bud top (%6.1f, %6.1f, %6.1f): found (%7.2f, %7.2f, %7.2f), error %.3f mm %s"
          % (t + (best or (0, 0, 0)) + (err, "ok" if good else "FAIL")))
w, h, depth, channels, rows = read_png("out/bud-tops.png")
assert depth == 8 and channels == 3, (depth, channels)
px = lambda x, y: tuple(rows[y][3 * x:3 * x + 3])  # R, G, B
print("picture %dx%d" % (w, h))
ok &= w >= 200 and h >= 200
# the height bar (heightmap's preview layout): 69 px from the right edge, from row 40 down,
# TURBO from dark red (highest) at the top to dark blue at the bottom, smoothly
bar = []
for y in range(40, h):
    p = px(w - 69, y)
    if p == (0, 0, 0):
        break
    bar.append(p)
smooth = all(sum(abs(a - b) for a, b in zip(bar[i], bar[i - 1])) <= 60 for i in range(1, len(bar)))
print("height bar: %d rows, top %s, bottom %s, smooth %s" % (len(bar), bar[:1], bar[-1:], smooth))
ok &= len(bar) >= 100 and smooth and bar[0][0] > bar[0][2] and bar[-1][2] > bar[-1][0]
# the bar's ticks: white marks right of it, evenly spaced
ticks = [40 + i for i in range(len(bar)) if px(w - 69 + 11, 40 + i) == (255, 255, 255)]
ok &= len(ticks) >= 3 and max(ticks[i] - ticks[i - 1] for i in range(1, len(ticks))) - \
    min(ticks[i] - ticks[i - 1] for i in range(1, len(ticks))) <= 1
# the x axis: a white line under the map, with tick marks below it
axis = [y for y in range(h) if sum(px(x, y) == (255, 255, 255) for x in range(60, w - 100)) > 0.9 * (w - 160)]
print("x axis rows %s, %d bar ticks" % (axis, len(ticks)))
ok &= len(axis) >= 1
# the legend under the axis: one text line per top plus its heading (bands of white pixels)
bands, inside = 0, False
for y in range(axis[-1] + 40 if axis else h, h):
    white = any(px(x, y) == (255, 255, 255) or sum(px(x, y)) > 600 for x in range(60, w))
    bands += white and not inside
    inside = white
print("legend: %d text lines for %d tops" % (bands, len(found)))
ok &= bands == len(found) + 1
raise SystemExit(0 if ok else 1)
PY
echo "PASS"
