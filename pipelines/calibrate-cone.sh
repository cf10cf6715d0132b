#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# gst-laser3d: characterisation of the laser cone (002 III.C.3, appendix G.0.3).
#
# Rings of the laser cone on a flat target perpendicular to the optical axis at several known
# distances (a micrometer stage as in 002 Fig. G.3) give the apex, axis and half angle by least
# squares; the result is the sensor file conetriangulate reads (written atomically).
#
# Usage:   ./pipelines/calibrate-cone.sh [sensor.yaml]        (inside `meson devenv -C build -w .`)
# Env:     DEVICE=/dev/videoN   real camera, YUY2 640x480: the script asks you to set each
#                               distance and press Enter (default: synthetic rings); the camera
#                               is checked first (missing, busy or without the format: one line, exit 2)
#          CAMERA=file          camera file (default pipelines/calib/pirate-camera-640x480.yaml,
#                               the synthetic camera's; a real camera needs its own:
#                               calibrate-camera.sh)
#          DISTANCES="150 200 250 300 350"   target distances from the camera centre, mm
#          FRAMES=n             captures per distance (5), all used in the fit
#          POLARMAP="props"     extra polarmap properties if the rings fall outside its default
#                               0-255 px radial range (e.g. "radius-min=100 radius-max=380")
#          synthetic only: SENSOR="half_angle tz tx ty phi omega" to render
#                          (default 002 Table I with its misalignment: 17.4 76.3 1.4 0.8 1.0 0.1)
#          KEEP=dir             keep the ring images in dir
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
OUTPUT=${1:-sensor.yaml}
CAMERA=${CAMERA:-$here/calib/pirate-camera-640x480.yaml}
DISTANCES=${DISTANCES:-150 200 250 300 350}
FRAMES=${FRAMES:-5}
. "$here/common.sh"
CAPS="video/x-raw,format=YUY2,width=640,height=480"
[ -z "${DEVICE:-}" ] || require_camera "$CAPS" CAMERA "DEVICE=$DEVICE $(pipelines_dir)/calibrate-camera.sh camera.yaml"
rings=${KEEP:-$(mktemp -d)}
mkdir -p "$rings"
cleanup() { [ -n "${KEEP:-}" ] || rm -rf "$rings"; }
trap cleanup EXIT

read -r alpha tz tx ty phi omega <<< "${SENSOR:-17.4 76.3 1.4 0.8 1.0 0.1}"
args=()
for d in $DISTANCES; do
  if [ -n "${DEVICE:-}" ]; then
    read -r -p ">> set the target at $d mm from the camera centre, then press Enter " _
    gst-launch-1.0 -q v4l2src device="$DEVICE" num-buffers="$FRAMES" ! \
      $CAPS ! videoconvert ! video/x-raw,format=GRAY8 ! \
      pngenc ! multifilesink location="$rings/ring-${d}mm-%02d.png"
  else
    gst-launch-1.0 -q laserscenesrc scene=plane plane-poses="$d,0,0" cone-half-angle="$alpha" \
      cone-base-distance="$tz" cone-tx="$tx" cone-ty="$ty" cone-phi="$phi" cone-omega="$omega" \
      num-buffers="$FRAMES" ! videoconvert ! video/x-raw,format=GRAY8 ! pngenc ! \
      multifilesink location="$rings/ring-${d}mm-%02d.png"
  fi
  # every capture of a distance is one source: multifilesrc replays them
  args+=(--ring "$d=multifilesrc location=$rings/ring-${d}mm-%02d.png stop-index=$((FRAMES - 1)) \
caps=image/png,framerate=15/1 ! pngdec ! videoconvert")
done
[ -z "${DEVICE:-}" ] && echo ">> synthetic rings: cone alpha $alpha deg, t_z $tz mm, t $tx/$ty mm, phi $phi, omega $omega deg"

laser3d-characterize-cone --camera-file "$CAMERA" --polarmap "${POLARMAP:-}" -o "$OUTPUT" "${args[@]}"
