#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# The robot side of the PIRATE pipe profiler (002 chapter 3, Fig. 3.5 and appendix C):
#
#   camera (or laserscenesrc) -> polarmap -> laserpeak -> conetriangulate
#     profiles  -> rtppolarpay (X-LASER3D) -> rtpbin session 0 -> udp PROFILE_PORT
#     points    -> rtppolarpay (X-LASER3D) -> rtpbin session 1 -> udp POINTS_PORT
#     preview   -> videoscale + videorate + caps (002's "video send bin") -> rtpvrawpay
#                  -> rtpbin session 2 -> udp PREVIEW_PORT
#
# Every session runs RTCP both ways: sender reports go to the host on port+1, the host's
# receiver reports come back to this machine on port+11. The sender reports map capture times
# (rtcp-sync-send-time=false), so the host can relate every profile to the robot's clock
# (docs/streaming.md). pipelines/host-view.sh is the other end; docs/streaming.md has the
# quick start on one machine.
#
# Usage: pipelines/robot-pipe-profiler.sh [HOST]
#
# Environment (default):
#   HOST            host PC address (127.0.0.1, or the first argument)
#   SOURCE          camera | scene (default: camera when DEVICE is set, else laserscenesrc; a
#                   camera is never replaced by the scene: missing, busy or without YUY2
#                   640x480 at 30 fps it is a one-line error, exit 2)
#   DEVICE          V4L2 camera, YUY2 640x480 (/dev/video0 with SOURCE=camera)
#   CAMERA_FILE     camera calibration for polarmap (the scene: pipelines/calib/pirate-camera-640x480.yaml;
#                   a camera needs its own, from calibrate-camera.sh)
#   SENSOR_FILE     cone sensor geometry for polarmap's band and conetriangulate (the scene:
#                   pipelines/calib/pirate-sensor.yaml; a camera needs its own, from calibrate-cone.sh)
#   PIPE_DIAMETER_MIN, PIPE_DIAMETER_MAX   inner diameters (mm) polarmap's band must hold (default:
#                   any pipe the camera sees)
#   STREAMS         which streams to send ("profiles points preview")
#   PROFILE_PORT    RTP port of the profiles (5000); POINTS_PORT (5002); PREVIEW_PORT (5004)
#   PREVIEW_WIDTH   preview size and rate (320, 240, PREVIEW_FPS=10)
#   MTU             RTP packet size limit in bytes (1400); CONFIG_INTERVAL in-band caps every
#                   N seconds (1)
#   NUM_BUFFERS     frames to capture, then stop (-1 = until Ctrl-C or SIGTERM)
#   RECORD          also record the points on the robot to this PLY file (none); complete on disk
#                   up to the last second at every moment, finished at the stop
#   STOP_TIMEOUT    seconds the EOS may take to reach every sink at a stop before the stop is
#                   forced (10)
#   DRY_RUN=1       print the command instead of running it
#
# Stopping: Ctrl-C (SIGINT), SIGTERM or SIGHUP send EOS (the end of NUM_BUFFERS does too); the
# script ends with one line, "robot-pipe-profiler.sh: stopped cleanly ..." / "ended: ..." or
# "... forced stop after T s: ..." (exit status 3). GStreamer 1.22's rtpsession can miss the EOS
# of an RTCP pad (its RTCP thread sends the BYE before the data pad is flagged EOS): laser3d-launch
# ends the run 1 s after every data sink had its EOS (docs/streaming.md "Stopping").
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
. "$here/common.sh"

HOST=${1:-${HOST:-127.0.0.1}}
SOURCE=${SOURCE:-auto}
if [ "$SOURCE" = auto ]; then
  if [ -n "${DEVICE:-}" ]; then SOURCE=camera; else SOURCE=scene; fi
fi
[ "$SOURCE" != camera ] || DEVICE=${DEVICE:-/dev/video0}
CAMERA_FILE=${CAMERA_FILE:-$here/calib/pirate-camera-640x480.yaml}
SENSOR_FILE=${SENSOR_FILE:-$here/calib/pirate-sensor.yaml}
STREAMS=${STREAMS:-"profiles points preview"}
PROFILE_PORT=${PROFILE_PORT:-5000}
POINTS_PORT=${POINTS_PORT:-5002}
PREVIEW_PORT=${PREVIEW_PORT:-5004}
PREVIEW_WIDTH=${PREVIEW_WIDTH:-320}
PREVIEW_HEIGHT=${PREVIEW_HEIGHT:-240}
PREVIEW_FPS=${PREVIEW_FPS:-10}
MTU=${MTU:-1400}
CONFIG_INTERVAL=${CONFIG_INTERVAL:-1}
NUM_BUFFERS=${NUM_BUFFERS:--1}
RECORD=${RECORD:-}
STOP_TIMEOUT=${STOP_TIMEOUT:-10}

wants() { [[ " $STREAMS " == *" $1 "* ]]; }

camera_caps="video/x-raw,format=YUY2,width=640,height=480,framerate=30/1"
case "$SOURCE" in
  camera) src="v4l2src device=$DEVICE num-buffers=$NUM_BUFFERS" ;;
  scene) src="laserscenesrc scene=pipe is-live=true num-buffers=$NUM_BUFFERS" ;;
  *) die "SOURCE must be camera or scene (or auto: camera when DEVICE is set), not '$SOURCE'" ;;
esac
for f in "$CAMERA_FILE" "$SENSOR_FILE"; do
  [ -f "$f" ] || die "missing calibration file $f"
done
# a named camera is checked now: never the synthetic scene or its calibration in its place
if [ "$SOURCE" = camera ]; then
  require_camera "$camera_caps" CAMERA_FILE "DEVICE=$DEVICE $(pipelines_dir)/calibrate-camera.sh camera.yaml" \
    SENSOR_FILE "DEVICE=$DEVICE CAMERA=camera.yaml $(pipelines_dir)/calibrate-cone.sh sensor.yaml"
fi

# One rtpbin session: its RTP and RTCP sockets (RTCP out on port+1, back in on port+11).
session() { # id port
  echo "rtpbin.send_rtp_src_$1 ! udpsink host=$HOST port=$2" \
       "rtpbin.send_rtcp_src_$1 ! udpsink host=$HOST port=$(($2 + 1)) sync=false async=false processing-deadline=0"
  echo "udpsrc port=$(($2 + 11)) ! rtpbin.recv_rtcp_sink_$1"
}

p="rtpbin name=rtpbin rtcp-sync-send-time=false"
p+=" $src ! $camera_caps ! tee name=cam"
# polarmap works its band out from the camera and sensor files (docs/elements/polarmap.md);
# PIPE_DIAMETER_MIN / PIPE_DIAMETER_MAX (mm) narrow it to the pipes of the run.
band="sensor-file=$SENSOR_FILE"
[ -z "${PIPE_DIAMETER_MIN:-}" ] || band+=" pipe-diameter-min=$PIPE_DIAMETER_MIN"
[ -z "${PIPE_DIAMETER_MAX:-}" ] || band+=" pipe-diameter-max=$PIPE_DIAMETER_MAX"
p+=" cam. ! queue max-size-buffers=2 ! polarmap camera-file=$CAMERA_FILE $band ! laserpeak"
p+=" ! tee name=profiles"
if wants profiles; then
  p+=" profiles. ! queue ! rtppolarpay pt=96 mtu=$MTU config-interval=$CONFIG_INTERVAL"
  p+=" ! rtpbin.send_rtp_sink_0 $(session 0 "$PROFILE_PORT")"
fi
if wants points || [ -n "$RECORD" ]; then
  p+=" profiles. ! queue ! conetriangulate sensor-file=$SENSOR_FILE ! tee name=points"
  if wants points; then
    p+=" points. ! queue ! rtppolarpay pt=97 mtu=$MTU config-interval=$CONFIG_INTERVAL"
    p+=" ! rtpbin.send_rtp_sink_1 $(session 1 "$POINTS_PORT")"
  fi
  [ -n "$RECORD" ] && p+=" points. ! queue ! pointcloudsink location=$RECORD"
fi
if ! wants profiles && ! wants points && [ -z "$RECORD" ]; then
  p+=" profiles. ! queue ! fakesink sync=false"
fi
if wants preview; then
  # 002's video send bin: down-scale and rate-limit the raw camera image (cheaper than a codec).
  p+=" cam. ! queue leaky=downstream max-size-buffers=1 ! videoscale ! videorate drop-only=true"
  p+=" ! video/x-raw,width=$PREVIEW_WIDTH,height=$PREVIEW_HEIGHT,framerate=$PREVIEW_FPS/1"
  p+=" ! videoconvert ! video/x-raw,format=I420 ! rtpvrawpay pt=98 mtu=$MTU"
  p+=" ! rtpbin.send_rtp_sink_2 $(session 2 "$PREVIEW_PORT")"
fi

# laser3d-launch instead of gst-launch-1.0 -e: one EOS per stop request however many signals
# come, and a deadline (tools/laser3d-launch.cpp).
launch="laser3d-launch --name robot-pipe-profiler.sh --stop-timeout $STOP_TIMEOUT"
if [ "${DRY_RUN:-0}" = 1 ]; then
  echo $launch -- $p
  exit 0
fi
command -v laser3d-launch >/dev/null ||
  die "laser3d-launch not found (run inside meson devenv -C build -w ., or install: README.md)"
echo ">> robot: $SOURCE -> $HOST (streams: $STREAMS; RTP ports $PROFILE_PORT $POINTS_PORT $PREVIEW_PORT)" >&2
# shellcheck disable=SC2086  # the pipeline is a list of words on purpose
exec $launch -- $p
