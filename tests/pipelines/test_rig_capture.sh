#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# The rig's capture side on loopback (issue 10, docs/rig.md "Capture"): laser3d-rig host and five
# laser3d-rig board processes with the synthetic rig cameras triggered for the commanded
# instant, a face moving at 50 mm/s, 150 captures at 10/s once the five boards are ready (their
# HELLO ready=1, sent once their net clocks settled). Asserted against the truth:
# - every capture commanded while all five boards run yields five complete PGM + JSON pairs in
#   one folder; a reader polling the folders while they are written never opens a partial file;
# - each frame's PTS on the shared clock is the commanded T (trigger), and the subject in the
#   truth is where 50 mm/s x (PTS - base time) puts it (the frame was rendered for that instant);
#   the five capture instants on the true time line then differ by the boards' clock errors
#   against CLOCK_MONOTONIC: their spread per capture < 1 ms in 95 % of captures (all < 2 ms);
# - T every 100 ms on the shared clock (10 captures/s, a fixed schedule);
# - the boards' network clocks agree with the host's (on one machine both are CLOCK_MONOTONIC:
#   clock_minus_local_ns is the true error): median well under 1 ms; each reports a round trip;
# - board 2 killed mid-run is reported missing, the four others deliver every capture meanwhile,
#   and when restarted it rejoins and delivers again;
# - every camera's preview reaches the host at >= 9.5 Hz (10 Hz default), with RTCP both ways: the
#   boards' sender reports give the host each frame's capture time (end-to-end latency > 0 and
#   < 100 ms median), the host's receiver reports reach every board (round trip < 100 ms);
# - hostile file streams (over-size header, a file already received, a cut 33 MiB stream) are
#   refused without the announced size ever being allocated and without leaving a file;
# - malformed datagrams sent to the host are counted and ignored.
set -euo pipefail
. "$(dirname "$0")/common.sh"
. "$(dirname "$0")/rig_common.sh"

out=$work/captures
captures=150

# T = now + 400 ms: on this loaded machine a board just restarted got its first commands up to
# 311 ms after they were sent (a capture commanded 150 ms ahead came 161 ms late); captures still
# go at 10/s, overlapping
start_rig_host --preview-size 80x60 --output "$out" --captures $captures --interval-ms 100 \
  --lead-ms 400 --boards 5 --start-after 1 --linger 30 --report "$work/report.json" \
  --preview-png "$work/plus.png"
declare -A board
start_board() {
  laser3d-rig board --name "b$1" --camera "$1" "${common[@]}" --preview-port $((preview + $1)) \
    --preview-size 80x60 --size 64x48 --velocity 50,0,0 >>"$work/b$1.log" 2>&1 &
  pids+=($!)
  board[$1]=$!
}
for c in 0 1 2 3 4; do start_board "$c"; done

# the reader: opens every file (not the hidden temporaries) as soon as it appears, checks it whole
python3 "$(dirname "$0")/rig_poll.py" "$out" "$work/poll.txt" "$host" 64 48 &
poller=$!
pids+=("$poller")

# hostile datagrams to the host while it runs
python3 -c '
import socket, sys
s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
for m in [b"", b"L3DRIG/1", b"L3DRIG/1 HELLO board=x", b"\xff" * 600, b"L3DRIG/1 CAPTURE id=1 t=2",
          b"GARBAGE " * 10, b"L3DRIG/1 HELLO board=a/b camera=0 port=1",
          b"L3DRIG/1 HELLO board=a camera=0 port=0 port=1", b"L3DRIG/1 BASE base=1"]:
    s.sendto(m, ("127.0.0.1", int(sys.argv[1])))
' "$control"

# wait_for_file PATH: until PATH exists (an event), failing when the host ends first
wait_for_file() {
  while [ ! -e "$1" ]; do
    kill -0 "$host" 2>/dev/null || fail "host ended before $1: $(cat "$work/host.err")"
    sleep 0.05
  done
}

# Board 2 dies once capture 3 is whole and comes back once the host has declared it missing
# (2.5 s without its HELLO): events, not sleeps, so a slow start cannot reorder them; the
# restarted board rejoins after its clock settles, well inside the 150 captures (15 s), and
# sends its preview for seconds more (the rate is measured over the last 4 s).
wait_for_file "$out/000003/cam2.json"
kill -KILL "${board[2]}"
wait_for "$work/host.err" "board b2 (camera 2) missing" "$host" 60
start_board 2

# Hostile file streams for capture 1 on the host's file port (the boards' own arrive beside):
# a size over the protocol's bound (refused at the header), a file already received whole (never
# replaced), and a camN.png the host never got, announced at the bound (33 MiB) and cut after
# 1000 bytes: streamed into a temporary file, so the host's peak memory does not grow by the
# announced size, and removed.
hwm() { awk '/^VmHWM/ {print $2}' "/proc/$host/status"; }
hwm_before=$(hwm)
python3 - "$files" <<'PYEOF'
import socket, sys
def stream(data):
    s = socket.create_connection(("127.0.0.1", int(sys.argv[1])))
    s.sendall(data)
    s.close()
stream(b"L3DRIG/1 FILE id=1 name=cam0.pgm size=268435456\n")
stream(b"L3DRIG/1 FILE id=1 name=cam0.json size=10\n0123456789")
stream(b"L3DRIG/1 FILE id=1 name=cam0.png size=34603008\n" + b"\x89PNG" * 250)
PYEOF
wait_for "$work/host.err" "cam0.png: truncated (1000 of 34603008 bytes)" "$host" 30
wait_for "$work/host.err" "capture 1 cam0.json already received" "$host" 30
wait_for "$work/host.err" "file cam0.pgm of 268435456 bytes (at most 34603008)" "$host" 30
hwm_after=$(hwm)
[ $((hwm_after - hwm_before)) -lt 16384 ] \
  || fail "the host's peak memory grew by $((hwm_after - hwm_before)) KiB for a cut 33 MiB stream"
[ ! -e "$out/000001/cam0.png" ] || fail "a truncated stream left $out/000001/cam0.png"
echo "hostile file streams refused; host peak memory +$((hwm_after - hwm_before)) KiB"

status=0
wait "$host" || status=$?
[ "$status" = 0 ] || fail "host exited with status $status: $(cat "$work/host.err")"
wait "$poller"
for c in 0 1 2 3 4; do kill -INT "${board[$c]}" 2>/dev/null || true; done
for c in 0 1 2 3 4; do wait "${board[$c]}" 2>/dev/null || true; done
cat "$work/host.out"
grep -h "clock settled" "$work"/b*.log
# RTCP the other way: every board got the host's receiver reports about its preview, with the
# round trip they carry (RFC 3550: now - LSR - DLSR)
for c in 0 1 2 3 4; do
  line=$(grep "preview RTCP" "$work/b$c.log" | tail -n 1)
  [[ "$line" =~ RTCP:\ ([0-9]+)\ receiver\ reports\ from\ the\ host,\ round\ trip\ ([0-9.]+)\ ms ]] \
    || fail "board $c: no RTCP summary: $(tail -n 3 "$work/b$c.log")"
  [ "${BASH_REMATCH[1]}" -ge 2 ] || fail "board $c: ${BASH_REMATCH[1]} receiver reports"
  awk -v r="${BASH_REMATCH[2]}" 'BEGIN { exit !(r > 0 && r < 100) }' || fail "board $c: RTCP round trip ${BASH_REMATCH[2]} ms"
  echo "board $c: ${BASH_REMATCH[1]} RTCP receiver reports, round trip ${BASH_REMATCH[2]} ms"
done

grep -q "board b2 (camera 2) missing" "$work/host.err" || fail "board 2 not reported missing: $(cat "$work/host.err")"
grep -q "board b2 (camera 2) rejoined" "$work/host.err" || fail "board 2 did not rejoin: $(cat "$work/host.err") $(cat "$work/b2.log")"
read -r opened partial rest < "$work/poll.txt"
[ "$partial" = 0 ] || fail "the reader opened $partial partial files: $rest"
[ "$opened" -ge $((captures * 8)) ] || fail "the reader saw only $opened files"
echo "reader: $opened files opened while being written, none partial"

python3 - "$work/report.json" "$out" "$captures" <<'PYEOF' || { tail -n 5 "$work"/b*.log; fail "capture report: see above"; }
import json, os, statistics, sys
report, out, captures = json.load(open(sys.argv[1])), sys.argv[2], int(sys.argv[3])
base = report['base_ns']
assert len(report['captures']) == captures, len(report['captures'])
assert report['bad_files'] == 3, report['bad_files']
errors = {c: [] for c in range(5)}
leads, after_t, ts, without_2, clock_spreads = [], [], [], [], []
full = reported_missing = after = 0
gone = False
for cap in report['captures']:
    cid, cams, expected = cap['id'], sorted(cap['files']), set(cap['expected'])
    folder = os.path.join(out, '%06d' % cid)
    # every board commanded delivers, the killed one excepted (a board is commanded once it has
    # said ready=1, and until the host declares it missing)
    assert set(cams) >= expected - {2} and set(cams) <= expected, (cid, cams, expected)
    # the four boards that were never stopped are commanded and deliver in every capture
    assert expected >= {0, 1, 3, 4} and set(cams) >= {0, 1, 3, 4}, (cid, cams, expected)
    without_2.append(2 not in cams)
    ts.append(cap['t_ns'])
    full += expected == {0, 1, 2, 3, 4} and len(cams) == 5
    if 2 in expected and 2 not in cams:
        reported_missing += 1
        gone = True
    after += gone and 2 in cams
    pts, clock_errors = [], []
    for c in cams:
        side = json.load(open(os.path.join(folder, 'cam%d.json' % c)))
        assert side['capture'] == cid and side['camera'] == c and side['board'] == 'b%d' % c
        assert side['t_ns'] == cap['t_ns'] and not side['late'], side
        assert side['pts_ns'] == side['t_ns'], ('triggered: the frame of exactly T', side)
        t = (side['pts_ns'] - base) / 1e9
        assert abs(side['subject_mm'][0] - 50.0 * t) < 1e-6, (side['subject_mm'], 50.0 * t)
        assert side['subject_mm'][1] == 0 and side['subject_mm'][2] == 405
        assert side['clock_rtt_ns'] > 0 and abs(side['clock_error_ns']) < 2_000_000, side
        # the host's report holds each board's clock statistics of the capture (its sidecar's)
        assert cap['clock'][str(c)] == [side['clock_offset_ns'], side['clock_rtt_ns']], (cid, c, cap['clock'])
        errors[c].append(abs(side['clock_minus_local_ns']))
        clock_errors.append(side['clock_minus_local_ns'])
        leads.append(side['lead_at_arrival_ns'] / 1e6)
        pts.append(side['pts_ns'])
        pgm = open(os.path.join(folder, 'cam%d.pgm' % c), 'rb').read()
        assert len(pgm) == 13 + 64 * 48 and len(set(pgm[13:])) > 20, 'a rendered face'
    after_t.append(cap['last_file_after_t_ns'] / 1e6)
    spread = max(pts) - min(pts)
    assert spread < 1_000_000 and cap['spread_ns'] == spread, (cid, spread, cap['spread_ns'])
    # The PTS are T by the trigger: the capture instants differ on the true time line by the
    # boards' clock errors. clock_minus_local_ns is each net clock minus the machine's own
    # CLOCK_MONOTONIC (the host's clock too): their spread is the capture-time spread.
    clock_spreads.append(max(clock_errors) - min(clock_errors))
assert reported_missing >= 5, 'captures that listed the dead board 2 as missing: %d' % reported_missing
# board 2 is absent from one unbroken run of captures (killed, missing, rejoined), no other gap
runs = sum(1 for i, w in enumerate(without_2) if w and (i == 0 or not without_2[i - 1]))
assert runs == 1, 'board 2 absent in %d separate runs of captures' % runs
# the schedule: T every 100 ms (10 captures/s) on the shared clock
rate_ms = (ts[-1] - ts[0]) / (len(ts) - 1) / 1e6
assert abs(rate_ms - 100.0) < 0.5, 'captures every %.2f ms' % rate_ms
clock_spreads.sort()
print('capture-time spread of the boards (their net clocks against the true clock): median %.1f us, '
      '95th percentile %.1f us, max %.1f us' % (clock_spreads[len(clock_spreads) // 2] / 1e3,
      clock_spreads[int(0.95 * (len(clock_spreads) - 1))] / 1e3, clock_spreads[-1] / 1e3))
# the issue's bound for triggered cameras: five capture times within 1 ms (here 95 % of the
# captures; every one within 2 ms, the per-board bound above, so that a loaded machine's one slow
# poll does not fail the run: under load average 11-14 the worst board error seen was 0.47 ms)
assert clock_spreads[int(0.95 * (len(clock_spreads) - 1))] < 1_000_000 and clock_spreads[-1] < 2_000_000, clock_spreads[-5:]
assert full >= 10, 'captures with all five cameras: %d' % full
assert after >= 5, 'captures after board 2 rejoined: %d' % after
assert sorted(report['captures'][-1]['files']) == [0, 1, 2, 3, 4]
for c in range(5):
    e = errors[c]
    med = statistics.median(e)
    print('board %d: clock error |net - host| median %.1f us, max %.1f us over %d captures'
          % (c, med / 1e3, max(e) / 1e3, len(e)))
    # the boards say ready only once their clocks settled within 1 ms (--clock-tolerance-us);
    # before that fix, a rejoining board's first captures were 10-34 ms off (docs/rig.md)
    assert med < 500_000 and max(e) < 2_000_000, 'clock error of board %d: median %.3f, max %.3f ms' % (c, med / 1e6, max(e) / 1e6)
# per board over the run: net-clock offset and round trip to the host (loopback: far below 1 ms)
for c, b in enumerate(report['boards_clock']):
    assert b is not None and b['camera'] == c and b['captures'] >= 100, (c, b)
    assert abs(b['offset_median_ns']) < 1_000_000 and 0 < b['rtt_median_ns'] < 100_000_000, (c, b)
    print('board %d: offset median %.1f us, round trip median %.1f us (host report)'
          % (c, b['offset_median_ns'] / 1e3, b['rtt_median_ns'] / 1e3))
leads.sort(); after_t.sort()
print('lead at arrival (T - board clock): min %.1f, median %.1f ms; last file after T: median %.1f, max %.1f ms'
      % (leads[0], leads[len(leads) // 2], after_t[len(after_t) // 2], after_t[-1]))
for c, hz in enumerate(report['previews_hz']):
    med, worst = report['preview_latency_median_ms'][c], report['preview_latency_max_ms'][c]
    print('preview cam %d: %.2f Hz, latency median %.1f ms, max %.1f ms, %d RTCP sender reports'
          % (c, hz, med, worst, report['sender_reports'][c]))
    assert hz >= 9.5, 'preview of camera %d at %.2f Hz' % (c, hz)
    # capture (the board's net clock, via its RTCP sender reports) to arrival at the host: after
    # the capture (clocks agree to < 2 ms, asserted above), and within the ~10 ms loopback needs
    # plus the scheduling of a loaded machine
    assert report['sender_reports'][c] >= 3, report['sender_reports']
    assert 0 < med < 100 and worst < 500, ('preview latency of camera %d' % c, med, worst)
assert report['malformed'] == 9, report['malformed']
print('%d captures: %d with five cameras, %d listing the killed board missing, %d after it '
      'rejoined; %d malformed datagrams ignored' % (captures, full, reported_missing, after,
                                                    report['malformed']))
PYEOF
echo "PASS: rig capture on loopback"
