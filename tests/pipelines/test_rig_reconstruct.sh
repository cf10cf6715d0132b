#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# The rig of 001, reconstruction side, end to end as a user runs it:
#  - pipelines/calibrate-rig.sh calibrates the synthetic rig from board views only (never from
#    the scene's true rig): every camera passes 001's checks, the joint RMS is the corner noise;
#  - pipelines/rig-reconstruct.sh turns one synthetic capture (five PGM files, as the boards
#    write them) into a depth PNG, its colour picture and a PLY, once with the true rig and once
#    with the calibrated one; against the exact depth: >= 95 % of the face within 1 mm, >= 75 %
#    within 0.5 mm, < 0.5 % gross, > 90 % coverage, with the true rig and with the calibrated
#    one (scored in 3D: the calibrated camera's rays against the true surface);
#  - the real photographs of Debian's opencv-doc calibrate as a two-camera rig with a baseline
#    of 3.0-3.7 squares and a low RMS (skipped without opencv-doc);
#  - bad input: a missing capture folder, a rig file without the camera of a pad, frames that
#    never pair within max-skew, a depth range behind the cameras: one-line errors or warnings.
set -euo pipefail
root=${LASER3D_SOURCE_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }

# "... within 1 mm 99.88 %, ..." -> 99.88
figure() { sed -n "s/.*$2 \([0-9.]*\) %.*/\1/p" "$1" | tail -1; }
# a figure missing from the log (empty, or more than one line) fails: awk would compare "" as text
at_least() { awk -v a="$1" -v b="$2" 'BEGIN { if (a !~ /^-?[0-9.]+$/) exit 1; exit !(a + 0 >= b + 0) }'; }
below() { awk -v a="$1" -v b="$2" 'BEGIN { if (a !~ /^-?[0-9.]+$/) exit 1; exit !(a + 0 < b + 0) }'; }

echo "== reconstruction with the true rig"
"$root/pipelines/rig-reconstruct.sh" "$work/true" > true.log 2>&1 || { cat true.log; fail "rig-reconstruct.sh"; }
cat true.log
for f in true/depth.png true/depth-colour.png true/face.ply; do [ -s "$f" ] || fail "$f missing"; done
vertices=$(sed -n 's/^element vertex \([0-9]*\)/\1/p' true/face.ply | head -1)
[ "${vertices:-0}" -gt 60000 ] || fail "PLY has ${vertices:-0} points"
c=$(figure true.log "face coverage"); w1=$(figure true.log "within 1 mm"); w05=$(figure true.log "within 0.5 mm")
g=$(sed -n 's/.*gross (> 10 mm) \([0-9.]*\) %.*/\1/p' true.log)
at_least "$c" 90 || fail "coverage $c %"
at_least "$w1" 95 || fail "within 1 mm $w1 %"
at_least "$w05" 75 || fail "within 0.5 mm $w05 %"
below "$g" 0.5 || fail "gross $g %"
file true/depth-colour.png | grep -q "8-bit/color RGB" || fail "colour picture: $(file true/depth-colour.png)"
file true/depth.png | grep -q "16-bit grayscale" || fail "depth map: $(file true/depth.png)"

echo "== rig calibration from board views (12 of 001's positions)"
COUNT=12 STRICT=1 "$root/pipelines/calibrate-rig.sh" "$work/calibrated.yaml" > calibration.log 2>&1 || {
  cat calibration.log; fail "calibrate-rig.sh"; }
grep -E "^rig calibration|001 checks" calibration.log
grep -q "FAIL" calibration.log && fail "a 001 check failed"
rms=$(sed -n 's/.*joint RMS \([0-9.]*\) px (.*/\1/p' calibration.log | head -1)
below "$rms" 0.3 || fail "joint RMS $rms px"

echo "== reconstruction with the calibrated rig"
CAPTURE=true/capture RIG=calibrated.yaml "$root/pipelines/rig-reconstruct.sh" "$work/calibrated" > calibrated.log 2>&1 || {
  cat calibrated.log; fail "rig-reconstruct.sh with the calibrated rig"; }
laser3d-depth-view --input calibrated/depth.png --output calibrated/check.png --truth true/capture/truth.tiff \
  --rig calibrated.yaml --truth-rig true/capture/rig.yaml > score.log
cat score.log
w1=$(figure score.log "within 1 mm"); w05=$(figure score.log "within 0.5 mm"); c=$(figure score.log "face coverage")
g=$(sed -n 's/.*gross (> 10 mm) \([0-9.]*\) %.*/\1/p' score.log)
at_least "$w1" 95 || fail "calibrated rig: within 1 mm $w1 %"
at_least "$w05" 75 || fail "calibrated rig: within 0.5 mm $w05 %"
at_least "$c" 90 || fail "calibrated rig: coverage $c %"
below "$g" 0.5 || fail "calibrated rig: gross $g %"

docs=/usr/share/doc/opencv-doc/examples/data
if [ -f "$docs/left01.jpg" ]; then
  echo "== opencv-doc stereo photographs as a two-camera rig (25 mm squares assumed)"
  laser3d-calibrate-rig --board 9x6 --square 25 --camera "$docs/left[0-9]*.jpg" --camera "$docs/right[0-9]*.jpg" \
    -o pair.yaml > pair.log 2>&1 || { cat pair.log; fail "opencv-doc pair"; }
  grep -E "^rig calibration|centre \(" pair.log
  rms=$(sed -n 's/.*joint RMS \([0-9.]*\) px (.*/\1/p' pair.log | head -1)
  below "$rms" 0.3 || fail "opencv-doc joint RMS $rms px"
  baseline=$(sed -n 's/.*centre (\([-0-9.]*\), \([-0-9.]*\), \([-0-9.]*\)) mm.*/\1 \2 \3/p' pair.log |
             awk '{ printf "%.3f", sqrt($1 * $1 + $2 * $2 + $3 * $3) / 25 }')
  at_least "$baseline" 3.0 && below "$baseline" 3.7 || fail "opencv-doc baseline $baseline squares"
else
  echo "(opencv-doc not installed: real-photograph rig calibration skipped)"
fi

echo "== bad input"
if CAPTURE=$work/nothing RIG=calibrated.yaml "$root/pipelines/rig-reconstruct.sh" x > bad.log 2>&1; then
  fail "a missing capture folder was accepted"; fi
grep -q "does not exist" bad.log || { cat bad.log; fail "missing capture message"; }
cap=true/capture
# a rig file of two cameras, a pad for camera 3
awk 'BEGIN { skip = 0 } /^camera_[234]_/ { skip = 1 } /^camera_[01]_/ { skip = 0 } !skip' "$cap/rig.yaml" |
  sed 's/camera_count: 5/camera_count: 2/' > two.yaml
if gst-launch-1.0 -q multiviewstereo name=s rig-file=two.yaml ! fakesink \
    filesrc location=$cap/cam0.pgm ! pnmdec ! s.sink_0 filesrc location=$cap/cam3.pgm ! pnmdec ! s.sink_3 > pad.log 2>&1; then
  fail "a pad without a camera in the rig file was accepted"; fi
grep -q "sink_3: rig file 'two.yaml' has no camera 3 (key 'camera_3_camera_matrix'" pad.log || { cat pad.log; fail "pad message"; }
if gst-launch-1.0 -q multiviewstereo name=s rig-file=$cap/rig.yaml min-depth=-5 ! fakesink \
    filesrc location=$cap/cam0.pgm ! pnmdec ! s.sink_0 filesrc location=$cap/cam1.pgm ! pnmdec ! s.sink_1 > range.log 2>&1; then
  fail "a depth range behind the cameras was accepted"; fi
grep -q "behind or at the cameras" range.log || { cat range.log; fail "depth range message"; }
# cameras at 25 and 20 frames/s (t = 0, 40, 80 ms and 0, 50, 100 ms): only the frames at t = 0
# pair within max-skew 1 ms. A head frame is dropped, with a warning, when the other camera's head
# is newer by more than max-skew: 40 ms (sink_0, behind 50), then 50 ms (sink_1, behind 80), then
# 80 ms (sink_0, behind 100); 100 ms is left at EOS with no newer frame to be dropped for. Exactly
# those three, in that order.
gst-launch-1.0 -m multiviewstereo name=s rig-file=$cap/rig.yaml max-skew=1000000 ! fakesink \
  multifilesrc location=$cap/cam0.pgm loop=true num-buffers=3 caps=image/x-portable-graymap,framerate=25/1 ! pnmdec ! s.sink_0 \
  multifilesrc location=$cap/cam1.pgm loop=true num-buffers=3 caps=image/x-portable-graymap,framerate=20/1 ! pnmdec ! s.sink_1 \
  > skew.log 2>&1 || { cat skew.log; fail "skew pipeline"; }
sets=$(grep -c "multiviewstereo-set" skew.log || true)
drops=$(grep -c "no partner within max-skew" skew.log || true)
[ "$sets" = 1 ] || { cat skew.log; fail "$sets sets paired (expected 1)"; }
dropped=$(sed -n 's/.*\(sink_[0-9]\): frame at running time \([0-9:.]*\) dropped (no partner within max-skew.*/\1 \2/p' skew.log | tr '\n' ',')
[ "$drops" = 3 ] || { cat skew.log; fail "$drops frames reported dropped (expected 3)"; }
[ "$dropped" = "sink_0 0:00:00.040000000,sink_1 0:00:00.050000000,sink_0 0:00:00.080000000," ] ||
  { cat skew.log; fail "dropped $dropped (expected sink_0 at 40 ms, sink_1 at 50 ms, sink_0 at 80 ms)"; }
echo "PASS"
