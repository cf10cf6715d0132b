#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# gst-laser3d: mirror alignment aid of the pipe sensor (002 III.C.2, appendix G.0.2).
#
# With the camera perpendicular to a flat target (align it first, e.g. with the PnP step of
# G.0.2), the laser ring on the target must be a circle when the projector axis is parallel to
# the optical axis. This prints, live, the major and minor radii of an ellipse fitted to the ring
# (undistorted with the camera file), their difference and its running mean; turn the mirror
# screws until it says ALIGNED. Ctrl-C to stop.
#
# Usage:   ./pipelines/mirror-alignment.sh                    (inside `meson devenv -C build -w .`)
# Env:     DEVICE=/dev/videoN   real camera, YUY2 640x480 (default: a synthetic ring), checked first (missing, busy or without the format: one line, exit 2)
#          CAMERA=file          camera file (default pipelines/calib/pirate-camera-640x480.yaml,
#                               the synthetic camera's; with DEVICE your own: calibrate-camera.sh)
#          DISTANCE=mm          target distance from the camera centre: radii in mm too (200)
#          FRAMES=n             stop after n frames (real camera: until Ctrl-C)
#          PHI=deg OMEGA=deg    synthetic only: the mirror's misalignment to show (1.0, 0.1)
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
CAMERA=${CAMERA:-$here/calib/pirate-camera-640x480.yaml}
DISTANCE=${DISTANCE:-200}
. "$here/common.sh"

if [ -n "${DEVICE:-}" ]; then
  require_camera "video/x-raw,format=YUY2,width=640,height=480" CAMERA "DEVICE=$DEVICE $(pipelines_dir)/calibrate-camera.sh camera.yaml"
  SOURCE="v4l2src device=$DEVICE ! video/x-raw,format=YUY2,width=640,height=480"
  frames=(--frames "${FRAMES:-0}")
else
  FRAMES=${FRAMES:-15}
  SOURCE="laserscenesrc scene=plane plane-poses=$DISTANCE,0,0 cone-phi=${PHI:-1.0} cone-omega=${OMEGA:-0.1} \
num-buffers=$FRAMES ! video/x-raw,format=YUY2,width=640,height=480"
  frames=(--frames "$FRAMES")
  echo ">> synthetic ring on a plane at $DISTANCE mm, mirror misaligned by phi ${PHI:-1.0}, omega ${OMEGA:-0.1} deg"
fi

exec laser3d-mirror-align --camera-file "$CAMERA" --source "$SOURCE" --plane-distance "$DISTANCE" "${frames[@]}"
