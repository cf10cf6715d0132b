#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# gst-laser3d: calibration of the five-camera rig (001 sections 3.5-3.6, 4.1.2).
#
# Checkerboard views that every camera took at the same instants -> every camera's intrinsics
# and its pose relative to the reference (camera 0) -> the rig file multiviewstereo reads, with
# a report per camera and per view and 001's sanity checks (laser3d-calibrate-rig).
#
# Usage:   ./pipelines/calibrate-rig.sh [rig.yaml]          (inside `meson devenv -C build -w .`)
# Env:     VIEWS=dir        the captured views, either one folder per capture (VIEWS/<id>/cam0.pgm,
#                           cam1.pgm, ... as the rig's host collects them) or flat files
#                           VIEWS/cam<c>-<n>.pgm. Default: the synthetic rig's board views
#                           (laser3d-rig-scene --mode checkerboard), written to a temporary folder
#          CAMERAS=5        cameras (cam0 .. cam<CAMERAS-1>)
#          COUNT=n          synthetic views to render (all of 001's 27 positions that every camera
#                           sees; fewer is faster)
#          BOARD=8x6        inner corners (001: 9 x 7 squares), SQUARE=20 (mm)
#          BASELINE=75      nominal camera distance for 001's check; STRICT=1: exit 3 if it fails
#          NAMES=centre,left,right,top,bottom   camera names in the rig file
#          FISHEYE=1        OpenCV's fisheye model
#          KEEP=dir         keep the synthetic views in dir
set -euo pipefail
. "$(dirname "$0")/common.sh"
refuse_device "the rig's views come from VIEWS=dir (one folder per capture, see the header)"
for tool in laser3d-rig-scene laser3d-calibrate-rig; do
  command -v "$tool" >/dev/null || {
    echo "calibrate-rig.sh: $tool not found (run inside meson devenv -C build -w ., or install)" >&2
    exit 2
  }
done

OUTPUT=${1:-rig.yaml}
CAMERAS=${CAMERAS:-5}
BOARD=${BOARD:-8x6}
SQUARE=${SQUARE:-20}
NAMES=${NAMES:-centre,left,right,top,bottom}
EXTRA=()
[ "${FISHEYE:-0}" = 1 ] && EXTRA+=(--fisheye)
[ "${STRICT:-0}" = 1 ] && EXTRA+=(--strict)
[ -n "${BASELINE:-75}" ] && EXTRA+=(--baseline "${BASELINE:-75}")

if [ -z "${VIEWS:-}" ]; then
  VIEWS=${KEEP:-$(mktemp -d)}
  [ -n "${KEEP:-}" ] || trap 'rm -rf "$VIEWS"' EXIT
  mkdir -p "$VIEWS"
  count=()
  [ -n "${COUNT:-}" ] && count=(--views "$COUNT")
  echo ">> synthetic board views: laser3d-rig-scene --mode checkerboard -> $VIEWS"
  laser3d-rig-scene --output "$VIEWS" --mode checkerboard "${count[@]}" --rig-file "$VIEWS/true-rig.yaml" >/dev/null
fi
[ -d "$VIEWS" ] || { echo "calibrate-rig: views folder '$VIEWS' does not exist" >&2; exit 1; }

cameras=()
for ((c = 0; c < CAMERAS; c++)); do
  if compgen -G "$VIEWS/*/cam$c.pgm" >/dev/null; then
    cameras+=(--camera "$VIEWS/*/cam$c.pgm")      # one folder per capture
  else
    cameras+=(--camera "$VIEWS/cam$c-*.pgm")      # flat files
  fi
done

laser3d-calibrate-rig --board "$BOARD" --square "$SQUARE" --names "$NAMES" "${EXTRA[@]}" "${cameras[@]}" -o "$OUTPUT"
