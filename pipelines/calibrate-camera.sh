#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# gst-laser3d: camera calibration of the pipe sensor (002 III.C.1, appendix G.0.1).
#
# Captures checkerboard views and calibrates the camera with laser3d-calibrate-camera
# (cv::calibrateCamera, or cv::fisheye::calibrate with FISHEYE=1), printing the reprojection
# error of every view, rejecting bad ones, and writing the camera file atomically. 002
# calibrates at the camera's full resolution (1280x960) and runs at 640x480: the elements scale
# the file to the stream themselves.
#
# Usage:   ./pipelines/calibrate-camera.sh [camera.yaml]     (inside `meson devenv -C build -w .`)
# Env:     DEVICE=/dev/videoN   real camera; hold the board at ~FRAMES different poses, one
#                               capture every INTERVAL seconds (default: synthetic views); the
#                               camera is checked first (missing, busy or without the format: one line, exit 2)
#          WIDTH, HEIGHT        capture size (1280x960), FORMAT (YUY2)
#          FRAMES=n             views to capture (20), INTERVAL=s (2)
#          BOARD=9x6            inner corners, SQUARE=mm (25; synthetic: 20)
#          FISHEYE=1            fisheye model
#          PREVIEW=1            show the camera while capturing (autovideosink)
#          KEEP=dir             keep the captured PNG views in dir
#          SCENE_CAMERA=file    synthetic only: the camera laserscenesrc films the board with
#                               (default its own, pipelines/calib/pirate-camera-640x480.yaml)
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
. "$here/common.sh"
OUTPUT=${1:-camera.yaml}
FRAMES=${FRAMES:-20}
INTERVAL=${INTERVAL:-2}
BOARD=${BOARD:-9x6}
EXTRA=()
[ "${FISHEYE:-0}" = 1 ] && EXTRA+=(--fisheye)
CAPS="video/x-raw,format=${FORMAT:-YUY2},width=${WIDTH:-1280},height=${HEIGHT:-960}"
[ -z "${DEVICE:-}" ] || require_camera "$CAPS"

views=${KEEP:-$(mktemp -d)}
mkdir -p "$views"
cleanup() { [ -n "${KEEP:-}" ] || rm -rf "$views"; }
trap cleanup EXIT

if [ -n "${DEVICE:-}" ]; then
  SQUARE=${SQUARE:-25}
  preview=""
  [ "${PREVIEW:-0}" = 1 ] && preview="t. ! queue ! videoconvert ! autovideosink sync=false"
  echo ">> $DEVICE: move the ${BOARD} board (${SQUARE} mm squares) to a new pose every ${INTERVAL} s; $FRAMES views"
  # shellcheck disable=SC2086
  gst-launch-1.0 -q v4l2src device="$DEVICE" ! $CAPS ! tee name=t \
    t. ! queue ! videorate drop-only=true ! "video/x-raw,framerate=1/$INTERVAL" ! videoconvert ! \
    video/x-raw,format=GRAY8 ! pngenc ! multifilesink location="$views/view-%03d.png" max-files="$FRAMES" \
    $preview &
  capture=$!
  # stop after FRAMES views
  while [ "$(ls "$views" | wc -l)" -lt "$FRAMES" ] && kill -0 "$capture" 2>/dev/null; do sleep 0.5; done
  kill -INT "$capture" 2>/dev/null || true
  wait "$capture" 2>/dev/null || true
else
  SQUARE=${SQUARE:-20}
  # synthetic: the 002 camera (laserscenesrc's default, pipelines/calib/pirate-camera-640x480.yaml)
  # looking at a 9x6 board in 12 poses (distance mm, tilt x, tilt y deg, offset x, y mm)
  POSES="300,0,0;325,25,0,-60,-40;350,-25,0,60,40;375,0,25,-60,40;300,0,-25,60,-40;325,20,20,0,-50;"
  POSES+="350,-20,20,0,50;375,20,-20,-70,0;300,-20,-20,70,0;325,10,-30,40,30;350,30,10,-40,-30;375,-10,30,30,-45"
  echo ">> synthetic checkerboard views (laserscenesrc scene=plane), 12 poses"
  gst-launch-1.0 -q laserscenesrc scene=plane plane-laser=none checkerboard-cols="${BOARD%x*}" \
    checkerboard-rows="${BOARD#*x}" checkerboard-square="$SQUARE" plane-poses="$POSES" num-buffers=12 \
    ${SCENE_CAMERA:+camera-file="$SCENE_CAMERA"} ! \
    videoconvert ! video/x-raw,format=GRAY8 ! pngenc ! multifilesink location="$views/view-%03d.png"
fi

laser3d-calibrate-camera --board "$BOARD" --square "$SQUARE" "${EXTRA[@]}" -o "$OUTPUT" "$views"/view-*.png
