#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# The 002 calibration pipelines (pipelines/calibrate-camera.sh, mirror-alignment.sh,
# calibrate-cone.sh) in their synthetic mode, checked against the scene they render:
#  - the camera file recovers laserscenesrc's camera (f within 0.5 %, principal point within 2 px)
#    and lists every view;
#  - the mirror aid and the cone characterisation use that calibrated camera file, not the
#    scene's (docs/calibration.md: "calibrated from the frames only");
#  - the mirror aid says ALIGNED for an aligned cone and not for a 3 deg tilt, whose tilt it
#    estimates;
#  - the sensor file recovers 002 Table I with its misalignment: half angle within 0.005 deg
#    (the fit reports +- 0.0005: 10 sigma), t_z within 0.1 mm (+- 0.010), phi/omega within
#    0.05 deg (the calibrated camera's principal point, 0.2 px off, tilts the axis by
#    0.2 / 375 rad = 0.03 deg), t_x/t_y within 0.05 mm (+- 0.003); issue 7's targets are 0.02 deg,
#    0.2 mm, 0.05 deg (docs/calibration.md quotes both);
#  - a missing camera file is a one-line error naming the file.
set -euo pipefail
root=${LASER3D_SOURCE_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }

# value of a scalar key, or element i of a matrix key, in an OpenCV YAML file
yaml() {
  python3 - "$1" "$2" "${3:-}" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
key, index = sys.argv[2], sys.argv[3]
if index == "":
    print(float(re.search(r"^%s:\s*(\S+)" % re.escape(key), text, re.M).group(1)))
else:
    block = re.search(r"^%s:.*?data:\s*\[(.*?)\]" % re.escape(key), text, re.M | re.S).group(1)
    print(float(block.replace("\n", " ").split(",")[int(index)]))
PY
}
near() { python3 -c "import sys; v, t, tol = map(float, sys.argv[1:4]); sys.exit(0 if abs(v - t) <= tol else 1)" "$@"; }

echo "== camera"
"$root/pipelines/calibrate-camera.sh" "$work/camera.yaml" > camera.log
cat camera.log
fx=$(yaml camera.yaml camera_matrix 0); cx=$(yaml camera.yaml camera_matrix 2); cy=$(yaml camera.yaml camera_matrix 5)
near "$fx" 375.5 1.9 || fail "fx $fx, scene 375.5"
near "$cx" 321.8 2 || fail "cx $cx, scene 321.8"
near "$cy" 241.3 2 || fail "cy $cy, scene 241.3"
[ "$(grep -c '^  used ' camera.log)" -eq 12 ] || fail "12 views used"
grep -q "reprojection RMS 0.0" camera.log || fail "sub-0.1 px RMS expected"

echo "== mirror alignment"
CAMERA="$work/camera.yaml" PHI=0 OMEGA=0 FRAMES=8 "$root/pipelines/mirror-alignment.sh" > aligned.log
tail -n 1 aligned.log
tail -n 1 aligned.log | grep -q "ALIGNED" || fail "aligned cone not reported ALIGNED"
CAMERA="$work/camera.yaml" PHI=3 OMEGA=0 FRAMES=8 "$root/pipelines/mirror-alignment.sh" > tilted.log
tail -n 1 tilted.log
tail -n 1 tilted.log | grep -q "turn the mirror screws" || fail "3 deg tilt not reported"
tilt=$(tail -n 1 tilted.log | sed -n 's/.* tilt *\([0-9.]*\) deg.*/\1/p')
near "$tilt" 3.0 0.6 || fail "tilt estimate $tilt, rendered 3.0"
grep -q "major  *[0-9.]* mm" tilted.log || fail "radii in mm with the plane distance"
# the demo as shipped (no PHI) shows a misalignment the method sees (issue 15)
FRAMES=3 "$root/pipelines/mirror-alignment.sh" > demo.log
tail -n 1 demo.log | grep -q "turn the mirror screws" || fail "the default demo reads ALIGNED"

echo "== cone characterisation"
CAMERA="$work/camera.yaml" FRAMES=2 "$root/pipelines/calibrate-cone.sh" "$work/sensor.yaml" > cone.log
cat cone.log
near "$(yaml sensor.yaml cone_half_angle_deg)" 17.4 0.005 || fail "half angle"
near "$(yaml sensor.yaml base_distance_tz_mm)" 76.3 0.1 || fail "t_z"
near "$(yaml sensor.yaml axis_tilt_phi_deg)" 1.0 0.05 || fail "phi"
near "$(yaml sensor.yaml axis_tilt_omega_deg)" 0.1 0.05 || fail "omega"
near "$(yaml sensor.yaml apex_offset_tx_mm)" 1.4 0.05 || fail "t_x"
near "$(yaml sensor.yaml apex_offset_ty_mm)" 0.8 0.05 || fail "t_y"
# the sensor file drives conetriangulate
gst-launch-1.0 -q laserscenesrc scene=pipe num-buffers=1 ! polarmap camera-file="$work/camera.yaml" ! \
  laserpeak ! conetriangulate sensor-file="$work/sensor.yaml" ! fakesink || fail "conetriangulate reads the sensor file"

echo "== design calculator (002 eq. 13-17)"
laser3d-cone-design > design.log
cat design.log
grep -q "min radius, full circle (eq. 16, N_v): 46.91 mm" design.log || fail "46.9 mm full-circle radius"
grep -q "ring touching the sides (eq. 16, N_u): 37.82 mm, visible arc 194.4 deg" design.log || fail "194 deg of 37.8 mm"
grep -q "R 0.3814 mm (eq. 13)" design.log || fail "0.38 mm resolution at 172 px, 0.4 px"
if laser3d-cone-design --focal -3 2> err.log; then fail "negative focal length accepted"; fi
grep -q "bad option or out-of-range value: --focal -3" err.log || fail "clear refusal of --focal -3"

echo "== errors"
if laser3d-characterize-cone --camera-file /nonexistent/camera.yaml --ring 150=x.png --ring 200=y.png -o s.yaml 2> err.log; then
  fail "missing camera file accepted"
fi
cat err.log
grep -q "/nonexistent/camera.yaml" err.log || fail "error names the camera file"
[ ! -e s.yaml ] || fail "no sensor file on failure"
echo "PASS"
