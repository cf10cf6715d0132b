#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# Every plugin this configuration builds, as gst-inspect-1.0 sees it (the uninstalled build):
#  - the plugin is found by its name, which is also its feature option and its folder
#    (libgst<name>.so in gst/<name>/ or ext/<name>/), licence LGPL, our package and version;
#  - it registers exactly the elements listed here (docs/architecture.md), each inspectable;
#  - no other plugin of this build exists (a new one must be listed here and get an option).
set -euo pipefail
root=${LASER3D_SOURCE_ROOT:-$(cd "$(dirname "$0")/../.." && pwd)}
fail() { echo "FAIL: $*" >&2; exit 1; }
declare -A elements=(
  [laserpeak]="laserpeak"
  [rtppolar]="rtppolardepay rtppolarpay"
  [pointcloud]="cloudmerge heightmap pointcloudsink"
  [laserscene]="laserscenesrc rigscenesrc"
  [polarmap]="polarmap"
  [triangulate]="conetriangulate"
  [linescan]="linetriangulate"
  [profileplot]="profileplot"
  [pipereport]="pipereport"
  [multiviewstereo]="multiviewstereo"
)
version=$(sed -n "s/^ *version : '\(.*\)',$/\1/p" "$root/meson.build" | head -n 1)
[ -n "$version" ] || fail "no version in meson.build"
built=${LASER3D_PLUGINS:?meson passes the built plugins}
n=0
for p in ${built//,/ }; do
  [ -n "${elements[$p]:-}" ] || fail "plugin $p is built but not listed in this test"
  info=$(gst-inspect-1.0 --no-colors --plugin "$p") || fail "gst-inspect-1.0 --plugin $p: no such plugin"
  file=$(sed -n 's/^ *Filename *//p' <<< "$info")
  [[ "$file" =~ /(gst|ext)/$p/libgst$p\.so$ ]] || fail "plugin $p is loaded from '$file', not <gst|ext>/$p/libgst$p.so"
  grep -qE "^ *License +LGPL$" <<< "$info" || fail "plugin $p: licence is not LGPL"
  grep -qE "^ *Source module +gst-laser3d$" <<< "$info" || fail "plugin $p: source module is not gst-laser3d"
  grep -qE "^ *Version +$version$" <<< "$info" || fail "plugin $p: version is not $version"
  listed=$(sed -n 's/^  \([a-z0-9]*\): .*/\1/p' <<< "$info" | sort | tr '\n' ' ' | sed 's/ $//')
  [ "$listed" = "${elements[$p]}" ] || fail "plugin $p registers '$listed', expected '${elements[$p]}'"
  for e in ${elements[$p]}; do
    gst-inspect-1.0 "$e" > /dev/null || fail "element $e of $p does not inspect"
  done
  echo "ok: $p ($file): $listed"
  n=$((n + 1))
done
# Every libgst*.so of this build is one of the listed plugins.
while IFS= read -r so; do
  name=$(basename "$so" .so); name=${name#libgst}
  [[ ",$built," == *",$name,"* ]] || fail "$so is not a built plugin of LASER3D_PLUGINS ($built)"
done < <(find "${LASER3D_BUILD_ROOT:?}/gst" "$LASER3D_BUILD_ROOT/ext" -name 'libgst*.so' -type f)
[ "$n" -gt 0 ] || fail "no plugin built"
echo "ok: $n plugins"
