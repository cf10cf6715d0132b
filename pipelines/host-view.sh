#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# The host side of the PIRATE pipe profiler (002 chapter 3, Fig. 3.7 and appendix C): receives
# what pipelines/robot-pipe-profiler.sh sends, with rtpbin and RTCP both ways.
#
#   udp POINTS_PORT  -> rtpbin -> rtppolardepay -> profileplot -> autovideosink (cross-section)
#                                               -> pointcloudsink (RECORD=file.ply)
#   udp PROFILE_PORT -> rtpbin -> rtppolardepay -> profileplot -> autovideosink (polar profile)
#   udp PREVIEW_PORT -> rtpbin -> rtpvrawdepay  -> autovideosink (the raw preview)
#
# Each stream has its own rtpbin (jitterbuffer LATENCY ms, add-reference-timestamp-meta: every
# buffer carries the robot's capture time as timestamp/x-ntp, docs/streaming.md). Receiver
# reports go back to ROBOT on port+11. The X-LASER3D caps arrive in-band, so no SDP is needed;
# pipelines/sdp/ has SDP files for other receivers.
#
# Usage: pipelines/host-view.sh [ROBOT]
#
# Environment (default):
#   ROBOT           robot address, for the RTCP receiver reports (127.0.0.1, or the first argument)
#   STREAMS         which streams to receive ("profiles points preview")
#   PROFILE_PORT    RTP ports as on the robot (5000); POINTS_PORT (5002); PREVIEW_PORT (5004)
#   PREVIEW_WIDTH   preview size sent by the robot (320, PREVIEW_HEIGHT=240)
#   LATENCY         jitterbuffer latency in ms (100)
#   PARTIAL         rtppolardepay partial=fill|drop for frames that lost packets (fill)
#   VIDEO_SINK      where the pictures go (autovideosink; fakesink for headless runs)
#   PLOT_WIDTH      profileplot picture size (640, PLOT_HEIGHT=480)
#   RECORD          record the points to this PLY file (none): complete on disk up to the last
#                   second at every moment (pointcloudsink snapshot-interval), finished at the stop
#   RECORD_OPTIONS  more pointcloudsink properties, e.g. "timestamps=true indices=true" (none)
#   DURATION        stop after this many seconds of PLAYING (none = until Ctrl-C or SIGTERM)
#   STOP_TIMEOUT    seconds the EOS may take to reach every sink at a stop before the stop is
#                   forced (10); either way the recording is complete when the script exits
#   DRY_RUN=1       print the command instead of running it
#
# Stopping: Ctrl-C (SIGINT), SIGTERM or SIGHUP send EOS through the pipeline; the script ends with
# one line: "host-view.sh: stopped cleanly in T s (...)" or "host-view.sh: forced stop after T s:
# ..." (exit status 3). A stream the robot does not send does not hold the others or the stop
# (tools/laser3d-launch.cpp, docs/streaming.md "Stopping").
set -euo pipefail
. "$(dirname "$0")/common.sh"
refuse_device "the host receives the robot's streams over RTP (the camera is robot-pipe-profiler.sh's)"

ROBOT=${1:-${ROBOT:-127.0.0.1}}
STREAMS=${STREAMS:-"profiles points preview"}
PROFILE_PORT=${PROFILE_PORT:-5000}
POINTS_PORT=${POINTS_PORT:-5002}
PREVIEW_PORT=${PREVIEW_PORT:-5004}
PREVIEW_WIDTH=${PREVIEW_WIDTH:-320}
PREVIEW_HEIGHT=${PREVIEW_HEIGHT:-240}
LATENCY=${LATENCY:-100}
PARTIAL=${PARTIAL:-fill}
VIDEO_SINK=${VIDEO_SINK:-autovideosink}
PLOT_WIDTH=${PLOT_WIDTH:-640}
PLOT_HEIGHT=${PLOT_HEIGHT:-480}
RECORD=${RECORD:-}
RECORD_OPTIONS=${RECORD_OPTIONS:-}
DURATION=${DURATION:-}
STOP_TIMEOUT=${STOP_TIMEOUT:-10}

wants() { [[ " $STREAMS " == *" $1 "* ]]; }

laser_caps="application/x-rtp,media=application,clock-rate=90000,encoding-name=X-LASER3D"
raw_caps="application/x-rtp,media=video,clock-rate=90000,encoding-name=RAW,sampling=YCbCr-4:2:0"
raw_caps+=",depth=(string)8,width=(string)$PREVIEW_WIDTH,height=(string)$PREVIEW_HEIGHT"
raw_caps+=",colorimetry=(string)BT601-5,payload=98"

# One receiving rtpbin: RTP and RTCP in, receiver reports back to the robot.
session() { # name port caps
  echo "rtpbin name=$1 latency=$LATENCY add-reference-timestamp-meta=true" \
       "udpsrc port=$2 caps=\"$3\" ! $1.recv_rtp_sink_0" \
       "udpsrc port=$(($2 + 1)) ! $1.recv_rtcp_sink_0" \
       "$1.send_rtcp_src_0 ! udpsink host=$ROBOT port=$(($2 + 11)) sync=false async=false processing-deadline=0"
}
view() { # what profileplot draws
  echo "profileplot width=$PLOT_WIDTH height=$PLOT_HEIGHT ! videoconvert ! $VIDEO_SINK sync=false"
}

p=""
if wants points; then
  p+=" $(session rpoints "$POINTS_PORT" "$laser_caps,payload=97")"
  p+=" rpoints. ! rtppolardepay partial=$PARTIAL ! tee name=points"
  p+=" points. ! queue ! $(view)"
  [ -n "$RECORD" ] && p+=" points. ! queue ! pointcloudsink location=$RECORD $RECORD_OPTIONS"
fi
if wants profiles; then
  p+=" $(session rprofiles "$PROFILE_PORT" "$laser_caps,payload=96")"
  p+=" rprofiles. ! rtppolardepay partial=$PARTIAL ! queue ! $(view)"
fi
if wants preview; then
  p+=" $(session rpreview "$PREVIEW_PORT" "$raw_caps")"
  p+=" rpreview. ! rtpvrawdepay ! queue ! videoconvert ! $VIDEO_SINK sync=false"
fi
[ -n "$p" ] || { echo "host-view.sh: STREAMS names none of profiles points preview" >&2; exit 2; }

# laser3d-launch instead of gst-launch-1.0 -e: one EOS per stop request however many signals
# come, a deadline, and sinks that never wait for a stream that may not come (--no-preroll).
launch="laser3d-launch --name host-view.sh --no-preroll --stop-timeout $STOP_TIMEOUT"
[ -n "$DURATION" ] && launch+=" --duration $DURATION"
if [ "${DRY_RUN:-0}" = 1 ]; then
  echo "$launch -- $p"
  exit 0
fi
command -v laser3d-launch >/dev/null || {
  echo "host-view.sh: laser3d-launch not found (run inside meson devenv -C build -w ., or install)" >&2
  exit 2
}
echo ">> host: receiving $STREAMS (RTP ports $PROFILE_PORT $POINTS_PORT $PREVIEW_PORT), RTCP to $ROBOT" >&2
eval "exec $launch -- $p"
