#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# What a capture-time spread does to the rig's reconstruction (issue 10, 001 eq. 16, docs/rig.md
# "Capture times"): the synthetic face moves at 50 mm/s across the rig; the four outer cameras
# see it Δ later than the reference (laser3d-rig-scene --skew-ms 0,Δ,Δ,Δ,Δ), and the capture is
# reconstructed with the true rig (pipelines/rig-reconstruct.sh) and scored against the exact
# depth at the reference's instant. Eq. 16 with the 0.2 mm depth step: the spread must stay under
# d_min / v = 4 ms. Asserted:
# - Δ = 0 and Δ = 2 ms (0.1 mm of motion, what a settled net clock and a trigger give with room
#   to spare) measure alike: >= 95 % of the face within 0.5 mm, RMS < 0.25 mm, coverage > 90 %;
# - Δ = 8.6 ms (001's measured pin-trigger spread: 0.43 mm of motion) is visibly worse: at least
#   5 points fewer pixels within 0.5 mm, or an RMS at least 0.1 mm higher, than Δ = 0.
set -euo pipefail
. "$(dirname "$0")/common.sh"
root=$ROOT
cd "$work"

for skew in 0 2 8.6; do
  d=skew$skew
  mkdir -p "$d/capture"
  laser3d-rig-scene --output "$d/capture" --rig-file "$d/capture/rig.yaml" --truth "$d/capture/truth.tiff" \
    --velocity 50,0,0 --skew-ms "0,$skew,$skew,$skew,$skew" > "$d/scene.log" 2>&1 || { cat "$d/scene.log"; fail "laser3d-rig-scene"; }
  CAPTURE=$d/capture RIG=$d/capture/rig.yaml "$root/pipelines/rig-reconstruct.sh" "$d/out" > "$d/rec.log" 2>&1 \
    || { cat "$d/rec.log"; fail "rig-reconstruct.sh (skew $skew ms)"; }
  laser3d-depth-view --input "$d/out/depth.png" --output "$d/check.png" --truth "$d/capture/truth.tiff" \
    > "$d/score.log" 2>&1 || { cat "$d/score.log"; fail "laser3d-depth-view"; }
  echo "spread $skew ms: $(grep -E 'within' "$d/score.log")"
done

python3 - skew0/score.log skew2/score.log skew8.6/score.log <<'PYEOF'
import re, sys
def read(path):
    text = open(path).read()
    get = lambda pattern: float(re.search(pattern, text).group(1))
    return {'coverage': get(r'face coverage ([0-9.]+) %'), 'w05': get(r'within 0\.5 mm ([0-9.]+) %'),
            'rms': get(r'RMS of the rest ([0-9.]+) mm')}
s0, s2, s86 = (read(p) for p in sys.argv[1:])
for name, s in (('0 ms', s0), ('2 ms', s2)):
    assert s['w05'] >= 95 and s['rms'] < 0.25 and s['coverage'] > 90, (name, s)
assert s86['w05'] <= s0['w05'] - 5 or s86['rms'] >= s0['rms'] + 0.1, ('8.6 ms should be visibly worse', s0, s86)
print('within 0.5 mm / RMS / coverage: 0 ms %.2f %% / %.3f mm / %.2f %%; 2 ms %.2f %% / %.3f mm / %.2f %%; '
      '8.6 ms %.2f %% / %.3f mm / %.2f %%' % (s0['w05'], s0['rms'], s0['coverage'], s2['w05'], s2['rms'],
                                           s2['coverage'], s86['w05'], s86['rms'], s86['coverage']))
PYEOF
echo "PASS: a 2 ms spread reconstructs as well as none; 001's 8.6 ms does not (eq. 16: under 4 ms)"
