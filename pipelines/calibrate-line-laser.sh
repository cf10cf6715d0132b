#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# gst-laser3d: calibration of the line-laser conveyor scanner of 000, both models.
#
#  1. polynomial model (000 section 3.1, eq. 1-3): flat slabs of known height and width pass
#     under the line; laser3d-calibrate-line-poly fits Z(x_offset) and ratio(x_offset);
#  2. laser-plane model: a checkerboard lying on the belt (world frame), the same board moved
#     along the conveyor (motion direction), and tilted boards lit by the line (the sheet by
#     PnP + RANSAC); laser3d-calibrate-laser-plane.
# docs/calibration.md ("Line-laser scanner (000)") explains every step and the files.
#
# Usage:   ./pipelines/calibrate-line-laser.sh [OUTDIR]       (inside `meson devenv -C build -w .`)
# Writes:  OUTDIR/line-poly-$SIDE.yaml, OUTDIR/line-plane-$SIDE.yaml, OUTDIR/*-$SIDE.txt reports
# Env:     SIDE=left|right    the camera: left = upstream (looks along the motion), right =
#                             downstream (default left)
#          CAMERA=file        camera intrinsics (default pipelines/calib/conveyor-camera-640x480.yaml,
#                             the synthetic camera's; with DEVICE your own: calibrate-camera.sh)
#          SCENE_CAMERA=file  synthetic only: the camera laserscenesrc renders with (default the
#                             same file), so CAMERA can be one calibrated from its frames
#          DEVICE=/dev/videoN real camera (GRAY8/YUY2 640x480): the script asks you to place the
#                             slabs and boards and press Enter (default: synthetic, laserscenesrc);
#                             the camera is checked before anything is asked
#          SLABS=file         scene file of your slabs (default: the `slabs` preset, 300 mm wide
#                             slabs of 10, 25, 40, 60 mm)
#          BOARD=9x6 SQUARE=20  checkerboard inner corners and square size (mm)
#          PEAK="axis=columns"  laserpeak properties (the same as in the scan)
#          DEGREE=2           polynomial degree (000: 2)
#          SLAB_PLANE=1       also the laser plane from the slabs of step 1 (method 3 of
#                             docs/calibration.md): OUTDIR/line-plane-slabs-$SIDE.yaml
#          KEEP=dir           keep the calibration frames in dir
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
OUT=${1:-.}
SIDE=${SIDE:-left}
CAMERA=${CAMERA:-$here/calib/conveyor-camera-640x480.yaml}
SCENE_CAMERA=${SCENE_CAMERA:-$here/calib/conveyor-camera-640x480.yaml}
BOARD=${BOARD:-9x6}
SQUARE=${SQUARE:-20}
PEAK=${PEAK:-axis=columns}
DEGREE=${DEGREE:-2}
. "$here/common.sh"
[ -z "${DEVICE:-}" ] || require_camera "video/x-raw,width=640,height=480" CAMERA "DEVICE=$DEVICE $(pipelines_dir)/calibrate-camera.sh camera.yaml"
mkdir -p "$OUT"
work=${KEEP:-$(mktemp -d)}
mkdir -p "$work"
cleanup() { [ -n "${KEEP:-}" ] || rm -rf "$work"; }
trap cleanup EXIT

case "$SIDE" in
  left) camera_side=upstream ;;
  right) camera_side=downstream ;;
  *) echo "SIDE must be left or right" >&2; exit 2 ;;
esac
case " $PEAK " in *" axis=rows "*) geometry=rows ;; *) geometry=columns ;; esac
cols=${BOARD%x*}
rows=${BOARD#*x}

capture() { # name frames: real camera frames into $work/name-%03d.png
  read -r -p ">> $1: place it, then press Enter " _
  gst-launch-1.0 -q v4l2src device="$DEVICE" num-buffers="$2" ! videoconvert ! \
    video/x-raw,format=GRAY8,width=640,height=480 ! pngenc ! multifilesink location="$work/$1-%03d.png"
}

scene="camera=$SIDE camera-file=$SCENE_CAMERA"
board="scene=plane checkerboard-cols=$cols checkerboard-rows=$rows checkerboard-square=$SQUARE $scene"
render() { # name poses laser frames
  gst-launch-1.0 -q laserscenesrc $board plane-laser="$3" plane-poses="$2" num-buffers="$4" ! \
    video/x-raw,format=GRAY8 ! pngenc ! multifilesink location="$work/$1-%03d.png"
}

echo "== 1. polynomial model from slabs ($SIDE camera)"
slab_args=()
[ -n "${SLABS:-}" ] && slab_args=(--slabs "$SLABS")
if [ -n "${DEVICE:-}" ]; then
  capture slabs 150
  laser3d-calibrate-line-poly --camera "$CAMERA" --camera-side "$camera_side" --degree "$DEGREE" \
    --peak "$PEAK" "${slab_args[@]}" --report "$OUT/line-poly-$SIDE.txt" \
    -o "$OUT/line-poly-$SIDE.yaml" "$work/slabs-*.png"
else
  # the slabs preset moves through the line at 50 mm/s: 150 frames see every slab
  gst-launch-1.0 -q laserscenesrc scene=conveyor conveyor-preset=slabs $scene num-buffers=150 \
    ${SLABS:+scene-file=$SLABS} ! laserpeak $PEAK ! pointcloudsink format=csv location="$work/slabs.csv"
  laser3d-calibrate-line-poly --camera "$CAMERA" --camera-side "$camera_side" --degree "$DEGREE" \
    "${slab_args[@]}" --profiles "$work/slabs.csv" --size 640x480 --geometry "$geometry" \
    --report "$OUT/line-poly-$SIDE.txt" -o "$OUT/line-poly-$SIDE.yaml"
fi

echo "== 2. laser-plane model from checkerboards ($SIDE camera)"
if [ -n "${DEVICE:-}" ]; then
  echo "   laser OFF: the board flat on the belt, its centre at the world origin"
  capture floor 1
  echo "   laser OFF: move the board 10 mm along the conveyor before each capture (5 captures)"
  for k in 0 1 2 3 4; do capture "motion$k" 1; done
  echo "   the board tilted in front of the camera, crossing the laser line: each pose twice,"
  echo "   laser ON then laser OFF (5 poses)"
  for k in 0 1 2 3 4; do capture "on$k" 1; capture "off$k" 1; done
else
  render floor "$(laser3d-line-board-poses --camera "$SIDE" --floor 0,0)" none 1
  render motion "$(laser3d-line-board-poses --camera "$SIDE" --motion 0,-20,10,5)" none 5
  render on "$(laser3d-line-board-poses --camera "$SIDE" --sheet)" line 5
  render off "$(laser3d-line-board-poses --camera "$SIDE" --sheet)" none 5
fi
laser3d-calibrate-laser-plane --camera "$CAMERA" --board "$BOARD" --square "$SQUARE" \
  --camera-side "$camera_side" --peak "$PEAK" --floor "$work/floor-*.png" \
  --motion "$work/motion*.png" --motion-step 10 --views "$work/on*.png" --laser-off "$work/off*.png" \
  -o "$OUT/line-plane-$SIDE.yaml" | tee "$OUT/line-plane-$SIDE.txt"
if [ -n "${SLAB_PLANE:-}" ]; then
  echo "== 3. laser-plane model from the slabs of known height ($SIDE camera)"
  if [ -n "${DEVICE:-}" ]; then slab_frames="$work/slabs-*.png"; else
    slab_frames="laserscenesrc scene=conveyor conveyor-preset=slabs $scene num-buffers=150 ${SLABS:+scene-file=$SLABS}"
  fi
  laser3d-calibrate-laser-plane --camera "$CAMERA" --board "$BOARD" --square "$SQUARE" \
    --camera-side "$camera_side" --peak "$PEAK" --floor "$work/floor-*.png" "${slab_args[@]}" \
    --slab-frames "$slab_frames" -o "$OUT/line-plane-slabs-$SIDE.yaml" | tee "$OUT/line-plane-slabs-$SIDE.txt"
fi
echo "== wrote $OUT/line-poly-$SIDE.yaml and $OUT/line-plane-$SIDE.yaml"
