#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# The rig's capture side on loopback (issue 10, docs/rig.md "Capture"): laser3d-rig host and five
# laser3d-rig board processes with the synthetic rig cameras triggered for the commanded
# instant, a face moving at 50 mm/s, 80 captures at 10/s. Asserted against the truth:
# - every capture commanded while all five boards run yields five complete PGM + JSON pairs in
#   one folder; a reader polling the folders while they are written never opens a partial file;
# - each frame's PTS on the shared clock is the commanded T (trigger), so the five capture times
#   of a capture agree to < 1 ms (the report's spread and the sidecars'), and the subject in the
#   truth is where 50 mm/s x (PTS - base time) puts it (the frame was rendered for that instant);
# - the boards' network clocks agree with the host's (on one machine both are CLOCK_MONOTONIC:
#   clock_minus_local_ns is the true error): median well under 1 ms; each reports a round trip;
# - board 2 killed mid-run is reported missing, the four others deliver every capture meanwhile,
#   and when restarted it rejoins and delivers again;
# - every camera's preview reaches the host at >= 9.5 Hz (10 Hz default);
# - malformed datagrams sent to the host are counted and ignored.
set -euo pipefail
. "$(dirname "$0")/common.sh"
need_plugins laserscene
need_elements rigscenesrc rtpvrawpay rtpvrawdepay
command -v laser3d-rig >/dev/null || fail "laser3d-rig is not on PATH"

read -r control clock files preview < <(python3 "$(dirname "$0")/rig_ports.py")
out=$work/captures
common=(--control-port "$control" --clock-port "$clock" --file-port "$files")
captures=80

laser3d-rig host "${common[@]}" --preview-port "$preview" --preview-size 80x60 --output "$out" \
  --captures $captures --interval-ms 100 --lead-ms 150 --start-after 4 --linger 4 \
  --report "$work/report.json" --preview-png "$work/plus.png" >"$work/host.out" 2>"$work/host.err" &
host=$!
pids+=("$host")
wait_for "$work/host.out" "clock on port" "$host"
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

# board 2 dies once ten captures are under way and comes back once the host has declared it
# missing (2.5 s without its HELLO): events, not sleeps, so a slow start cannot reorder them
for ((i = 0; i < 1200; i++)); do
  [ -d "$out/000010" ] && break
  sleep 0.05
done
[ -d "$out/000010" ] || fail "no capture 10 within 60 s: $(cat "$work/host.err") $(tail -n 3 "$work"/b*.log)"
kill -KILL "${board[2]}"
wait_for "$work/host.err" "board b2 (camera 2) missing" "$host" 30
start_board 2
status=0
wait "$host" || status=$?
[ "$status" = 0 ] || fail "host exited with status $status: $(cat "$work/host.err")"
wait "$poller"
for c in 0 1 2 3 4; do kill -INT "${board[$c]}" 2>/dev/null || true; done
cat "$work/host.out"

grep -q "board b2 (camera 2) missing" "$work/host.err" || fail "board 2 not reported missing: $(cat "$work/host.err")"
grep -q "board b2 (camera 2) rejoined" "$work/host.err" || fail "board 2 did not rejoin: $(cat "$work/host.err")"
read -r opened partial rest < "$work/poll.txt"
[ "$partial" = 0 ] || fail "the reader opened $partial partial files: $rest"
[ "$opened" -ge $((captures * 8)) ] || fail "the reader saw only $opened files"
echo "reader: $opened files opened while being written, none partial"

python3 - "$work/report.json" "$out" "$captures" <<'PYEOF'
import json, os, statistics, sys
report, out, captures = json.load(open(sys.argv[1])), sys.argv[2], int(sys.argv[3])
base = report['base_ns']
assert len(report['captures']) == captures, len(report['captures'])
errors = {c: [] for c in range(5)}
full = reported_missing = after = 0
gone = False
for cap in report['captures']:
    cid, cams, expected = cap['id'], sorted(cap['files']), set(cap['expected'])
    folder = os.path.join(out, '%06d' % cid)
    # every board commanded delivers, the killed one excepted (a board is commanded once it has
    # said ready=1, and until the host declares it missing)
    assert set(cams) >= expected - {2} and set(cams) <= expected, (cid, cams, expected)
    full += expected == {0, 1, 2, 3, 4} and len(cams) == 5
    if 2 in expected and 2 not in cams:
        reported_missing += 1
        gone = True
    after += gone and 2 in cams
    pts = []
    for c in cams:
        side = json.load(open(os.path.join(folder, 'cam%d.json' % c)))
        assert side['capture'] == cid and side['camera'] == c and side['board'] == 'b%d' % c
        assert side['t_ns'] == cap['t_ns'] and not side['late'], side
        assert side['pts_ns'] == side['t_ns'], ('triggered: the frame of exactly T', side)
        t = (side['pts_ns'] - base) / 1e9
        assert abs(side['subject_mm'][0] - 50.0 * t) < 1e-6, (side['subject_mm'], 50.0 * t)
        assert side['subject_mm'][1] == 0 and side['subject_mm'][2] == 405
        assert side['clock_rtt_ns'] > 0
        errors[c].append(abs(side['clock_minus_local_ns']))
        pts.append(side['pts_ns'])
        pgm = open(os.path.join(folder, 'cam%d.pgm' % c), 'rb').read()
        assert len(pgm) == 13 + 64 * 48 and len(set(pgm[13:])) > 20, 'a rendered face'
    spread = max(pts) - min(pts)
    assert spread < 1_000_000 and cap['spread_ns'] == spread, (cid, spread, cap['spread_ns'])
assert reported_missing >= 5, 'captures that listed the dead board 2 as missing: %d' % reported_missing
assert full >= captures // 2, 'captures with all five cameras: %d' % full
assert after >= 5, 'captures after board 2 rejoined: %d' % after
assert sorted(report['captures'][-1]['files']) == [0, 1, 2, 3, 4]
for c in range(5):
    e = errors[c]
    med = statistics.median(e)
    print('board %d: clock error |net - host| median %.1f us, max %.1f us over %d captures'
          % (c, med / 1e3, max(e) / 1e3, len(e)))
    assert med < 1_000_000, 'clock error of board %d: %.3f ms' % (c, med / 1e6)
for c, hz in enumerate(report['previews_hz']):
    print('preview cam %d: %.2f Hz' % (c, hz))
    assert hz >= 9.5, 'preview of camera %d at %.2f Hz' % (c, hz)
assert report['malformed'] >= 9, report['malformed']
print('%d captures: %d with five cameras, %d listing the killed board missing, %d after it '
      'rejoined; %d malformed datagrams ignored' % (captures, full, reported_missing, after,
                                                    report['malformed']))
PYEOF
echo "PASS: rig capture on loopback"
