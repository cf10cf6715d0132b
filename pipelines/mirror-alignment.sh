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
# Sensitivity: the ring's ellipticity grows with the square of the tilt; at 200 mm with the
# PIRATE camera, major - minor is about 0.027 px x tilt^2 (tilt in deg: 0.03 px at 1 deg,
# 0.24 px at 3 deg, 0.69 px at 5 deg, measured on the synthetic ring), so the default tolerance
# of laser3d-mirror-align (0.05 px) says ALIGNED below about 1.4 deg; the `tilt` column, from
# the ellipse's shape and the cone half angle, reads smaller tilts (1.0 deg rendered reads 1.01).
# The synthetic demo therefore shows a 3 deg misalignment, which the ALIGNED test sees.
#
# Usage:   ./pipelines/mirror-alignment.sh                    (inside `meson devenv -C build -w .`)
# Env:     DEVICE=/dev/videoN   real camera, YUY2 640x480 (default: a synthetic ring), checked first (missing, busy or without the format: one line, exit 2)
#          CAMERA=file          camera file (default pipelines/calib/pirate-camera-640x480.yaml,
#                               the synthetic camera's; with DEVICE your own: calibrate-camera.sh)
#          DISTANCE=mm          target distance from the camera centre: radii in mm too (200)
#          FRAMES=n             stop after n frames (real camera: until Ctrl-C)
#          PHI=deg OMEGA=deg    synthetic only: the mirror's misalignment to show (3.0, 0.1)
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
  SOURCE="laserscenesrc scene=plane plane-poses=$DISTANCE,0,0 cone-phi=${PHI:-3.0} cone-omega=${OMEGA:-0.1} \
num-buffers=$FRAMES ! video/x-raw,format=YUY2,width=640,height=480"
  frames=(--frames "$FRAMES")
  echo ">> synthetic ring on a plane at $DISTANCE mm, mirror misaligned by phi ${PHI:-3.0}, omega ${OMEGA:-0.1} deg (ALIGNED below ~1.4 deg at the default tolerance)"
fi

exec laser3d-mirror-align --camera-file "$CAMERA" --source "$SOURCE" --plane-distance "$DISTANCE" "${frames[@]}"
