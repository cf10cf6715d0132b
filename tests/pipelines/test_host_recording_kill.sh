#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# A host recording survives any stop: pipelines/host-view.sh records the points of a live
# pipelines/robot-pipe-profiler.sh (laserscenesrc) to a PLY (RECORD_OPTIONS=indices=true, a
# snapshot every second) and is stopped mid-run, once with each of SIGINT, SIGTERM and SIGKILL.
# No sleeps: the robot starts when the host prints PLAYING, the signal comes once the PLY on disk
# counts at least KILL_AFTER rings (two snapshots: it was renamed into place and updated in place),
# and the count seen last before the signal is the floor the file must still reach. Asserted:
#   - SIGINT, SIGTERM: host-view.sh exits 0 with "stopped cleanly" (EOS with a deadline), and the
#     PLY is finished (no byte after the last vertex) with at least the rings seen before;
#   - SIGKILL: the PLY is a valid file holding every ring up to its last snapshot, at least the
#     rings seen before the kill;
#   - every time: parsed by tests/pipelines/ply_check.py (an independent reader), the rings present
#     are exactly 0..F-1 as the header counts, every vertex finite and on the pipe (median radius
#     within 0.5 mm of laserscenesrc's pipe radius, 99 % within 2.5 mm).
# Skipped (exit 77) when one of the profiler's plugins is not built (its feature option).
set -euo pipefail
source "$(dirname "$0")/common.sh"

KILL_AFTER=${KILL_AFTER:-45}
radius=$(need_streaming_profiler)

# The rings the PLY on disk counts now (0 while there is none).
rings_on_disk() {
  grep -a -m1 '^comment frames' "$1" 2>/dev/null | awk '{print $3}' || true
}

passed=0
for sig in INT TERM KILL; do
  read -r A B C <<<"$(free_ports 3)"
  export ROBOT=127.0.0.1 HOST=127.0.0.1 PROFILE_PORT=$A POINTS_PORT=$B PREVIEW_PORT=$C
  ply=$work/host-$sig.ply
  VIDEO_SINK=fakesink RECORD="$ply" RECORD_OPTIONS="indices=true" \
    "$ROOT/pipelines/host-view.sh" >"$work/host-$sig.out" 2>&1 &
  host_pid=$!
  pids+=("$host_pid")
  wait_for "$work/host-$sig.out" "host-view.sh: PLAYING" "$host_pid"
  SOURCE=scene "$ROOT/pipelines/robot-pipe-profiler.sh" >"$work/robot-$sig.out" 2>&1 &
  robot_pid=$!
  pids+=("$robot_pid")
  seen=0
  for ((i = 0; i < 2400; i++)); do # 120 s at most: a bound for a hang, not a timing
    seen=$(rings_on_disk "$ply")
    [ "${seen:-0}" -ge "$KILL_AFTER" ] && break
    kill -0 "$host_pid" 2>/dev/null || { cat "$work/host-$sig.out"; fail "the host ended before SIG$sig"; }
    kill -0 "$robot_pid" 2>/dev/null || { cat "$work/robot-$sig.out"; fail "the robot ended before SIG$sig"; }
    sleep 0.05
  done
  [ "${seen:-0}" -ge "$KILL_AFTER" ] || fail "the host's PLY never counted $KILL_AFTER rings"
  kill -"$sig" "$host_pid"
  status=0
  wait "$host_pid" || status=$?
  line=$(grep "host-view.sh: stopped\|host-view.sh: forced" "$work/host-$sig.out" || true)
  echo ">> SIG$sig after $seen rings on disk: exit $status${line:+, $line}"
  if [ "$sig" = KILL ]; then
    [ $status -eq 137 ] || fail "SIGKILL: exit status $status"
    python3 "$ROOT/tests/pipelines/ply_check.py" "$ply" --radius "$radius" --tolerance 0.5 --require-frames \
      --min-frames "$seen" || fail "SIGKILL left no valid recording"
  else
    [ $status -eq 0 ] || { cat "$work/host-$sig.out"; fail "SIG$sig: exit status $status"; }
    [[ "$line" == *"stopped cleanly"* ]] || { cat "$work/host-$sig.out"; fail "SIG$sig: not a clean stop"; }
    python3 "$ROOT/tests/pipelines/ply_check.py" "$ply" --radius "$radius" --tolerance 0.5 --require-frames \
      --min-frames "$seen" --finished || fail "SIG$sig left no finished recording"
  fi
  kill -TERM "$robot_pid"
  wait "$robot_pid" || { cat "$work/robot-$sig.out"; fail "the robot did not stop on SIGTERM"; }
  grep -q "robot-pipe-profiler.sh: stopped cleanly" "$work/robot-$sig.out" \
    || { cat "$work/robot-$sig.out"; fail "the robot did not stop cleanly on SIGTERM"; }
  passed=$((passed + 1))
done
echo "$passed passed, 0 failed"
