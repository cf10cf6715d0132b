#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# pipelines/pipe-inspection.sh as a user runs it: the report's files exist and parse, and the
# defects it lists are the scene's two dents (pipelines/scenes/pipe-run.yaml) at their chainage
# within one ring spacing (5 mm) and their angle within 5 deg. (The element's own test,
# tests/elements/test_pipereport.cpp, checks every figure against the ring truth.)
set -euo pipefail
. "$(dirname "$0")/common.sh"
out=$work/report
"$ROOT/pipelines/pipe-inspection.sh" "$out" > "$work/stdout"
for f in report.html report.csv report-defects.csv report-map.png report-plot.png; do
  [ -s "$out/$f" ] || fail "no $out/$f"
done
python3 - "$out" "$ROOT/pipelines/scenes/pipe-run.yaml" <<'PY'
import csv, re, sys, base64
out, scene = sys.argv[1], sys.argv[2]
sys.path.insert(0, sys.path[0] or '.')
dents = [tuple(float(x) for x in m) for m in re.findall(
    r"depth_mm: ([0-9.]+), angle_deg: ([0-9.]+),.*position_mm: ([0-9.]+) }", open(scene).read())]
assert len(dents) == 2, dents
defects = list(csv.DictReader(open(out + "/report-defects.csv")))
assert len(defects) == 2, defects
for (depth, angle, position), d in zip(dents, defects):
    assert abs(float(d["chainage_mm"]) - position) <= 5.0, (d, position)
    assert abs((float(d["angle_deg"]) - angle + 180) % 360 - 180) <= 5.0, (d, angle)
    assert d["kind"] == "intrusion", d
rings = list(csv.DictReader(open(out + "/report.csv")))
assert len(rings) == 60 and all(r["valid"] == "1" for r in rings), len(rings)
html = open(out + "/report.html").read()
for png in ("report-map.png", "report-plot.png"):
    data = open(out + "/" + png, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", png
    assert ("data:image/png;base64," + base64.b64encode(data).decode()) in html, png + " not inlined"
assert html.count('<img ') == 2 and "http" not in html
print("ok: defects", [(d["chainage_mm"], d["angle_deg"], d["depth_mm"]) for d in defects])
PY
grep -q "1 intrusion at" "$work/stdout" || fail "the script did not print the defects: $(cat "$work/stdout")"
