#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# `meson install` gives a usable system (issue 15 item 7): installed into a DESTDIR, the
# pipe-profiler demo runs from the installed files only — the installed script and its installed
# calibration files, the installed tools on PATH, the installed plugins (GST_PLUGIN_PATH into the
# DESTDIR, no build tree on any path) and the installed libraries — and measures the synthetic
# 118 mm pipe. `--tags runtime` (what cross/package.sh installs for a board) holds the plugins,
# libraries, tools, scripts and calibration files, and no development files.
set -euo pipefail
. "$(dirname "$0")/common.sh"
need_plugins laserscene polarmap laserpeak triangulate pointcloud profileplot

read -r prefix libdir datadir < <(meson introspect --buildoptions "$BUILD" | python3 -c '
import json, sys
o = {x["name"]: x["value"] for x in json.load(sys.stdin)}
print(o["prefix"], o["libdir"], o["datadir"])')
root=$work/root
meson install -C "$BUILD" --destdir "$root" --no-rebuild --quiet
installed=$root$prefix
plugindir=$installed/$libdir/gstreamer-1.0
scripts=$installed/$datadir/gst-laser3d/pipelines
for f in "$scripts/pipe-profile-demo.sh" "$scripts/robot-pipe-profiler.sh" "$scripts/common.sh" \
         "$scripts/calib/pirate-camera-640x480.yaml" "$scripts/calib/pirate-sensor.yaml" \
         "$scripts/sdp/robot-points.sdp" "$scripts/systemd/gst-laser3d-pipe-profiler.service" \
         "$installed/$datadir/doc/gst-laser3d/README.md" "$installed/$datadir/doc/gst-laser3d/calibration.md" \
         "$installed/bin/laser3d-launch"; do
  [ -s "$f" ] || fail "not installed: ${f#"$root"}"
done
[ -x "$scripts/pipe-profile-demo.sh" ] || fail "the installed scripts are not executable"
echo "ok: installed under $prefix: plugins in $libdir/gstreamer-1.0, scripts and calib/ in $datadir/gst-laser3d/pipelines, docs in $datadir/doc/gst-laser3d"

# From the installed tree only: no build-tree plugin path, tool or library on any search path.
run_installed() {
  env -u GST_PLUGIN_PATH -u LASER3D_BUILD_ROOT -u LASER3D_SOURCE_ROOT \
    PATH="$installed/bin:/usr/bin:/bin" GST_PLUGIN_PATH_1_0="$plugindir" \
    GST_REGISTRY_1_0="$work/installed-registry.bin" LD_LIBRARY_PATH="$installed/$libdir" "$@"
}
for e in polarmap laserpeak conetriangulate pointcloudsink profileplot laserscenesrc; do
  file=$(run_installed gst-inspect-1.0 "$e" | sed -n 's/^  Filename *//p')
  [[ "$file" == "$plugindir/"* ]] || fail "$e loads from '$file', not from the installed $plugindir"
done
resolved=$(run_installed ldd "$plugindir/libgstpolarmap.so" | awk '/liblaser3d/ {print $3}')
[ -n "$resolved" ] || fail "libgstpolarmap.so links no liblaser3d library?"
for lib in $resolved; do
  [[ "$lib" == "$installed/$libdir/"* ]] || fail "libgstpolarmap.so resolves $lib outside the installed tree"
done
echo "ok: the elements and their libraries load from the installed tree"

mkdir -p "$work/run"
(cd "$work/run" && run_installed OUT="$work/run/out" FRAMES=8 "$scripts/pipe-profile-demo.sh") > "$work/demo.log" ||
  { cat "$work/demo.log" >&2; fail "the installed pipe-profile-demo.sh failed"; }
cat "$work/demo.log"
for f in pipe.ply pipe-profile.png pipe-camera.png pipe-fit.log; do
  [ -s "$work/run/out/$f" ] || fail "the installed demo wrote no $f"
done
# the scene's true diameter is 118 mm (the demo's pipe-radius=59)
python3 - "$work/demo.log" <<'PY'
import re, sys
m = re.search(r"fitted diameter ([0-9.]+) mm \(mean of (\d+) rings.*true ([0-9.]+) mm", open(sys.argv[1]).read())
assert m, "no diameter line in the installed demo's output"
fitted, rings, truth = float(m.group(1)), int(m.group(2)), float(m.group(3))
assert truth == 118.0 and rings == 8, (truth, rings)
assert abs(fitted - truth) <= 0.1, f"fitted {fitted} mm, true {truth} mm"
print(f"ok: the installed demo measured {fitted:.3f} mm for the true 118 mm pipe")
PY

# What a board's package holds: --tags runtime (cross/package.sh)
runtime=$work/runtime
meson install -C "$BUILD" --destdir "$runtime" --no-rebuild --quiet --tags runtime
for f in "$datadir/gst-laser3d/pipelines/robot-pipe-profiler.sh" "$datadir/gst-laser3d/pipelines/common.sh" \
         "$datadir/gst-laser3d/pipelines/calib/pirate-sensor.yaml" "$libdir/gstreamer-1.0/libgstpolarmap.so" \
         "bin/laser3d-launch"; do
  [ -e "$runtime$prefix/$f" ] || fail "--tags runtime does not install $f"
done
dev=$(find "$runtime" \( -path "*/include" -o -name '*.pc' -o -name 'liblaser3d*.so' \) -print)
[ -z "$dev" ] || fail "--tags runtime installs development files: $dev"
echo "ok: --tags runtime: plugins, libraries, tools, scripts and calibration files; no headers, .pc or .so links"
echo "PASS: meson install gives a system that runs the pipe profiler from the installed files"
