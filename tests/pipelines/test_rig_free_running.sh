#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# Free-running rig cameras and commands for instants already past (issue 10, docs/rig.md
# "Capture times"): two laser3d-rig boards whose synthetic cameras run at 10 fps on the shared
# clock; the host commands 12 captures each 40 ms in the past (--lead-ms -40). Asserted:
# - every capture is flagged late (sidecar and DONE) and still served by the frame whose
#   interval [PTS, PTS + 100 ms) contains T (the boards keep the last 2 s of frames);
# - the frame phase is what docs/rig.md says: 0 <= T - PTS < one frame interval, so the two
#   boards' capture times differ by less than one interval (free-running: no trigger);
# - the truth moved with each frame's own time (subject at 50 mm/s x (PTS - base)).
set -euo pipefail
. "$(dirname "$0")/common.sh"
need_plugins laserscene
need_elements rigscenesrc rtpvrawpay rtpvrawdepay
command -v laser3d-rig >/dev/null || fail "laser3d-rig is not on PATH"

read -r control clock files preview < <(python3 "$(dirname "$0")/rig_ports.py")
common=(--control-port "$control" --clock-port "$clock" --file-port "$files")
out=$work/captures
laser3d-rig host "${common[@]}" --preview-port "$preview" --preview-size 80x60 --output "$out" \
  --captures 12 --interval-ms 100 --lead-ms -40 --boards 2 --start-after 1 --linger 3 \
  --report "$work/report.json" >"$work/host.out" 2>"$work/host.err" &
host=$!
pids+=("$host")
for c in 0 2; do
  laser3d-rig board --name "f$c" --camera "$c" "${common[@]}" --preview-port $((preview + c)) \
    --preview-size 80x60 --size 64x48 --fps 10 --free-running --velocity 50,0,0 \
    >"$work/b$c.log" 2>&1 &
  pids+=($!)
done
status=0
wait "$host" || status=$?
[ "$status" = 0 ] || fail "host exited with status $status: $(cat "$work/host.err")"
cat "$work/host.out"
grep -q "captured late" "$work/b0.log" || fail "board 0 did not report the late captures: $(cat "$work/b0.log")"

python3 - "$work/report.json" "$out" <<'PYEOF'
import json, os, sys
report, out = json.load(open(sys.argv[1])), sys.argv[2]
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
        assert 0 <= phase < side['duration_ns'], ('the frame containing T', side)
        assert side['capture_minus_t_ns'] == -phase
        t = (side['pts_ns'] - base) / 1e9
        assert abs(side['subject_mm'][0] - 50.0 * t) < 1e-6, side
        phases.append(phase)
        pts.append(side['pts_ns'])
    assert abs(pts[0] - pts[1]) < 100_000_000 and cap['spread_ns'] == abs(pts[0] - pts[1])
print('frame phase T - PTS: %.1f .. %.1f ms (bound: one interval, 100 ms)'
      % (min(phases) / 1e6, max(phases) / 1e6))
PYEOF
echo "PASS: free-running rig cameras serve the frame containing T, late captures flagged"
