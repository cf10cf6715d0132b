#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# The pipe-profiler demo (pipelines/pipe-profile-demo.sh, the README's first command): synthetic
# 118 mm pipe -> polarmap -> laserpeak -> conetriangulate -> tee -> pointcloudsink + profileplot.
# Asserts:
#  - the printed fitted diameter is within 0.1 mm of the true 118 mm;
#  - the dent is found where it is: the demo's 45 frames (its default, 3 s at 40 mm/s) bring the
#    ring (Z ~ 112 mm) onto the 2.5 mm dent 220 mm ahead at 250 deg, so the deepest point printed
#    is -2.5 +- 0.3 mm at 250 +- 3 deg; the first 8 rings, ~100 mm short of it, see no dent
#    (every ring's deepest deviation above -0.3 mm);
#  - pipe.ply parses (header, vertex count, binary body of exactly that many 16-byte vertices)
#    and its points lie on the 59 mm wall around the sensor (3 mm off-axis) at the ring's depth;
#  - pipe-profile.png is a 640x480 PNG with a drawing on it;
#  - pipe-camera.png is the camera frame: a thin bright ring around the image centre covering
#    nearly every direction except the wiring gap (the demo's first version's check).
set -euo pipefail
ROOT=${LASER3D_SOURCE_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

FRAMES=45
OUT="$WORK/out" FRAMES=$FRAMES "$ROOT/pipelines/pipe-profile-demo.sh" | tee "$WORK/demo.log"
for f in pipe.ply pipe-profile.png pipe-camera.png pipe-fit.log; do
  test -s "$WORK/out/$f" || fail "$f missing"
done
[ "$(grep -c 'valid=(boolean)true' "$WORK/out/pipe-fit.log")" -eq $FRAMES ] || fail "$FRAMES valid pipe fits expected"

PYTHONPATH="$ROOT/tests/pipelines" python3 - "$WORK/demo.log" "$WORK/out" "$FRAMES" <<'PY'
import math, re, struct, sys
from pngread import read_png
log, out, frames = open(sys.argv[1]).read(), sys.argv[2], int(sys.argv[3])

m = re.search(r"deepest point (-?[0-9.]+) mm at ([0-9.]+) deg", log)
assert m, "no deepest point line in the demo's output"
depth, angle = float(m.group(1)), float(m.group(2))
assert abs(depth + 2.5) <= 0.3, f"deepest point {depth} mm, the dent is 2.5 mm deep"
assert abs((angle - 250 + 180) % 360 - 180) <= 3, f"deepest point at {angle} deg, the dent is at 250 deg"
fits = [l for l in open(f"{out}/pipe-fit.log") if "valid=(boolean)true" in l]
early = [float(re.search(r"deepest-deviation=\(double\)(-?[0-9.e+-]+)", l).group(1)) for l in fits[:8]]
assert len(early) == 8 and min(early) > -0.3, f"a dent found before the ring reaches it: {early}"
print(f"ok: dent {depth} mm at {angle} deg; first 8 rings' deepest {min(early):.3f} mm")

m = re.search(r"fitted diameter ([0-9.]+) mm \(mean of (\d+) rings.*true ([0-9.]+) mm", log)
assert m, "no diameter line in the demo's output"
fitted, rings, truth = float(m.group(1)), int(m.group(2)), float(m.group(3))
assert rings == frames, f"{rings} rings"
assert abs(fitted - truth) <= 0.1, f"fitted {fitted} mm, true {truth} mm"
print(f"ok: fitted diameter {fitted:.3f} mm, true {truth:.3f} mm")

# PLY: header, then binary little-endian float x, y, z, strength per vertex
data = open(f"{out}/pipe.ply", "rb").read()
end = data.index(b"end_header\n") + len(b"end_header\n")
header = data[:end].decode().splitlines()
assert header[0] == "ply" and header[1] == "format binary_little_endian 1.0", header[:2]
count = int(next(l for l in header if l.startswith("element vertex")).split()[2])
props = [l.split()[2] for l in header if l.startswith("property")]
assert props == ["x", "y", "z", "strength"], props
assert len(data) - end == count * 16, f"body {len(data) - end} bytes for {count} vertices"
assert count > frames * 650, f"only {count} points in {frames} rings"
pts = [struct.unpack_from("<4f", data, end + 16 * i) for i in range(count)]
# the sensor sits 3 mm / -1.5 mm off the pipe axis (tilt 1.5 deg): distance from (3, -1.5) ~ 59 mm
radii = sorted(math.hypot(x - 3.0, y + 1.5) for x, y, z, s in pts)
median = radii[len(radii) // 2]
assert abs(median - 59.0) < 1.0, f"median wall distance {median:.2f} mm"
depths = sorted(z for x, y, z, s in pts)
assert 90 < depths[len(depths) // 2] < 135, f"median depth {depths[len(depths) // 2]:.1f} mm (ring at ~112 mm)"
print(f"ok: pipe.ply, {count} points, median distance from the axis {median:.2f} mm")

def png_gray(path):
    """An 8-bit PNG (gray, RGB or RGBA) as rows of gray values."""
    w, h, depth, ch, rows = read_png(path)
    assert depth == 8, f"{path}: {depth}-bit"
    return w, h, [[line[x * ch] if ch < 3 else sum(line[x * ch:x * ch + 3]) // 3 for x in range(w)] for line in rows]

w, h, plot = png_gray(f"{out}/pipe-profile.png")
assert (w, h) == (640, 480), (w, h)
background = max(set(plot[5]), key=plot[5].count)
drawn = sum(1 for row in plot for v in row if abs(v - background) > 40)
assert drawn > 3000, f"profile plot nearly empty ({drawn} drawn pixels)"
print(f"ok: pipe-profile.png 640x480, {drawn} drawn pixels")

w, h, cam = png_gray(f"{out}/pipe-camera.png")
assert (w, h) == (640, 480), (w, h)
bright = [(x, y) for y in range(h) for x in range(w) if cam[y][x] > 80]
cx, cy = 320, 240
radii = [math.hypot(x - cx, y - cy) for x, y in bright]
ring = [r for r in radii if 150 < r < 230]  # the centre spot is not part of the ring
assert len(ring) > 1500, f"only {len(ring)} ring pixels"
mean = sum(ring) / len(ring)
spread = math.sqrt(sum((r - mean) ** 2 for r in ring) / len(ring))
assert spread < 12, f"ring not thin: {spread:.1f} px"
sectors = {int(math.degrees(math.atan2(y - cy, x - cx))) % 360 for (x, y), r in zip(bright, radii) if 150 < r < 230}
assert len(sectors) > 330, f"ring covers only {len(sectors)} of 360 degrees"
print(f"ok: pipe-camera.png ring of {len(ring)} pixels, mean radius {mean:.1f} px, {len(sectors)} of 360 degrees lit")
PY
echo PASS
