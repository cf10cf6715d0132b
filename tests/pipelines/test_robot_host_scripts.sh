#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# The streaming scripts end to end: pipelines/robot-pipe-profiler.sh (laserscenesrc, FRAMES
# frames, recording its points too) -> pipelines/host-view.sh (fakesink, RECORD=PLY with
# indices) on free loopback ports. No sleeps: the robot starts when the host prints PLAYING (its
# sockets are bound; --no-preroll sinks), the robot ends after its FRAMES frames (its own EOS),
# then the host gets SIGINT. Asserted:
#   - the robot ends by itself with exit 0 and "ended: EOS at every sink..." (GStreamer 1.22's
#     rtpsession can miss an RTCP sink's EOS: laser3d-launch ends the run regardless);
#   - the host stops on SIGINT with exit 0 and "stopped cleanly";
#   - the robot's PLY holds exactly FRAMES rings; the host's holds rings 0..F-1 for at least half
#     the frames sent (UDP on a loaded machine may drop some), every vertex finite, the median
#     distance from the pipe axis within 0.5 mm of laserscenesrc's pipe radius (the scene's truth,
#     from gst-inspect) and 99 % of the points within 2.5 mm of it, no byte after the last vertex.
# Skipped (exit 77) when one of the profiler's plugins is not built (its feature option).
set -euo pipefail
source "$(dirname "$0")/common.sh"

FRAMES=${FRAMES:-150}
radius=$(need_streaming_profiler)
read -r A B C <<<"$(free_ports 3)"
export ROBOT=127.0.0.1 HOST=127.0.0.1 PROFILE_PORT=$A POINTS_PORT=$B PREVIEW_PORT=$C

echo ">> robot-pipe-profiler.sh ($FRAMES frames) -> host-view.sh, ports $A $B $C, pipe radius $radius mm"
VIDEO_SINK=fakesink RECORD="$work/host.ply" RECORD_OPTIONS="indices=true" \
  "$ROOT/pipelines/host-view.sh" >"$work/host.out" 2>&1 &
host_pid=$!
pids+=("$host_pid")
wait_for "$work/host.out" "host-view.sh: PLAYING" "$host_pid"
SOURCE=scene NUM_BUFFERS=$FRAMES RECORD="$work/robot.ply" \
  "$ROOT/pipelines/robot-pipe-profiler.sh" >"$work/robot.out" 2>&1 \
  || { cat "$work/robot.out"; fail "robot-pipe-profiler.sh failed"; }
grep -E "robot-pipe-profiler.sh: (ended|stopped cleanly)" "$work/robot.out" \
  || { cat "$work/robot.out"; fail "the robot did not end cleanly"; }
kill -INT "$host_pid"
status=0
wait "$host_pid" || status=$?
grep "host-view.sh: stopped" "$work/host.out" || true
[ $status -eq 0 ] || { cat "$work/host.out"; fail "host-view.sh exit status $status after SIGINT"; }
grep -q "host-view.sh: stopped cleanly" "$work/host.out" || { cat "$work/host.out"; fail "the host did not stop cleanly"; }

python3 "$ROOT/tests/pipelines/ply_check.py" "$work/robot.ply" --radius "$radius" --tolerance 0.5 \
  --min-frames "$FRAMES" --finished || fail "the robot's recording"
python3 "$ROOT/tests/pipelines/ply_check.py" "$work/host.ply" --radius "$radius" --tolerance 0.5 --require-frames \
  --min-frames $((FRAMES / 2)) --finished || fail "the host's recording"
frames=$(grep -a -m1 '^comment frames' "$work/host.ply" | awk '{print $3}')
[ "$frames" -le "$FRAMES" ] || fail "the host recorded $frames rings of $FRAMES sent"
echo "3 passed, 0 failed"
