#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# gst-laser3d: reconstruct one capture of the five-camera rig (001) with multiviewstereo.
#
# Reads the five PGM files of one capture (what the rig's boards write, 001 section 3.3:
# cam0.pgm = the reference, cam1.pgm .. camN.pgm), runs multiviewstereo with the rig file, and
# writes a 16-bit depth map, a colour picture of it with a scale bar in mm, and the point cloud:
#
#   OUT/depth.png          GRAY16 PNG: depth = DEPTH_SCALE x value mm (0 = no depth), undistorted
#                          reference camera (its fx, fy, cx, cy are in the element's caps)
#   OUT/depth-colour.png   TURBO colours and a scale bar (laser3d-depth-view)
#   OUT/face.ply           the points in the reference camera's frame, mm (pointcloudsink)
#
# Usage:   ./pipelines/rig-reconstruct.sh [OUT]            (inside `meson devenv -C build -w .`)
# Env:     CAPTURE=dir      folder of one capture (cam0.pgm ...); a missing folder or cam0.pgm is
#                           an error. Default: the synthetic rig, rendered into OUT/capture by
#                           laser3d-rig-scene with its true rig file and exact depth
#          RIG=rig.yaml     rig file (laser3d-calibrate-rig); required with CAPTURE
#          MIN_DEPTH=mm MAX_DEPTH=mm   depth range searched (330, 520: a face at 0.4 m)
#          WINDOW=px        matching window (7), DEPTH_SCALE=mm per level (0.02)
#          THREADS=n        threads of multiviewstereo (1)
set -euo pipefail
. "$(dirname "$0")/common.sh"
refuse_device "the rig's capture comes from CAPTURE=dir (cam0.pgm, cam1.pgm, ...)"
for tool in laser3d-rig-scene laser3d-depth-view gst-launch-1.0; do
  command -v "$tool" >/dev/null || {
    echo "rig-reconstruct.sh: $tool not found (run inside meson devenv -C build -w ., or install)" >&2
    exit 2
  }
done

OUT=${1:-rig-reconstruction}
MIN_DEPTH=${MIN_DEPTH:-330}
MAX_DEPTH=${MAX_DEPTH:-520}
WINDOW=${WINDOW:-7}
DEPTH_SCALE=${DEPTH_SCALE:-0.02}
THREADS=${THREADS:-1}
mkdir -p "$OUT"

truth=()
if [ -z "${CAPTURE:-}" ]; then
  CAPTURE=$OUT/capture
  mkdir -p "$CAPTURE"
  RIG=${RIG:-$CAPTURE/rig.yaml}
  echo ">> synthetic capture: laser3d-rig-scene -> $CAPTURE (true rig: $RIG)"
  laser3d-rig-scene --output "$CAPTURE" --rig-file "$RIG" --truth "$CAPTURE/truth.tiff" >/dev/null
  truth=(--truth "$CAPTURE/truth.tiff")
else
  [ -d "$CAPTURE" ] || { echo "rig-reconstruct: capture folder '$CAPTURE' does not exist" >&2; exit 1; }
  [ -n "${RIG:-}" ] || { echo "rig-reconstruct: set RIG=rig.yaml (the rig file of these cameras)" >&2; exit 1; }
fi
[ -f "$CAPTURE/cam0.pgm" ] || { echo "rig-reconstruct: $CAPTURE/cam0.pgm (the reference camera) is missing" >&2; exit 1; }
[ -f "$RIG" ] || { echo "rig-reconstruct: rig file '$RIG' does not exist" >&2; exit 1; }

# one branch per camera file that exists: cam0.pgm, cam1.pgm, ...
sources=""
n=0
while [ -f "$CAPTURE/cam$n.pgm" ]; do
  sources="$sources filesrc location=$CAPTURE/cam$n.pgm ! pnmdec ! s.sink_$n"
  n=$((n + 1))
done
[ "$n" -ge 2 ] || { echo "rig-reconstruct: need cam0.pgm and at least cam1.pgm in $CAPTURE" >&2; exit 1; }
echo ">> $n views, rig $RIG, depth $MIN_DEPTH..$MAX_DEPTH mm"

# the two outputs are pushed from one thread, like a demuxer's: a queue after each
# shellcheck disable=SC2086
gst-launch-1.0 -q multiviewstereo name=s rig-file="$RIG" min-depth="$MIN_DEPTH" max-depth="$MAX_DEPTH" \
    window="$WINDOW" depth-scale="$DEPTH_SCALE" n-threads="$THREADS" \
  ! queue ! videoconvert ! video/x-raw,format=GRAY16_BE ! pngenc ! filesink location="$OUT/depth.png" \
  s.cloud ! queue ! pointcloudsink location="$OUT/face.ply" \
  $sources

laser3d-depth-view --input "$OUT/depth.png" --output "$OUT/depth-colour.png" --scale "$DEPTH_SCALE" "${truth[@]}"
echo ">> $OUT/depth.png, $OUT/depth-colour.png, $OUT/face.ply"
