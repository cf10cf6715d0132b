#!/usr/bin/env bash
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
#   RECORD          record the points to this PLY file (written at Ctrl-C / end; none)
#   DURATION        stop after this many seconds (EOS, files complete; none = until Ctrl-C)
#   DRY_RUN=1       print the gst-launch-1.0 command instead of running it
set -euo pipefail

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
DURATION=${DURATION:-}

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
  [ -n "$RECORD" ] && p+=" points. ! queue ! pointcloudsink location=$RECORD"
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

if [ "${DRY_RUN:-0}" = 1 ]; then
  echo gst-launch-1.0 -e "$p"
  exit 0
fi
echo ">> host: receiving $STREAMS (RTP ports $PROFILE_PORT $POINTS_PORT $PREVIEW_PORT), RTCP to $ROBOT" >&2
if [ -n "$DURATION" ]; then
  # SIGINT makes gst-launch-1.0 -e send EOS: recordings are complete when it exits.
  # --preserve-status: gst-launch-1.0's own exit status (0 after a clean EOS), so a failure
  # while stopping is reported instead of passing for a timeout.
  eval "timeout --preserve-status -s INT $DURATION gst-launch-1.0 -e $p"
else
  eval "exec gst-launch-1.0 -e $p"
fi
