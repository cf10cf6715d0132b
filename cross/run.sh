#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# The whole project for an ARM board, built and tested on this x86-64 machine (./setup.sh arm64,
# ./setup.sh armhf):
#
#   cross/run.sh arm64|armhf [build|test|demo|package|all]     (default all)
#
#   build  the sysroot (cross/sysroot.sh, cached), meson setup with cross/<arch>.ini, ninja:
#          every plugin, tool, test and benchmark, -Werror
#   test   meson test under qemu-user (cross/qemu-run as exe_wrapper): the unit, element and
#          cross (x86 golden results) suites
#   package  cross/package.sh: a tarball and a .deb of the installed tree, and their checks
#   demo   tests/pipelines/test_pipe_profile_demo.sh with gst-launch-1.0 the sysroot's, under
#          qemu: the synthetic pipe through polarmap ! laserpeak ! conetriangulate, the fitted
#          diameter asserted within 0.1 mm of the truth as in the native pipeline test
#
# Env: CROSS_BUILD_DIR (default build-<arch>), LASER3D_SYSROOT_CACHE (cross/sysroot.sh),
#      MESON_TEST_ARGS (extra arguments for meson test, e.g. a test name), CROSS_ALL_TESTS=1
#      (also the suite slow-under-qemu: the rig's calibration and plane-sweep accuracy tests, minutes
#      each under qemu; x86_golden checks the same kernels and the rig chain in seconds).
# Needs (./setup.sh <arch> installs them): g++-aarch64-linux-gnu / g++-arm-linux-gnueabihf,
# qemu-user-static, meson, ninja, pkg-config, python3.
set -euo pipefail
cd "$(dirname "$0")/.."
arch=${1:?usage: cross/run.sh arm64|armhf [build|test|demo|package|all]}
what=${2:-all}
case "$arch" in
  arm64) triplet=aarch64-linux-gnu ;;
  armhf) triplet=arm-linux-gnueabihf ;;
  *) echo "cross/run.sh: unknown architecture '$arch' (arm64 or armhf)" >&2; exit 2 ;;
esac
build=${CROSS_BUILD_DIR:-build-$arch}
t0=$(date +%s)
step() { echo ">> $arch: $* ($(( $(date +%s) - t0 )) s)"; }

step "sysroot"
sysroot=$(cross/sysroot.sh "$arch" | tail -n 1)

# The paths the cross file needs, as meson constants (a first cross file).
mkdir -p "$build"
paths="$build/cross-paths.ini"
new_paths=$(printf "[constants]\nsysroot = '%s'\ncross_dir = '%s'\n" "$sysroot" "$PWD/cross")
# installed as on the board: /usr, Debian's multiarch libdir (the plugins in
# /usr/lib/<triplet>/gstreamer-1.0, where the distribution's GStreamer looks)
setup=(meson setup "$build" --cross-file "$paths" --cross-file "cross/$arch.ini" -Dwerror=true
       --prefix=/usr --libdir="lib/$triplet")
if [ ! -f "$build/build.ninja" ]; then
  step "meson setup $build"
  echo "$new_paths" > "$paths"
  "${setup[@]}"
elif [ "$(cat "$paths")" != "$new_paths" ]; then
  step "meson setup --wipe $build (the sysroot or the source moved)"
  echo "$new_paths" > "$paths"
  "${setup[@]}" --wipe
fi
step "ninja -C $build (every plugin, tool, test and benchmark)"
ninja -C "$build" -j "${NINJA_JOBS:-2}"
# a registry cached by an earlier run must not leak in
rm -f "$build"/tests/registry*.bin

if [ "$what" = test ] || [ "$what" = all ]; then
  step "meson test under qemu-user: unit, elements, cross"
  # qemu-user runs these 3-10x slower than the host (TCG): longer timeouts
  # shellcheck disable=SC2086
  skip_slow=(--no-suite slow-under-qemu)
  [ "${CROSS_ALL_TESTS:-0}" = 1 ] && skip_slow=()
  meson test -C "$build" --print-errorlogs --num-processes 2 --timeout-multiplier 4 \
    --suite unit --suite elements --suite cross "${skip_slow[@]}" ${MESON_TEST_ARGS:-}
fi

if [ "$what" = demo ] || [ "$what" = all ]; then
  step "pipe-profiler demo through the sysroot's gst-launch-1.0 under qemu"
  shims="$build/qemu-shims"
  mkdir -p "$shims"
  for tool in gst-launch-1.0 gst-inspect-1.0; do
    printf '#!/bin/sh\nexec "%s" %s "%s" "%s" "$@"\n' "$PWD/cross/qemu-run" "$arch" "$sysroot" \
      "$sysroot/usr/bin/$tool" > "$shims/$tool"
    chmod +x "$shims/$tool"
  done
  # our uninstalled plugins (the cross build's), a private registry, the shims first on PATH
  plugin_path=$(meson devenv -C "$build" --dump 2>/dev/null | sed -n 's/^GST_PLUGIN_PATH_1_0="\(.*\)"$/\1/p')
  [ -n "$plugin_path" ] || { echo "cross/run.sh: no GST_PLUGIN_PATH_1_0 from meson devenv" >&2; exit 1; }
  PATH="$PWD/$shims:$PATH" GST_PLUGIN_PATH_1_0="$plugin_path" \
    GST_REGISTRY_1_0="$PWD/$build/tests/registry-demo.bin" LASER3D_SOURCE_ROOT="$PWD" \
    bash tests/pipelines/test_pipe_profile_demo.sh
fi
if [ "$what" = package ] || [ "$what" = all ]; then
  step "package (tarball, .deb) and its checks"
  cross/package.sh "$arch"
fi
step "done"
