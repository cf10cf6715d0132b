#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# Packages a cross build for a board and checks the package (docs/deploy-arm.md):
#
#   cross/package.sh arm64|armhf        (after cross/run.sh <arch> build)
#
# Writes <build>/package/gst-laser3d-<version>-<arch>.tar.gz (meson install --destdir, unpack
# with `tar -C / -xzf`) and <build>/package/gst-laser3d_<version>_<arch>.deb (dpkg-deb, the same
# tree plus its control file), holding:
#   /usr/lib/<triplet>/gstreamer-1.0/libgst*.so   the plugins, where Debian's GStreamer looks
#   /usr/lib/<triplet>/liblaser3d-*.so.0           the library's layers they link
#   /usr/bin/laser3d-*                              the calibration tools
#   /usr/share/gst-laser3d/pipelines/               the pipeline scripts and calibration files
#   /lib/systemd/system/gst-laser3d-pipe-profiler.service, /etc/default/gst-laser3d-pipe-profiler
#   /usr/share/doc/gst-laser3d/deploy-arm.md
# and checks: every plugin the build made is in the plugin directory and is an ELF object of the
# board's machine; every shared library any installed ELF file needs is in the package or in a
# package of its Depends (looked up in those packages' .debs, not guessed); the installed plugins
# (not the build tree's) load and register every element under qemu-user with the sysroot's
# gst-inspect-1.0; the unit file passes `systemd-analyze verify` against the unpacked tree.
set -euo pipefail
cd "$(dirname "$0")/.."
arch=${1:?usage: cross/package.sh arm64|armhf}
case "$arch" in
  arm64) triplet=aarch64-linux-gnu machine=AArch64 ;;
  armhf) triplet=arm-linux-gnueabihf machine=ARM ;;
  *) echo "cross/package.sh: unknown architecture '$arch'" >&2; exit 2 ;;
esac
build=${CROSS_BUILD_DIR:-build-$arch}
sysroot=$(cross/sysroot.sh "$arch" | tail -n 1)
cache=${LASER3D_SYSROOT_CACHE:-/var/cache/gst-laser3d}
version=$(meson introspect --projectinfo "$build" | python3 -c 'import json,sys; print(json.load(sys.stdin)["version"])')
fail() { echo "FAIL: $*" >&2; exit 1; }

# What the plugins, the library and the tools need on the board, by package (Debian 12 and
# Raspberry Pi OS bookworm names); the check below proves the list covers every DT_NEEDED.
DEPENDS=(libc6 libgcc-s1 libstdc++6 libglib2.0-0 libgstreamer1.0-0 libgstreamer-plugins-base1.0-0
  libopencv-core406 libopencv-imgproc406 libopencv-calib3d406 libopencv-imgcodecs406)
# What the pipeline scripts run: gst-launch-1.0, and the system elements they use (v4l2src,
# rtpbin, udpsink, rtpvrawpay, videoconvert, videoscale, videorate, tee, queue).
RUNTIME=(gstreamer1.0-tools gstreamer1.0-plugins-base gstreamer1.0-plugins-good)

out="$build/package"
root="$out/root"
rm -rf "$out"
mkdir -p "$root"
prefix=$(meson introspect --buildoptions "$build" | python3 -c 'import json,sys; o={x["name"]: x["value"] for x in json.load(sys.stdin)}; print(o["prefix"], o["libdir"])')
[ "$prefix" = "/usr lib/$triplet" ] || fail "$build is configured with prefix/libdir '$prefix', not '/usr lib/$triplet' (cross/run.sh sets them)"
# The runtime files only: the libraries' unversioned development links (liblaser3d-*.so, tag
# "devel") serve only a link against headers, and the headers are not an API (no pkg-config
# file): neither is installed (docs/architecture.md).
meson install -C "$build" --destdir "$PWD/$root" --no-rebuild --tags runtime >/dev/null
dev=$(find "$root" \( -path "$root/usr/include" -o -name '*.pc' -o -name 'liblaser3d*.so' \) -print)
[ -z "$dev" ] || fail "development files in the package: $dev"
# meson installs the scripts with calib/, sdp/ and systemd/ (tag runtime); the unit file and its
# settings go where systemd reads them on the board
share="$root/usr/share/gst-laser3d/pipelines"
[ -x "$share/robot-pipe-profiler.sh" ] && [ -f "$share/calib/pirate-sensor.yaml" ] ||
  fail "meson install --tags runtime did not install the scripts and calib/ into /usr/share/gst-laser3d/pipelines"
mkdir -p "$root/lib/systemd/system" "$root/etc/default" "$root/usr/share/doc/gst-laser3d"
cp pipelines/systemd/gst-laser3d-pipe-profiler.service "$root/lib/systemd/system/"
cp pipelines/systemd/gst-laser3d-pipe-profiler.default "$root/etc/default/gst-laser3d-pipe-profiler"
cp docs/deploy-arm.md "$root/usr/share/doc/gst-laser3d/"

tarball="$out/gst-laser3d-$version-$arch.tar.gz"
tar -C "$root" --owner=0 --group=0 -czf "$tarball" .

mkdir -p "$root/DEBIAN"
printf '/etc/default/gst-laser3d-pipe-profiler\n' > "$root/DEBIAN/conffiles"
depends=$(printf '%s, ' "${DEPENDS[@]}" "${RUNTIME[@]}")
cat > "$root/DEBIAN/control" <<EOF
Package: gst-laser3d
Version: $version
Architecture: $arch
Maintainer: gst-laser3d developers <gst-laser3d@localhost>
Section: video
Priority: optional
Depends: ${depends%, }
Installed-Size: $(du -sk --exclude=DEBIAN "$root" | cut -f1)
Description: GStreamer plugins for laser triangulation and multi-camera 3D sensing
 polarmap, laserpeak, conetriangulate, linetriangulate, rtppolarpay/depay, profileplot,
 pointcloudsink, laserscenesrc and the calibration tools, cross-built for Debian 12 $arch
 boards; the pipe-profiler pipeline as a systemd service (gst-laser3d-pipe-profiler).
EOF
deb="$out/gst-laser3d_${version}_$arch.deb"
dpkg-deb --root-owner-group -Zxz --build "$root" "$deb" >/dev/null
rm -rf "$root/DEBIAN"
echo ">> $tarball"
echo ">> $deb"

# ---- checks ----------------------------------------------------------------------------------
plugindir="usr/lib/$triplet/gstreamer-1.0"
[ "$(dpkg-deb -f "$deb" Architecture)" = "$arch" ] || fail "the .deb is not for $arch"
mapfile -t built < <(find "$build" -path "$build/package" -prune -o -name 'libgst*.so' -type f -printf '%f\n' | sort -u)
[ ${#built[@]} -gt 0 ] || fail "no plugins in $build"
listing=$(dpkg-deb -c "$deb" | sed 's/ -> .*//' | awk '{print $NF}')
for p in "${built[@]}"; do
  grep -qx "./$plugindir/$p" <<< "$listing" || fail "$p is not in /$plugindir of the .deb"
  grep -qx "./$plugindir/$p" < <(tar -tzf "$tarball") || fail "$p is not in /$plugindir of the tarball"
  readelf -h "$root/$plugindir/$p" | grep -q "Machine: *$machine" || fail "$p is not a $machine object"
  if readelf -d "$root/$plugindir/$p" | grep -qE 'R(UN)?PATH'; then fail "$p keeps a build-tree RUNPATH"; fi
done
echo "ok: ${#built[@]} plugins in /$plugindir (${built[*]}), $machine, no RUNPATH"

# Every DT_NEEDED of every installed ELF file: provided by the package itself, or by a file of
# one of the Depends packages (their .debs, as the sysroot downloaded them).
provided=$(for p in "${DEPENDS[@]}"; do
  f=$(ls "$cache/apt-$arch/archives/${p}_"*.deb 2>/dev/null | head -n 1)
  [ -n "$f" ] || fail "$p: no .deb in $cache/apt-$arch/archives (is it in cross/sysroot-packages.txt's closure?)"
  dpkg-deb -c "$f" | sed 's/ -> .*//' | awk '{print $NF}' | sed 's|.*/||'
done; find "$root" -name '*.so*' -printf '%f\n')
needed=0
while IFS= read -r -d '' f; do
  readelf -h "$f" >/dev/null 2>&1 || continue
  for lib in $(readelf -d "$f" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p'); do
    needed=$((needed + 1))
    grep -qxF "$lib" <<< "$provided" || fail "${f#"$root"} needs $lib, which no package of Depends ships"
  done
done < <(find "$root/usr" -type f \( -name '*.so*' -o -path '*/bin/*' \) -print0)
echo "ok: the $needed DT_NEEDED entries of the installed programs and libraries are in the package or its Depends (${DEPENDS[*]})"

# The installed plugins load on the board's GStreamer: the sysroot's gst-inspect-1.0 under qemu,
# plugin path = the unpacked package only, the library from the package (LD_LIBRARY_PATH).
check_root="$out/unpacked"
mkdir -p "$check_root"
tar -C "$check_root" -xzf "$tarball"
elements=0
for p in "${built[@]}"; do
  file="$PWD/$check_root/$plugindir/$p"
  info=$(GST_PLUGIN_PATH_1_0="$PWD/$check_root/$plugindir" GST_REGISTRY_1_0="$PWD/$out/registry.bin" \
         LD_LIBRARY_PATH="$PWD/$check_root/usr/lib/$triplet" \
         cross/qemu-run "$arch" "$sysroot" "$sysroot/usr/bin/gst-inspect-1.0" "$file" 2>&1) ||
    fail "$p does not load from the package: $info"
  grep -q "Filename *$file" <<< "$info" || fail "$p was not loaded from the package"
  n=$(sed -n 's/^  +-- \([0-9]*\) elements\{0,1\}$/\1/p' <<< "$info")
  [ "${n:-0}" -gt 0 ] || fail "$p registers no element: $info"
  elements=$((elements + n))
done
echo "ok: every packaged plugin loads under qemu ($arch) from /$plugindir, $elements elements"

# The unit file, against the unpacked tree (ExecStart must exist there and be executable) plus
# the board's own systemd units (the targets it orders itself against), from the sysroot
if command -v systemd-analyze >/dev/null; then
  verify_root="$out/verify-root"
  cp -a "$check_root" "$verify_root"
  mkdir -p "$verify_root/usr/lib/systemd"
  cp -a "$sysroot/usr/lib/systemd/system" "$verify_root/usr/lib/systemd/"
  # a warning (an unknown key, a bad value) is a failure too: systemd would ignore that line
  report=$(systemd-analyze verify --root="$PWD/$verify_root" \
             /lib/systemd/system/gst-laser3d-pipe-profiler.service 2>&1) && [ -z "$report" ] ||
    fail "systemd-analyze verify gst-laser3d-pipe-profiler.service: $report"
  echo "ok: systemd-analyze verify gst-laser3d-pipe-profiler.service"
else
  echo "(systemd-analyze not installed: the unit file was not verified)"
fi
echo "PASS: $deb"
