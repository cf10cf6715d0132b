#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# gst-laser3d set-up on a fresh Debian 12 machine.
#
#   ./setup.sh demo   install what is missing, build, run the pipe-profiler demo
#   ./setup.sh test   install what is missing, build (-Werror), run the whole test suite
#
#   ./setup.sh arm64  the whole project cross-built for arm64 boards against a Debian 12 sysroot,
#   ./setup.sh armhf  (armhf: Cortex-A8 NEON) its unit, element and x86-golden tests and the
#                     pipe-profiler demo run under qemu-user (cross/run.sh, docs/deploy-arm.md)
#
# Other verbs (used by .ci/run and developers): deps, build, sanitize, leaks, fuzz.
set -euo pipefail
cd "$(dirname "$0")"

BUILD_DIR=${BUILD_DIR:-build}

# Debian 12 packages only; nothing is downloaded at build or test time.
BUILD_PACKAGES=(
  g++ meson ninja-build pkg-config
  libgstreamer1.0-dev libgstreamer-plugins-base1.0-dev
  libopencv-dev libeigen3-dev
  gstreamer1.0-tools gstreamer1.0-plugins-base gstreamer1.0-plugins-good
)
TEST_PACKAGES=(
  libgtest-dev gstreamer1.0-plugins-bad python3
  valgrind     # tests/bench/callgrind_counts.py: the instruction counts of docs/benchmarks.md
  opencv-doc   # its 640x480 checkerboard photographs: the real-image camera calibration test
)
# ./setup.sh arm64|armhf: the cross compiler of that architecture is added; qemu-user-static runs
# the tests (no binfmt_misc needed), qemu-user (dynamic, with TCG plugins) counts instructions
# (cross/count-insns.sh). The sysroot itself comes from Debian's arm64/armhf packages
# (cross/sysroot.sh), not from the host's package database.
CROSS_PACKAGES=(
  meson ninja-build pkg-config ccache python3 qemu-user-static qemu-user
)
CI_PACKAGES=(
  clang libclang-rt-14-dev
)

as_root() {
  if [ "$(id -u)" -eq 0 ]; then "$@"; else sudo "$@"; fi
}

install_packages() {
  local missing=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    echo ">> installing: ${missing[*]}"
    as_root apt-get update -q
    as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
  fi
}

build() {
  if [ ! -f "$BUILD_DIR/build.ninja" ]; then
    meson setup "$BUILD_DIR" -Dwerror=true "$@"
  fi
  ninja -C "$BUILD_DIR"
  # A registry cached by an earlier run (e.g. one that blacklisted a plugin) must not leak in.
  rm -f "$BUILD_DIR/tests/registry.bin"
}

case "${1:-}" in
  deps)
    install_packages "${BUILD_PACKAGES[@]}" "${TEST_PACKAGES[@]}"
    ;;
  build)
    install_packages "${BUILD_PACKAGES[@]}" "${TEST_PACKAGES[@]}"
    build
    ;;
  demo)
    install_packages "${BUILD_PACKAGES[@]}" "${TEST_PACKAGES[@]}"
    build
    meson devenv -C "$BUILD_DIR" --workdir "$PWD" ./pipelines/pipe-profile-demo.sh "${@:2}"
    ;;
  test)
    install_packages "${BUILD_PACKAGES[@]}" "${TEST_PACKAGES[@]}"
    build
    meson test -C "$BUILD_DIR" --print-errorlogs --num-processes 2 "${@:2}"
    ;;
  sanitize)
    # AddressSanitizer + UndefinedBehaviorSanitizer, a second build directory; any report fails.
    install_packages "${BUILD_PACKAGES[@]}" "${TEST_PACKAGES[@]}"
    BUILD_DIR=${SAN_BUILD_DIR:-build-asan}
    # -O1 -g1 and no vptr/null checks: a third of the compile time of -O2 -g on the Eigen-heavy
    # files, still line numbers in every report (a null dereference is still caught, by ASan).
    build -Db_sanitize=address,undefined -Db_lundef=false -Doptimization=1 -Ddebug=false \
      "-Dcpp_args=-g1 -fno-sanitize=vptr,null" "-Dc_args=-g1 -fno-sanitize=null" -Dbenchmarks=false
    export ASAN_OPTIONS="detect_leaks=1:fast_unwind_on_malloc=0:abort_on_error=1:detect_odr_violation=0"
    export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
    # The plugin scanner helper is not built with ASan: scan plugins inside the test process,
    # and load only the GStreamer plugins the tests use (not every third-party plugin on the
    # system, whose own leaks are not ours to report).
    export GST_REGISTRY_FORK=no
    sysdir=$(pkg-config --variable=pluginsdir gstreamer-1.0)
    mkdir -p "$BUILD_DIR/system-plugins"
    for p in coreelements app videoconvertscale videofilter videorate videotestsrc png pnm multifile rtp \
             rtpmanager udp netsim debugutilsbad playback typefindfunctions video4linux2; do
      ln -sf "$sysdir/libgst$p.so" "$BUILD_DIR/system-plugins/"
    done
    export GST_PLUGIN_SYSTEM_PATH_1_0="$PWD/$BUILD_DIR/system-plugins"
    export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizer/lsan.supp:print_suppressions=0"
    # (the pipeline tests preload the sanitizer runtimes into gst-launch-1.0: tests/pipelines)
    meson test -C "$BUILD_DIR" --print-errorlogs --num-processes 2 --timeout-multiplier 4 "${@:2}"
    ;;
  leaks)
    # GStreamer object leaks, reported by the leaks tracer at gst_deinit() (fatal here).
    build
    GST_TRACERS=leaks GST_DEBUG="GST_TRACER:7,*:1" G_DEBUG=fatal-warnings \
      meson test -C "$BUILD_DIR" --print-errorlogs --num-processes 2 --suite elements "${@:2}"
    ;;
  arm64|armhf)
    # The whole project for the robot's ARM boards: sysroot (cached), cross build with -Werror,
    # the unit, element and x86-golden tests and the pipe-profiler demo under qemu-user.
    if [ "$1" = arm64 ]; then compiler=g++-aarch64-linux-gnu; else compiler=g++-arm-linux-gnueabihf; fi
    install_packages "${CROSS_PACKAGES[@]}" "$compiler"
    ./cross/run.sh "$1" "${@:2}"
    ;;
  fuzz)
    install_packages "${BUILD_PACKAGES[@]}" "${TEST_PACKAGES[@]}" "${CI_PACKAGES[@]}"
    ./tests/fuzz/run.sh "${@:2}"
    ;;
  *)
    sed -n '4,15p' "$0"
    exit 2
    ;;
esac
