#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# gst-laser3d: the host of the five-camera rig (001; docs/rig.md "Capture"): the network clock
# every board follows, the base time, capture commands "capture at clock time T", the boards'
# files collected into one folder per capture (OUT/000001/cam0.pgm, cam0.json, ... cam4.json),
# the previews composed in the '+' (live window, or a PNG), and the report.
#
# Usage:   ./pipelines/rig-host.sh [OUT]                   (OUT: captures, default ./captures)
# Env:     CAPTURES=n       captures to command (0: previews only), INTERVAL_MS=ms (100: 10/s)
#          LEAD_MS=ms       T = now + LEAD_MS (150), LINGER=s (10: at most, for the last files)
#          BOARDS=n         captures start once n boards are ready (5), START_AFTER=s after that
#                           (1); JOIN_TIMEOUT=s: or after this with those that are (60)
#          PNG=1            also camN.png beside each camN.pgm (lossless, encoded on the host)
#          DISPLAY_PLUS=1   show the '+' (autovideosink); PREVIEW_PNG=file writes it at the end
#          REPORT=file.json the report (per capture: cameras, spread; per camera: preview rate)
#          DURATION=s       with CAPTURES=0: run this long (0: until Ctrl-C)
#          CONTROL_PORT CLOCK_PORT FILE_PORT (5000 5001 5002)  PREVIEW_PORT (5100: camera c's
#                           RTP on +c, its RTCP on +10+c; receiver reports to the board's +20+c)
#          PREVIEW_SIZE=WxH (160x120, as the boards send)
set -euo pipefail
. "$(dirname "$0")/common.sh"
refuse_device "the host receives the boards' cameras over the network (run rig-board.sh on each board)"
command -v laser3d-rig >/dev/null || die "laser3d-rig not found (run inside meson devenv -C build -w ., or install)"
args=(host --output "${1:-captures}" --captures "${CAPTURES:-0}" --interval-ms "${INTERVAL_MS:-100}"
      --lead-ms "${LEAD_MS:-150}" --boards "${BOARDS:-5}" --start-after "${START_AFTER:-1}"
      --join-timeout "${JOIN_TIMEOUT:-60}" --linger "${LINGER:-10}"
      --duration "${DURATION:-0}" --control-port "${CONTROL_PORT:-5000}"
      --clock-port "${CLOCK_PORT:-5001}" --file-port "${FILE_PORT:-5002}"
      --preview-port "${PREVIEW_PORT:-5100}" --preview-size "${PREVIEW_SIZE:-160x120}")
[ "${DISPLAY_PLUS:-0}" = 1 ] && args+=(--display)
[ "${PNG:-0}" = 1 ] && args+=(--png)
[ -n "${PREVIEW_PNG:-}" ] && args+=(--preview-png "$PREVIEW_PNG")
[ -n "${REPORT:-}" ] && args+=(--report "$REPORT")
exec laser3d-rig "${args[@]}"
