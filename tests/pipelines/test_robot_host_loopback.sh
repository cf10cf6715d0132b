#!/usr/bin/env bash
# Robot -> host over loopback UDP: two processes, rtpbin with RTCP both ways, 10 s at 30 fps.
#
# Part 1 (always): rtppolar-peer (tests/pipelines/rtppolar_peer.cpp) sends 300 live profiles
# through rtppolarpay + rtpbin (rtcp-sync-send-time=false); a second process receives them with
# rtpbin (add-reference-timestamp-meta=true) + rtppolardepay. Asserted:
#   - every frame arrives, each record equal to what was sent;
#   - the sender-PTS meta of every frame equals the sender's PTS;
#   - the timestamp/x-ntp meta (the capture time mapped through the RTCP sender reports) of
#     every frame after the first sender report is within 1 ms of the sender's wall-clock
#     capture time, and at most the first 20 frames (0.67 s) come before that report.
# Part 2 (when polarmap, laserpeak, conetriangulate, laserscenesrc and profileplot are built):
#   pipelines/robot-pipe-profiler.sh (laserscenesrc) -> pipelines/host-view.sh (fakesink,
#   RECORD=PLY) on free ports; the host's PLY must hold points of the pipe.
# Ports are picked free at run time (no fixed ports that could collide).
set -euo pipefail

ROOT=${LASER3D_SOURCE_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
BUILD=${LASER3D_BUILD_ROOT:-$ROOT/build}
PEER=$BUILD/tests/pipelines/rtppolar-peer
FRAMES=${FRAMES:-300}
FPS=30
work=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# N free UDP ports, each with port+1 free too (bound while choosing, released at the end).
free_ports() {
  python3 - "$1" <<'EOF'
import socket, sys
held, ports = [], []
while len(ports) < int(sys.argv[1]):
    a = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    a.bind(("127.0.0.1", 0))
    p = a.getsockname()[1]
    try:
        b = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); b.bind(("127.0.0.1", p + 1))
        c = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); c.bind(("127.0.0.1", p + 11))
    except OSError:
        held.append(a)
        continue
    held += [a, b, c]
    ports.append(p)
print(" ".join(map(str, ports)))
EOF
}

[ -x "$PEER" ] || fail "missing $PEER (build the tests first)"
read -r P <<<"$(free_ports 1)"
RTP_CAPS="application/x-rtp,media=application,clock-rate=90000,encoding-name=X-LASER3D,payload=96"

echo ">> part 1: $FRAMES frames at $FPS fps, RTP $P, RTCP $((P + 1)) and $((P + 11))"
"$PEER" receive "$work/recv.log" "$FRAMES" 40 \
  "rtpbin name=rtpbin latency=100 add-reference-timestamp-meta=true
   udpsrc port=$P caps=\"$RTP_CAPS\" ! rtpbin.recv_rtp_sink_0
   udpsrc port=$((P + 1)) ! rtpbin.recv_rtcp_sink_0
   rtpbin.send_rtcp_src_0 ! udpsink host=127.0.0.1 port=$((P + 11)) sync=false async=false processing-deadline=0
   rtpbin. ! rtppolardepay stats-interval=0 ! appsink name=sink sync=false" &
recv_pid=$!
pids+=("$recv_pid")
sleep 1
"$PEER" send "$work/send.log" "$FRAMES" "$FPS" \
  "rtpbin name=rtpbin rtcp-sync-send-time=false
   appsrc name=src ! rtppolarpay mtu=1400 ! rtpbin.send_rtp_sink_0
   rtpbin.send_rtp_src_0 ! udpsink host=127.0.0.1 port=$P
   rtpbin.send_rtcp_src_0 ! udpsink host=127.0.0.1 port=$((P + 1)) sync=false async=false processing-deadline=0
   udpsrc port=$((P + 11)) ! rtpbin.recv_rtcp_sink_0" || fail "sender failed"
wait "$recv_pid" || fail "receiver got fewer than $FRAMES frames ($(wc -l <"$work/recv.log"))"

awk -v frames="$FRAMES" '
  NR == FNR { capture[$2] = $3; sent++; next }
  {
    received++
    if (!($1 in capture)) { printf "unknown sender PTS %s\n", $1; bad++ }
    if ($4 != 1) { printf "records differ in frame with PTS %s\n", $1; bad++ }
    if ($2 == "-") { if (mapped) { printf "x-ntp missing after the first report\n"; bad++ } unmapped++; next }
    mapped++
    d = ($2 - capture[$1]) / 1e6; if (d < 0) d = -d
    if (d > max) max = d
    if (d > 1.0) { printf "frame PTS %s: mapped capture time off by %.3f ms\n", $1, d; bad++ }
  }
  END {
    printf "sent %d, received %d, RTCP-mapped %d (max |error| %.3f ms), before the first SR %d\n",
           sent, received, mapped, max, unmapped
    if (sent != frames || received != frames) bad++
    if (unmapped > 20) { print "too many frames before the first sender report"; bad++ }
    exit bad ? 1 : 0
  }' "$work/send.log" "$work/recv.log" || fail "timestamps or records do not match"

# ---- part 2: the real scripts, when the elements they use are built
missing=""
for e in laserscenesrc polarmap laserpeak conetriangulate profileplot pointcloudsink; do
  gst-inspect-1.0 "$e" >/dev/null 2>&1 || missing+=" $e"
done
if [ -n "$missing" ]; then
  echo ">> part 2 not run: not built:$missing"
  echo "1 passed, 0 failed"
  exit 0
fi
read -r A B C <<<"$(free_ports 3)"
echo ">> part 2: robot-pipe-profiler.sh -> host-view.sh, ports $A $B $C"
if ldd "$BUILD/gst/rtppolar/libgstrtppolar.so" 2>/dev/null | grep -q libasan; then
  # Sanitizer build: gst-launch-1.0 is not instrumented, so it needs the runtimes preloaded to
  # load our plugins; leaks are checked by the element tests, not in gst-launch-1.0's exit.
  export LD_PRELOAD="$(gcc -print-file-name=libasan.so):$(gcc -print-file-name=libubsan.so)"
  export ASAN_OPTIONS="${ASAN_OPTIONS:-}:detect_leaks=0"
fi
ROBOT=127.0.0.1 PROFILE_PORT=$A POINTS_PORT=$B PREVIEW_PORT=$C VIDEO_SINK=fakesink \
  RECORD="$work/host.ply" DURATION=14 "$ROOT/pipelines/host-view.sh" >"$work/host.out" 2>&1 &
host_pid=$!
pids+=("$host_pid")
# The robot starts once the host listens (a loaded machine can take seconds to get there).
for _ in $(seq 100); do
  grep -q "Setting pipeline to PLAYING" "$work/host.out" 2>/dev/null && break
  sleep 0.2
done
sleep 0.5
HOST=127.0.0.1 PROFILE_PORT=$A POINTS_PORT=$B PREVIEW_PORT=$C SOURCE=scene NUM_BUFFERS=150 \
  "$ROOT/pipelines/robot-pipe-profiler.sh" >"$work/robot.out" 2>&1 \
  || { cat "$work/robot.out"; fail "robot-pipe-profiler.sh failed"; }
wait "$host_pid" || { status=$?; cat "$work/host.out"; fail "host-view.sh failed (exit status $status)"; }
[ -s "$work/host.ply" ] || { cat "$work/host.out" "$work/robot.out"; fail "host-view.sh wrote no PLY"; }
vertices=$(grep -a -m1 '^element vertex' "$work/host.ply" | awk '{print $3}')
echo "host PLY: $vertices points"
[ "${vertices:-0}" -gt 1000 ] || fail "too few points recorded on the host ($vertices)"
echo "2 passed, 0 failed"
