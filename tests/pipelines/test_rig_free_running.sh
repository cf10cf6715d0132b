#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# Free-running rig cameras and commands for instants already past (issue 10, docs/rig.md
# "Capture times"): two laser3d-rig boards whose synthetic cameras run at 10 fps on the shared
# clock; the host commands 12 captures each 40 ms in the past (--lead-ms -40). Asserted:
# - every capture is flagged late (sidecar and DONE) and still served: board 0 by the frame whose
#   interval [PTS, PTS + 100 ms) contains T, board 2 (--nearest-frame) by the frame nearest T,
#   within half an interval (the boards keep the last 2 s of frames);
# - the host's --png writes camN.png with exactly the PGM's pixels;
# - the host's '+' preview (--preview-png) shows the two live cameras and the three others missing;
# - the frame phase is what docs/rig.md says: 0 <= T - PTS < one frame interval, so the two
#   boards' capture times differ by less than 1.5 intervals (free-running: no trigger);
# - the truth moved with each frame's own time (subject at 50 mm/s x (PTS - base)).
set -euo pipefail
. "$(dirname "$0")/common.sh"
. "$(dirname "$0")/rig_common.sh"

out=$work/captures
start_rig_host --preview-size 80x60 --output "$out" --captures 12 --interval-ms 130 --lead-ms -40 \
  --boards 2 --start-after 1 --linger 30 --report "$work/report.json" --png \
  --preview-png "$work/plus.png"
for c in 0 2; do
  # board 0 takes the frame containing T, board 2 the frame nearest T
  selection=(); [ $c = 2 ] && selection=(--nearest-frame)
  laser3d-rig board --name "f$c" --camera "$c" "${common[@]}" --preview-port $((preview + c)) \
    --preview-size 80x60 --size 64x48 --fps 10 --free-running --velocity 50,0,0 "${selection[@]}" \
    >"$work/b$c.log" 2>&1 &
  pids+=($!)
done
status=0
wait "$host" || status=$?
[ "$status" = 0 ] || fail "host exited with status $status: $(cat "$work/host.err")"
cat "$work/host.out"
grep -q "captured late" "$work/b0.log" || fail "board 0 did not report the late captures: $(cat "$work/b0.log")"

python3 - "$work/report.json" "$out" "$(dirname "$0")" <<'PYEOF'
import json, os, sys
sys.path.insert(0, sys.argv[3])
import pngread
report, out = json.load(open(sys.argv[1])), sys.argv[2]
nearest = []
base = report['base_ns']
assert len(report['captures']) == 12
phases = []
for cap in report['captures']:
    assert sorted(cap['files']) == [0, 2] and sorted(cap['expected']) == [0, 2], cap
    assert cap['late'] == 2, ('both flagged late', cap)
    pts = []
    for c in (0, 2):
        side = json.load(open(os.path.join(out, '%06d' % cap['id'], 'cam%d.json' % c)))
        assert side['late'] is True and side['duration_ns'] == 100_000_000, side
        phase = side['t_ns'] - side['pts_ns']
        if c == 0:
            assert side['selection'] == 'containing'
            assert 0 <= phase < side['duration_ns'], ('the frame containing T', side)
        else:
            assert side['selection'] == 'nearest'
            assert abs(phase) <= side['duration_ns'] // 2, ('the frame nearest T', side)
            nearest.append(phase)
        assert side['capture_minus_t_ns'] == -phase
        # --png: the host's lossless PNG holds the PGM's pixels, the sidecar is the same
        folder = os.path.join(out, '%06d' % cap['id'])
        pgm = open(os.path.join(folder, 'cam%d.pgm' % c), 'rb').read()
        width, height, depth, channels, rows = pngread.read_png(os.path.join(folder, 'cam%d.png' % c))
        assert (width, height, depth, channels) == (64, 48, 8, 1)
        assert b''.join(rows) == pgm[len(pgm) - 64 * 48:], 'PNG pixels differ from the PGM'
        t = (side['pts_ns'] - base) / 1e9
        assert abs(side['subject_mm'][0] - 50.0 * t) < 1e-6, side
        phases.append(phase)
        pts.append(side['pts_ns'])
    # containing T: T - 100 ms < PTS <= T; nearest: |T - PTS| <= 50 ms; so under 150 ms apart
    assert abs(pts[0] - pts[1]) < 150_000_000 and cap['spread_ns'] == abs(pts[0] - pts[1])
# captures 130 ms apart against 100 ms frames: T walks 30 ms a capture through the frame
# interval, so the two rules must differ: the frame nearest T is sometimes the one after T
# (phase < 0), and the frame containing T sometimes ends more than half an interval after it
assert min(nearest) < 0, ('the nearest frame was never the next one', nearest)
assert max(p for i, p in enumerate(phases) if i % 2 == 0) > 50_000_000, phases
# the '+' the host wrote at its end (boards 0 and 2 still sending): camera 0 centre, 2 right,
# live (a rendered face: many grey levels); 1 left, 3 top, 4 bottom shown missing (black with
# grey diagonals under the label bar); the corners are the background
width, height, depth, channels, rows = pngread.read_png(os.path.join(os.path.dirname(sys.argv[1]), 'plus.png'))
assert (width, height, depth, channels) == (240, 180, 8, 1), (width, height, depth, channels)
def tile(col, row):
    return [bytes(rows[row * 60 + y][col * 80:(col + 1) * 80]) for y in range(60)]
for c, (col, row) in enumerate([(1, 1), (0, 1), (2, 1), (1, 0), (1, 2)]):
    body = tile(col, row)[16:]
    levels = set(b''.join(body))
    if c in (0, 2):
        assert len(levels) > 20, ('camera %d should be live' % c, sorted(levels)[:10])
    else:
        assert levels == {0, 90}, ('camera %d should be shown missing' % c, sorted(levels))
        for y in range(16, 60):   # the diagonal from the top-left corner
            assert body[y - 16][round(y * 79 / 59)] == 90, ('diagonal of camera %d' % c, y)
for col, row in [(0, 0), (2, 0), (0, 2), (2, 2)]:
    assert set(b''.join(tile(col, row))) == {32}, 'background'
print("'+' preview: cameras 0 and 2 live, 1, 3, 4 shown missing")
print('frame phase T - PTS: %.1f .. %.1f ms (bound: one interval, 100 ms); nearest frame: '
      '%.1f .. %.1f ms (bound: half an interval, 50 ms)'
      % (min(phases) / 1e6, max(phases) / 1e6, min(nearest) / 1e6, max(nearest) / 1e6))
PYEOF
echo "PASS: free-running rig cameras serve the frame containing T, late captures flagged"
