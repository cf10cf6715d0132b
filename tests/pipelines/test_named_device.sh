#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# A camera the user names is never replaced (issue 15 item 1): every script of pipelines/, given
# DEVICE=<a device that does not exist>, exits non-zero with one line on stderr naming it, prints
# nothing else and writes nothing (no output folder, no temporary files). Given a character device
# that is not a camera (/dev/null), a script that reads a camera refuses the synthetic camera's
# calibration files with the command that makes its own, and with its own files refuses the
# device because it gives no frame; a script that reads no camera refuses DEVICE.
set -euo pipefail
. "$(dirname "$0")/common.sh"
pipelines=$ROOT/pipelines

# what each script says about DEVICE=/dev/null (a new script must be added here)
declare -A expect=(
  [calibrate-camera.sh]=no-frame
  [calibrate-cone.sh]=own-calibration
  [calibrate-line-laser.sh]=own-calibration
  [calibrate-rig.sh]=reads-none
  [conveyor-scan.sh]=own-calibration
  [host-view.sh]=reads-none
  [mirror-alignment.sh]=own-calibration
  [mushroom-bottle-scan.sh]=own-calibration
  [pipe-profile-demo.sh]=own-calibration
  [pipe-inspection.sh]=own-calibration
  [rig-board.sh]=no-frame
  [rig-demo.sh]=reads-none
  [rig-host.sh]=reads-none
  [rig-reconstruct.sh]=reads-none
  [robot-pipe-profiler.sh]=own-calibration
)

# own (not synthetic) calibration files: copies outside pipelines/calib (content is not read
# before the device is)
mkdir -p "$work/own"
cp "$pipelines/calib/pirate-camera-640x480.yaml" "$work/own/camera.yaml"
cp "$pipelines/calib/pirate-sensor.yaml" "$work/own/sensor.yaml"
own=(CAMERA="$work/own/camera.yaml" CAMERA_FILE="$work/own/camera.yaml"
     SENSOR="$work/own/sensor.yaml" SENSOR_FILE="$work/own/sensor.yaml")

# run SCRIPT DEVICE [VAR=value...]: in an empty folder with a private TMPDIR; sets rc, out, err
run() {
  local script=$1 device=$2
  shift 2
  rm -rf "$work/run" && mkdir -p "$work/run/cwd" "$work/run/tmp"
  rc=0
  (cd "$work/run/cwd" && env DEVICE="$device" TMPDIR="$work/run/tmp" "$@" \
     timeout 60 "$pipelines/$script" out </dev/null >"$work/run/out" 2>"$work/run/err") || rc=$?
  out=$(cat "$work/run/out")
  err=$(cat "$work/run/err")
  [ "$rc" != 0 ] || fail "$script DEVICE=$device $*: exit status 0 (stdout: $out)"
  [ "$rc" != 124 ] || fail "$script DEVICE=$device $*: still running after 60 s"
  [ -z "$out" ] || fail "$script DEVICE=$device: printed on stdout: $out"
  [ "$(wc -l < "$work/run/err")" = 1 ] || fail "$script DEVICE=$device: not one line on stderr: $err"
  [[ "$err" == "$script: "* ]] || fail "$script: the error does not name the script: $err"
  [ -z "$(ls -A "$work/run/cwd" "$work/run/tmp" | grep -v '^/\|^$' || true)" ] ||
    fail "$script DEVICE=$device: wrote $(find "$work/run/cwd" "$work/run/tmp" -mindepth 1)"
}

n=0
for path in "$pipelines"/*.sh; do
  script=$(basename "$path")
  [ "$script" = common.sh ] && continue
  [ -n "${expect[$script]:-}" ] || fail "$script is not in this test's table: add what it says about DEVICE"
  n=$((n + 1))

  run "$script" /dev/video99
  case "${expect[$script]}" in
    reads-none) want="DEVICE=/dev/video99 names a camera, but this script reads none" ;;
    *) want="camera DEVICE=/dev/video99 does not exist" ;;
  esac
  [[ "$err" == *"$want"* ]] || fail "$script DEVICE=/dev/video99: '$err' does not say '$want'"

  run "$script" /dev/null
  case "${expect[$script]}" in
    reads-none) [[ "$err" == *"names a camera, but this script reads none"* ]] || fail "$script /dev/null: $err" ;;
    no-frame) [[ "$err" == *"camera /dev/null cannot give video/x-raw"* ]] || fail "$script /dev/null: $err" ;;
    own-calibration)
      [[ "$err" == *"camera /dev/null needs its own calibration, not the synthetic camera's $pipelines/calib/"* &&
         "$err" == *"make it with \`DEVICE=/dev/null $pipelines/calibrate-"* ]] ||
        fail "$script /dev/null with the synthetic calibration: $err"
      # with its own files the device itself is refused: it gives no frame
      run "$script" /dev/null "${own[@]}" CAMERAS=left
      [[ "$err" == *"camera /dev/null cannot give video/x-raw"*"isn't a v4l2 driver"* ]] ||
        fail "$script /dev/null with own calibration files: $err"
      ;;
  esac
  echo "ok: $script: ${expect[$script]}"
done
[ "$n" = "${#expect[@]}" ] || fail "the table names $((${#expect[@]} - n)) script(s) pipelines/ does not have"
echo "PASS: $n scripts refuse a named device they cannot use, in one line, writing nothing"
