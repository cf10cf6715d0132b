#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# gst-laser3d: the line-laser conveyor scanner of 000 as one gst-launch pipeline.
#
#   camera ! laserpeak axis=columns ! linetriangulate (000 eq. 1-3 or laser plane; eq. 4 motion)
#     ! tee ! pointcloudsink (PLY of the whole scan)
#           ! heightmap ! pngenc (16-bit range image + grid YAML)
# With two cameras (CAMERAS="left right", 000 shortage 2: occlusion) each has its own
# laserpeak ! linetriangulate branch, calibrated into the same scan frame, and cloudmerge joins
# them without duplicates.
#
# Usage:   ./pipelines/conveyor-scan.sh [OUTDIR]        (inside `meson devenv -C build -w .`)
# Writes:  OUTDIR/scan.ply, OUTDIR/scan-map.png (GRAY16, z = z_offset + value x z_scale mm, 0 =
#          no data) and OUTDIR/scan-map.yaml (its grid)
# Env:     PRESET=blocks|bottle|mixed|slabs|empty   synthetic scene (default blocks), or
#          SCENE_FILE=file      a laserscenesrc scene file listing the objects, or
#          DEVICE=/dev/videoN   a real camera (GRAY8/YUY2 640x480; one camera, CAMERAS its side,
#                               CAMERA its own intrinsics from calibrate-camera.sh), checked first (missing, busy or without the format: one line, exit 2);
#                               a missing line calibration is made first, its instructions on the
#                               terminal
#          CAMERAS="left" or "left right"     (default left)
#          MODEL=plane|poly     calibration to use (default plane)
#          CALIB=dir            line-plane-<side>.yaml / line-poly-<side>.yaml (default OUTDIR;
#                               made by calibrate-line-laser.sh when missing)
#          CAMERA=file          camera intrinsics (default pipelines/calib/conveyor-camera-640x480.yaml)
#          SPEED=50             belt speed, mm/s (000 eq. 4)
#          FRAMES=150           frames to scan (30 fps)
#          PIXEL=0.5            height-map pixel, mm
#          EXTENT="x0 x1 y0 y1" height-map extent in mm (default: the data's)
#          PEAK="axis=columns"  laserpeak properties
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
OUT=${1:-.}
PRESET=${PRESET:-blocks}
CAMERAS=${CAMERAS:-left}
MODEL=${MODEL:-plane}
CALIB=${CALIB:-$OUT}
CAMERA=${CAMERA:-$here/calib/conveyor-camera-640x480.yaml}
SPEED=${SPEED:-50}
FRAMES=${FRAMES:-150}
PIXEL=${PIXEL:-0.5}
PEAK=${PEAK:-axis=columns}
. "$here/common.sh"
case "$MODEL" in
  plane) model_file=line-plane ;;
  poly) model_file=line-poly ;;
  *) die "MODEL must be plane or poly" ;;
esac
CAMERA_CAPS="video/x-raw,width=640,height=480"
if [ -n "${DEVICE:-}" ]; then
  [ "$(wc -w <<< "$CAMERAS")" = 1 ] || die "DEVICE=$DEVICE is one camera: set CAMERAS to its side (left or right), not \"$CAMERAS\""
  require_camera "$CAMERA_CAPS" CAMERA "DEVICE=$DEVICE $(pipelines_dir)/calibrate-camera.sh camera.yaml"
fi
mkdir -p "$OUT" "$CALIB"

extent=""
if [ -n "${EXTENT:-}" ]; then
  read -r x0 x1 y0 y1 <<< "$EXTENT"
  extent="x-min=$x0 x-max=$x1 y-min=$y0 y-max=$y1"
fi

branches=()
seed=1
for side in $CAMERAS; do
  if [ ! -f "$CALIB/$model_file-$side.yaml" ]; then
    echo ">> no $CALIB/$model_file-$side.yaml: calibrating the $side camera first"
    if [ -n "${DEVICE:-}" ]; then
      # the real camera's calibration asks for slabs and boards: its instructions on the terminal
      SIDE=$side CAMERA=$CAMERA PEAK=$PEAK "$here/calibrate-line-laser.sh" "$CALIB" | tee "$CALIB/calibration-$side.log"
    else
      SIDE=$side CAMERA=$CAMERA PEAK=$PEAK "$here/calibrate-line-laser.sh" "$CALIB" > "$CALIB/calibration-$side.log"
    fi
  fi
  if [ -n "${DEVICE:-}" ]; then
    src="v4l2src device=$DEVICE num-buffers=$FRAMES ! $CAMERA_CAPS ! videoconvert ! video/x-raw,format=GRAY8"
  else
    src="laserscenesrc scene=conveyor conveyor-preset=$PRESET ${SCENE_FILE:+scene-file=$SCENE_FILE} camera=$side speed=$SPEED seed=$seed num-buffers=$FRAMES"
  fi
  branches+=("$src ! laserpeak $PEAK ! linetriangulate calibration-file=$CALIB/$model_file-$side.yaml camera-file=$CAMERA speed=$SPEED")
  seed=$((seed + 1))
done

# heightmap writes the PNG and its grid itself (atomically; with a live camera also a snapshot
# every 10 s, like the PLY's every second): a scan stopped early keeps both. Its sink does not wait
# for preroll: heightmap only produces at EOS.
tail="tee name=cloud cloud. ! queue ! pointcloudsink location=$OUT/scan.ply \
cloud. ! queue ! heightmap pixel-size=$PIXEL $extent location=$OUT/scan-map.yaml \
image-location=$OUT/scan-map.png ! fakesink async=false"
if [ "${#branches[@]}" -eq 1 ]; then
  pipeline="${branches[0]} ! $tail"
else
  pipeline="cloudmerge name=merge ! $tail"
  for b in "${branches[@]}"; do pipeline="$pipeline $b ! merge."; done
fi
echo ">> gst-launch-1.0 -e $pipeline"
# shellcheck disable=SC2086
gst-launch-1.0 -q -e $pipeline
echo ">> wrote $OUT/scan.ply, $OUT/scan-map.png, $OUT/scan-map.yaml"
