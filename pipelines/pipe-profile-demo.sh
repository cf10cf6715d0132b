#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# gst-laser3d pipe-profiler demo (002, PIRATE): the whole profiler on one machine.
#
#   camera (synthetic: laserscenesrc scene=pipe; real: DEVICE=/dev/videoN, YUY2 640x480)
#     ! polarmap (undistortion + polar unwrap, one LUT) ! laserpeak (stripe per angle)
#     ! conetriangulate (cone triangulation + pipe fit) ! tee
#         -> pointcloudsink: $OUT/pipe.ply (every ring's points, mm, camera frame)
#         -> profileplot: $OUT/pipe-profile.png (cross-section of the last ring, fitted wall,
#            deviations coloured)
#   and the last camera frame as $OUT/pipe-camera.png; the pipe-fit messages in $OUT/pipe-fit.log.
# Prints the fitted diameter (mean over the rings) beside the true one.
#
# The synthetic scene: the 002 cone laser (Table I: half angle 17.4 deg, t_z 76.3 mm) in a
# 118 mm PVC pipe, the sensor 3 mm off the axis and tilted 1.5 deg, crawling forward at 40 mm/s
# toward a 2.5 mm dent, with the wiring's occluded sector and the undiffracted spot, seen by the
# 002 camera (f = 375.5 px at 640x480, YUY2 like the prototype's webcam).
#
# Usage:   ./pipelines/pipe-profile-demo.sh            (inside `meson devenv -C build -w .`)
# Env:     OUT=dir          output directory (default ./out)
#          FRAMES=n         frames (default 45: 3 s at 15 fps)
#          DEVICE=/dev/videoN   a real camera (YUY2 640x480) instead of the synthetic pipe, checked first (missing, busy or without the format: one line, exit 2);
#                               CAMERA and SENSOR must then be its own files
#          CAMERA=file      camera calibration (default pipelines/calib/pirate-camera-640x480.yaml,
#                           laserscenesrc's camera; calibrate yours with calibrate-camera.sh)
#          SENSOR=file      cone sensor file (default pipelines/calib/pirate-sensor.yaml;
#                           yours from calibrate-cone.sh)
#          NOMINAL=mm       nominal pipe diameter drawn in the plot (118)
#          PIPE_DIAMETER_MIN=mm, PIPE_DIAMETER_MAX=mm   the pipes polarmap's band must hold (default:
#                           any the camera sees; the band itself comes from CAMERA and SENSOR)
#          RADIUS_MIN=px, RADIUS_MAX=px   a band chosen by hand instead (they win over the sensor's)
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
OUT=${OUT:-out}
FRAMES=${FRAMES:-45}
CAMERA=${CAMERA:-$here/calib/pirate-camera-640x480.yaml}
SENSOR=${SENSOR:-$here/calib/pirate-sensor.yaml}
NOMINAL=${NOMINAL:-118}
# 002 III.B.3: only radii where the laser can be are mapped. polarmap works the band out from the
# sensor file: from just inside r_p = f_c tan(alpha) (117.7 px for Table I: no ray meets the cone
# inside it, and that is where the undiffracted spot and its glow sit) to the ring of the
# smallest pipe named, or the nearest wall the image shows (docs/elements/polarmap.md).
BAND="sensor-file=$SENSOR"
for v in PIPE_DIAMETER_MIN:pipe-diameter-min PIPE_DIAMETER_MAX:pipe-diameter-max \
         RADIUS_MIN:radius-min RADIUS_MAX:radius-max; do
  name=${v%%:*}
  [ -z "${!name:-}" ] || BAND+=" ${v#*:}=${!name}"
done
CAPS="video/x-raw,format=YUY2,width=640,height=480,framerate=15/1"
. "$here/common.sh"
[ -z "${DEVICE:-}" ] || require_camera "$CAPS" CAMERA "DEVICE=$DEVICE $(pipelines_dir)/calibrate-camera.sh camera.yaml" \
  SENSOR "DEVICE=$DEVICE CAMERA=camera.yaml $(pipelines_dir)/calibrate-cone.sh sensor.yaml"
mkdir -p "$OUT"
rm -f "$OUT"/pipe-frame-*.png "$OUT"/.plot-*.png "$OUT"/.camera-*.png "$OUT"/pipe-fit.log

TRUE_DIAMETER=""
if [ -n "${DEVICE:-}" ]; then
  SOURCE="v4l2src device=$DEVICE num-buffers=$FRAMES"
  echo ">> camera $DEVICE, $FRAMES frames, camera file $CAMERA, sensor file $SENSOR"
else
  # the dent is 120 mm ahead at 250 deg; the ring (Z ~ 112 mm) reaches it after ~3 s
  SOURCE="laserscenesrc scene=pipe num-buffers=$FRAMES seed=1 pipe-radius=59 \
    pipe-offset-x=3 pipe-offset-y=-1.5 pipe-tilt-y=1.5 speed=40 \
    dent-depth=2.5 dent-angle=250 dent-width=30 dent-length=40 dent-position=220 \
    occluded-start=168 occluded-width=6 spot-level=180 glow-level=12 \
    camera-file=$CAMERA sensor-file=$SENSOR"
  TRUE_DIAMETER=118
  echo ">> synthetic 118 mm pipe (002 Table I sensor), $FRAMES frames"
fi

# shellcheck disable=SC2086  # SOURCE is a list of words on purpose
gst-launch-1.0 -m -e $SOURCE ! $CAPS ! tee name=cam \
  cam. ! queue ! polarmap camera-file="$CAMERA" $BAND ! laserpeak ! \
    conetriangulate sensor-file="$SENSOR" ! tee name=cloud \
    cloud. ! queue ! pointcloudsink location="$OUT/pipe.ply" \
    cloud. ! queue ! profileplot width=640 height=480 nominal-diameter="$NOMINAL" ! videoconvert ! \
      pngenc ! multifilesink location="$OUT/.plot-%05d.png" max-files=1 \
  cam. ! queue ! videoconvert ! video/x-raw,format=GRAY8 ! pngenc ! \
    multifilesink location="$OUT/.camera-%05d.png" max-files=1 \
  | { grep 'pipe-fit,' || true; } > "$OUT/pipe-fit.log"
# (a failing pipeline has ended the script here: pipefail, its error printed by gst-launch-1.0)

for picture in plot:pipe-profile camera:pipe-camera; do
  last=$(compgen -G "$OUT/.${picture%%:*}-*.png" | sort | tail -n 1 || true)
  [ -n "$last" ] || die "the pipeline ended without a frame: no $OUT/${picture#*:}.png"
  mv "$last" "$OUT/${picture#*:}.png"
done

# summary of the pipe-fit messages: mean diameter, spread, ovality, deepest point
awk -v truth="$TRUE_DIAMETER" '
  function field(name,   t) {   # value of ", <name>=(type)<number>" in the message line
    if (!match($0, ", " name "=\\([a-z0-9]+\\)[-+0-9.e]+")) return "";
    t = substr($0, RSTART, RLENGTH); sub(/^.*\)/, "", t); return t + 0
  }
  BEGIN { deep = 1e9 }
  /valid=\(boolean\)true/ {
    d = field("diameter"); o = field("ovality"); v = field("deepest-deviation"); a = field("deepest-angle")
    n++; s += d; ss += d * d; so += o
    if (v < deep) { deep = v; deep_angle = a }
  }
  /valid=\(boolean\)false/ { invalid++ }
  END {
    if (n == 0) { print "no valid pipe fit (" invalid + 0 " rings without one)"; exit 1 }
    mean = s / n; var = ss / n - mean * mean; sd = sqrt(var > 0 ? var : 0)
    printf "fitted diameter %.3f mm (mean of %d rings, sd %.3f mm)", mean, n, sd
    if (truth != "") printf ", true %.3f mm, error %+.3f mm", truth, mean - truth
    printf "\nmean ovality %.4f; deepest point %.2f mm at %.1f deg\n", so / n, deep, deep_angle
  }' "$OUT/pipe-fit.log"
echo ">> wrote $OUT/pipe.ply, $OUT/pipe-profile.png (cross-section), $OUT/pipe-camera.png, $OUT/pipe-fit.log"
