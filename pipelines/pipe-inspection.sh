#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# gst-laser3d pipe inspection run (002 sensor + pipereport): a survey along the pipe and its
# report, the way pipe-inspection contractors hand it on (ASTM F3080: ovality, capacity,
# deflection along the pipe).
#
#   camera (synthetic: laserscenesrc along pipelines/scenes/pipe-run.yaml, a 118 mm pipe with
#   two dents and an oval stretch at known chainages; real: DEVICE=/dev/videoN, YUY2 640x480)
#     ! polarmap ! laserpeak ! conetriangulate (pipe fit + chainage = speed x time + ring depth)
#     ! pipereport: $OUT/report.html (one self-contained page), $OUT/report.csv (per ring),
#       $OUT/report-defects.csv, $OUT/report-map.png (unrolled deviation map),
#       $OUT/report-plot.png (diameter and ovality against chainage)
# Prints the defect list beside the scene's true dents.
#
# Usage:   ./pipelines/pipe-inspection.sh [OUT]      (inside `meson devenv -C build -w .`)
# Env:     OUT=dir          output directory (default ./out; the first argument wins)
#          FRAMES=n         rings (default 60: 5 mm apart, 300 mm of pipe)
#          SPEED=mm/s       the crawler's speed (default 150: 5 mm per ring at 30 fps); on a robot
#                           with an odometer, attach Laser3dScanPositionMeta and use
#                           conetriangulate position-source=meta instead
#          THRESHOLD=mm     deviation of a listed defect (default 1)
#          NOMINAL=mm       nominal diameter of the capacity loss (default 118; 0 = the run's median)
#          DEVICE=/dev/videoN   a real camera (YUY2 640x480) instead of the synthetic pipe, checked
#                               first (missing, busy or without the format: one line, exit 2);
#                               CAMERA and SENSOR must then be its own files
#          CAMERA=file, SENSOR=file   calibrations (default pipelines/calib/, laserscenesrc's)
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
OUT=${1:-${OUT:-out}}
FRAMES=${FRAMES:-60}
SPEED=${SPEED:-150}
THRESHOLD=${THRESHOLD:-1}
NOMINAL=${NOMINAL:-118}
CAMERA=${CAMERA:-$here/calib/pirate-camera-640x480.yaml}
SENSOR=${SENSOR:-$here/calib/pirate-sensor.yaml}
SCENE=$here/scenes/pipe-run.yaml
CAPS="video/x-raw,format=YUY2,width=640,height=480,framerate=30/1"
. "$here/common.sh"
[ -z "${DEVICE:-}" ] || require_camera "$CAPS" CAMERA "DEVICE=$DEVICE $(pipelines_dir)/calibrate-camera.sh camera.yaml" \
  SENSOR "DEVICE=$DEVICE CAMERA=camera.yaml $(pipelines_dir)/calibrate-cone.sh sensor.yaml"
mkdir -p "$OUT"

if [ -n "${DEVICE:-}" ]; then
  SOURCE="v4l2src device=$DEVICE num-buffers=$FRAMES"
  echo ">> camera $DEVICE, $FRAMES rings at $SPEED mm/s, camera file $CAMERA, sensor file $SENSOR"
else
  SOURCE="laserscenesrc scene-file=$SCENE speed=$SPEED num-buffers=$FRAMES camera-file=$CAMERA sensor-file=$SENSOR"
  echo ">> synthetic 118 mm pipe run ($SCENE), $FRAMES rings at $SPEED mm/s"
fi

# -e: Ctrl-C on a live camera ends the run with EOS, so the report is still written
# shellcheck disable=SC2086  # SOURCE is a list of words on purpose
gst-launch-1.0 -q -e $SOURCE ! $CAPS ! polarmap camera-file="$CAMERA" ! laserpeak ! \
  conetriangulate sensor-file="$SENSOR" speed="$SPEED" ! \
  pipereport location="$OUT/report.html" threshold="$THRESHOLD" nominal-diameter="$NOMINAL" \
  title="Pipe inspection: $FRAMES rings"
[ -f "$OUT/report.html" ] || die "the pipeline ended without a report: no $OUT/report.html"

echo ">> defects (chainage mm, clock, depth mm):"
awk -F, 'NR > 1 { printf "   #%s %s at %s mm (%s to %s), %s o'"'"'clock (%s deg), %s mm deep\n", $1, $2, $3, $4, $5, $9, $7, $10 }' \
  "$OUT/report-defects.csv"
if [ -z "${DEVICE:-}" ]; then
  echo ">> the scene's dents (chainage mm, angle deg, depth mm):"
  sed -n 's/^ *- { depth_mm: \([0-9.]*\), angle_deg: \([0-9.]*\),.*position_mm: \([0-9.]*\) }/   \3 mm, \2 deg, \1 mm/p' "$SCENE"
fi
echo ">> wrote $OUT/report.html (open it in a browser), $OUT/report.csv, $OUT/report-defects.csv, $OUT/report-map.png, $OUT/report-plot.png"
