#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# gst-laser3d: one board of the five-camera rig (001; docs/rig.md "Capture"): its camera on the
# host's network clock, full-resolution captures at the instants the host commands, written as
# PGM + JSON sidecar and streamed to the host, a 10 Hz preview to the host over RTP.
#
# Usage:   CAMERA=0..4 ./pipelines/rig-board.sh [OUT]     (OUT: keep a local copy of each capture)
# Env:     HOST=address     the host running rig-host.sh (127.0.0.1)
#          NAME=board-name  ([A-Za-z0-9_-], default board<CAMERA>)
#          CAMERA=0..4      its place in the '+': 0 centre, 1 left, 2 right, 3 top, 4 bottom
#          DEVICE=/dev/videoN   a real camera (v4l2src); a missing or busy device is an error,
#                           never replaced by the synthetic camera. Without DEVICE: the
#                           synthetic rig camera (rigscenesrc), triggered for the exact instant
#          CONTROLS=...     v4l2 controls for a stereo rig: fixed exposure and gain, no auto
#                           white balance (default below; the names are the kernel's UVC ones:
#                           check `v4l2-ctl -d DEVICE --list-ctrls` on your camera)
#          SIZE=WxH (640x480)  FPS=n (10)  PREVIEW_SIZE=WxH (160x120)  PREVIEW_RATE=Hz (10)
#          NEAREST=1        a free-running camera (DEVICE) gives the frame nearest T (phase at
#                           most half an interval) instead of the frame containing T
#          VELOCITY=vx,vy,vz   the synthetic subject's velocity, mm/s (0,0,0)
#          CONTROL_PORT CLOCK_PORT FILE_PORT (5000 5001 5002)  PREVIEW_PORT (5100 + CAMERA:
#                           RTP to it, RTCP to +10, the host's receiver reports on +20)
#          DURATION=s       stop after this long (0: at Ctrl-C)
set -euo pipefail
. "$(dirname "$0")/common.sh"
SIZE=${SIZE:-640x480}
FPS=${FPS:-10}
if [ -n "${DEVICE:-}" ]; then
  require_camera "video/x-raw,width=${SIZE%x*},height=${SIZE#*x}"
fi
command -v laser3d-rig >/dev/null || die "laser3d-rig not found (run inside meson devenv -C build -w ., or install)"
CAMERA=${CAMERA:?CAMERA=0..4 (its place in the +)}
# exposure in 100 us units (UVC), gain in the driver's units; no auto exposure, no auto white balance
CONTROLS=${CONTROLS:-auto_exposure=1,exposure_time_absolute=100,gain=16,white_balance_automatic=0}
args=(board --name "${NAME:-board$CAMERA}" --camera "$CAMERA" --host "${HOST:-127.0.0.1}"
      --control-port "${CONTROL_PORT:-5000}" --clock-port "${CLOCK_PORT:-5001}"
      --file-port "${FILE_PORT:-5002}" --preview-port "${PREVIEW_PORT:-$((5100 + CAMERA))}"
      --size "$SIZE" --fps "$FPS" --preview-size "${PREVIEW_SIZE:-160x120}"
      --preview-rate "${PREVIEW_RATE:-10}" --duration "${DURATION:-0}")
[ $# -ge 1 ] && args+=(--output "$1")
if [ -n "${DEVICE:-}" ]; then
  args+=(--device "$DEVICE" --controls "$CONTROLS")
  [ "${NEAREST:-0}" = 1 ] && args+=(--nearest-frame)
else
  args+=(--velocity "${VELOCITY:-0,0,0}")
fi
exec laser3d-rig "${args[@]}"
