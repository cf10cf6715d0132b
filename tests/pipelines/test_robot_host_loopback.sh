#!/usr/bin/env bash
# Robot -> host over loopback UDP: two processes, rtpbin with RTCP both ways, 10 s at 30 fps.
#
# rtppolar-peer (tests/pipelines/rtppolar_peer.cpp) sends FRAMES live profiles through
# rtppolarpay + rtpbin (rtcp-sync-send-time=false); a second process receives them with rtpbin
# (add-reference-timestamp-meta=true) + rtppolardepay. The sender starts when the receiver says
# its sockets are bound. Asserted:
#   - every frame arrives, each record equal to what was sent;
#   - the sender-PTS meta of every frame equals the sender's PTS;
#   - the timestamp/x-ntp meta (the capture time mapped through the RTCP sender reports) of
#     every frame after the first sender report is within 1 ms of the sender's wall-clock
#     capture time, and at most the first 20 frames (0.67 s) come before that report.
# The real scripts (robot-pipe-profiler.sh -> host-view.sh) are test_robot_host_scripts.sh.
# Ports are picked free at run time (no fixed ports that could collide).
set -euo pipefail
source "$(dirname "$0")/common.sh"

PEER=$BUILD/tests/pipelines/rtppolar-peer
FRAMES=${FRAMES:-300}
FPS=30
[ -x "$PEER" ] || fail "missing $PEER (build the tests first)"
read -r P <<<"$(free_ports 1)"
RTP_CAPS="application/x-rtp,media=application,clock-rate=90000,encoding-name=X-LASER3D,payload=96"

echo ">> $FRAMES frames at $FPS fps, RTP $P, RTCP $P and $((P + 11))"
# the receiver's deadline: the sender's FRAMES / FPS seconds, plus start-up and 30 s of slack
"$PEER" receive "$work/recv.log" "$FRAMES" $((FRAMES / FPS + 30)) \
  "rtpbin name=rtpbin latency=100 add-reference-timestamp-meta=true
   udpsrc port=$P caps=\"$RTP_CAPS\" ! rtpbin.recv_rtp_sink_0
   udpsrc port=$((P + 1)) ! rtpbin.recv_rtcp_sink_0
   rtpbin.send_rtcp_src_0 ! udpsink host=127.0.0.1 port=$((P + 11)) sync=false async=false processing-deadline=0
   rtpbin. ! rtppolardepay stats-interval=0 ! appsink name=sink sync=false" 2>"$work/recv.err" &
recv_pid=$!
pids+=("$recv_pid")
wait_for "$work/recv.err" "rtppolar-peer: listening" "$recv_pid"
"$PEER" send "$work/send.log" "$FRAMES" "$FPS" \
  "rtpbin name=rtpbin rtcp-sync-send-time=false
   appsrc name=src ! rtppolarpay mtu=1400 ! rtpbin.send_rtp_sink_0
   rtpbin.send_rtp_src_0 ! udpsink host=127.0.0.1 port=$P
   rtpbin.send_rtcp_src_0 ! udpsink host=127.0.0.1 port=$((P + 1)) sync=false async=false processing-deadline=0
   udpsrc port=$((P + 11)) ! rtpbin.recv_rtcp_sink_0" || fail "sender failed"
wait "$recv_pid" || { cat "$work/recv.err" >&2; fail "receiver got fewer than $FRAMES frames ($(wc -l <"$work/recv.log"))"; }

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
echo "1 passed, 0 failed"
