# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# gst-laser3d: sourced by every script of pipelines/ (not run by itself). A camera the user named
# with DEVICE is checked before anything is asked or written, and never replaced: a device that
# is missing, busy or cannot give the script's format, or a real camera still paired with the
# synthetic camera's calibration files (pipelines/calib/), is one line on stderr and exit 2.
#
#   . "$(dirname "$0")/common.sh"
#   require_camera CAPS [VAR MAKE-COMMAND]...   DEVICE gives CAPS; each file $VAR is the camera's
#                                               own (exists, not under pipelines/calib/), else
#                                               the refusal names MAKE-COMMAND
#   refuse_device WHY                           a script that reads no camera refuses DEVICE
#   pipelines_dir                               this folder as the user invoked it (for commands)

# A script run by another (mushroom-bottle-scan.sh -> conveyor-scan.sh -> calibrate-line-laser.sh)
# reports as the one the user ran.
script_name=${LASER3D_SCRIPT:-$(basename "$0")}
export LASER3D_SCRIPT=$script_name
synthetic_calib_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")/calib" && pwd -P)

die() {
  echo "$script_name: $*" >&2
  exit 2
}

pipelines_dir() { dirname "$0"; }

# The first error gst-launch-1.0 printed, without the element path ("ERROR: from element
# /GstPipeline:pipeline0/GstV4l2Src:v4l2src0: Device '/dev/video0' is busy" -> the message),
# or the parse error of a pipeline that cannot be built ("WARNING: erroneous pipeline: no
# element "v4l2src"": GStreamer's video4linux2 plugin is not installed).
first_gst_error() {
  sed -n -E -e '/^ERROR: /{s/^ERROR: (from element [^ ]*: )?//;p;q}' \
    -e '/^WARNING: erroneous pipeline: /{s/^WARNING: erroneous pipeline: /cannot build the pipeline: /;p;q}'
}

require_camera() {
  local caps=$1 var file real output status present
  shift
  [ -n "${DEVICE:-}" ] || die "require_camera: DEVICE is not set"
  present=$(compgen -G '/dev/video*' | tr '\n' ' ' || true)
  [ -e "$DEVICE" ] || die "camera DEVICE=$DEVICE does not exist (not plugged in? video devices here: ${present:-none})"
  [ -c "$DEVICE" ] || die "DEVICE=$DEVICE is not a video device (not a character device)"
  { [ -r "$DEVICE" ] && [ -w "$DEVICE" ]; } ||
    die "camera DEVICE=$DEVICE: permission denied (add the user to the 'video' group)"
  while [ $# -ge 2 ]; do
    var=$1
    file=${!1:-}
    real=$(realpath -m -- "${file:-.}")
    if [ -z "$file" ] || [[ "$real" == "$synthetic_calib_dir"/* ]]; then
      die "camera $DEVICE needs its own calibration, not the synthetic camera's ${file:-(none)}: make it with \`$2\`, then set $var to it"
    fi
    [ -f "$file" ] || die "$var=$file does not exist: make it with \`$2\`"
    shift 2
  done
  # one frame in the script's format: a busy device, a missing format or a camera that sends
  # nothing fails here, before any target is asked for or any file written
  status=0
  # shellcheck disable=SC2086  # CAPS is one caps string without spaces
  output=$(timeout 20 gst-launch-1.0 -q v4l2src device="$DEVICE" num-buffers=1 ! $caps ! fakesink 2>&1) || status=$?
  if [ "$status" = 124 ]; then
    die "camera $DEVICE gave no frame of $caps within 20 s"
  elif [ "$status" != 0 ]; then
    die "camera $DEVICE cannot give $caps: $(first_gst_error <<< "$output" | grep . || echo "gst-launch-1.0 exit status $status")"
  fi
}

refuse_device() {
  [ -z "${DEVICE:-}" ] || die "DEVICE=$DEVICE names a camera, but this script reads none: $1"
}
