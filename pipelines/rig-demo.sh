#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# gst-laser3d: the whole five-camera rig on this machine (127.0.0.1): rig-host.sh and five
# rig-board.sh with the synthetic rig cameras (a face moving at VELOCITY), CAPTURES captures at
# 10/s, the '+' preview written to OUT/plus.png and the report to OUT/report.json.
#
# Usage:   ./pipelines/rig-demo.sh [OUT]        (inside `meson devenv -C build -w .`; OUT: rig-demo)
# Env:     CAPTURES=n (10)  SIZE=WxH (160x120: the full resolution here, 5 renderers share this machine)
#          PREVIEW_SIZE=WxH (160x120)  VELOCITY=vx,vy,vz (5,0,0 mm/s)
#          BASE_PORT=n      ports BASE_PORT .. BASE_PORT+2 and BASE_PORT+100 .. +124 (15000)
#          DISPLAY_PLUS=1   show the '+' live as well
set -euo pipefail
. "$(dirname "$0")/common.sh"
refuse_device "the demo runs the synthetic rig cameras (a real board runs rig-board.sh with DEVICE)"
OUT=${1:-rig-demo}
mkdir -p "$OUT"
base=${BASE_PORT:-15000}
export CONTROL_PORT=$base CLOCK_PORT=$((base + 1)) FILE_PORT=$((base + 2)) PREVIEW_PORT=$((base + 100))
export PREVIEW_SIZE=${PREVIEW_SIZE:-160x120}
here=$(dirname "$0")
# the captures start once the five boards are ready (their clocks settled)
CAPTURES=${CAPTURES:-10} START_AFTER=${START_AFTER:-1} LINGER=${LINGER:-4} PREVIEW_PNG="$OUT/plus.png" REPORT="$OUT/report.json" \
  "$here/rig-host.sh" "$OUT/captures" &
host=$!
boards=()
for camera in 0 1 2 3 4; do
  CAMERA=$camera SIZE=${SIZE:-160x120} VELOCITY=${VELOCITY:-5,0,0} \
    PREVIEW_PORT=$((base + 100 + camera)) "$here/rig-board.sh" 2>"$OUT/board$camera.log" &
  boards+=($!)
done
status=0
wait "$host" || status=$?
kill "${boards[@]}" 2>/dev/null || true
wait "${boards[@]}" 2>/dev/null || true
exit "$status"
