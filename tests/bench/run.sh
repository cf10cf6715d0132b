#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# Runs every benchmark of docs/benchmarks.md: the wall-time programs (each prints our figure
# beside its baseline, measured in the same process, as a ratio) and, with --callgrind, the
# instruction counts per frame (repeatable on a noisy machine).
#
#   tests/bench/run.sh [--callgrind] [BUILD_DIR]     (default build dir: build)
#
# Build first (./setup.sh build). Needs valgrind for --callgrind.
set -euo pipefail
cd "$(dirname "$0")/../.."
callgrind=0
if [ "${1:-}" = "--callgrind" ]; then callgrind=1; shift; fi
build=${1:-build}
bench=$build/tests/bench
[ -d "$bench" ] || { echo "no $bench: build first (./setup.sh build)" >&2; exit 1; }
export LASER3D_SOURCE_ROOT=$PWD
run() { echo; echo "==== $*"; meson devenv -C "$build" --workdir "$PWD" "$@"; }

# Instructions counted between the program's toggle function's entry and exit, per frame.
per_frame() {  # per_frame FRAMES TOGGLE PROGRAM ARGS...
  local frames=$1 toggle=$2
  shift 2
  meson devenv -C "$build" --workdir "$PWD" valgrind --tool=callgrind --callgrind-out-file=/dev/null \
    --collect-atstart=no --toggle-collect="$toggle" "$@" 2>&1 |
    awk -v n="$frames" '/Collected/ {printf "%.0f instructions/frame\n", $4 / n}'
}

for b in polarmap laserpeak pipeline linescan rtppolar scene recording multiviewstereo; do
  [ -x "$bench/bench-$b" ] || { echo "(bench-$b not built: its plugins are disabled)"; continue; }
  case $b in
    laserpeak) run "$bench/bench-laserpeak"; run "$bench/bench-laserpeak" --accuracy ;;
    pipeline) run "$bench/bench-pipeline" --frames 300 ;;
    rtppolar) run "$bench/bench-rtppolar" 3000 600 ;;
    scene) run "$bench/bench-scene" 40 ;;
    recording) run "$bench/bench-recording" --minutes 3 --dir "$PWD/$build" ;; # a real disk, not tmpfs
    multiviewstereo) run "$bench/bench-multiviewstereo" --repeat 9 ;;
    *) run "$bench/bench-$b" ;;
  esac
done

[ "$callgrind" = 1 ] || exit 0
echo; echo "==== callgrind instructions per frame"
if [ -x "$bench/bench-polarmap" ]; then
  for v in polarmap-bilinear-gray8 polarmap-bilinear-yuy2 polarmap-nearest-gray8 cv-remap-linear \
           cv-remap-nearest 002-two-nearest; do
    printf 'polarmap %-28s ' "$v"; per_frame 10 polarmap_bench_frames "$bench/bench-polarmap" --variant "$v" --frames 10
  done
fi
if [ -x "$bench/bench-laserpeak" ]; then
  for v in read-rows horus-rows wc-rows read-polar horus-polar wc-polar; do
    printf 'laserpeak %-12s ' "$v"; per_frame 10 laserpeak_bench_frames "$bench/bench-laserpeak" --variant "$v" --frames 10
  done
fi
if [ -x "$bench/bench-pipeline" ]; then
  for v in polarmap laserpeak triangulate ours baseline; do
    printf 'pipeline %-12s ' "$v"; per_frame 50 measured_run "$bench/bench-pipeline" --only "$v" --frames 50
  done
fi
if [ -x "$bench/bench-multiviewstereo" ]; then
  printf 'multiviewstereo 5 views 640x480  '
  per_frame 3 multiviewstereo_frames "$bench/bench-multiviewstereo" --repeat 3 --speed-only --no-sgbm
  printf 'StereoSGBM one pair 640x480      '
  per_frame 3 sgbm_frames "$bench/bench-multiviewstereo" --repeat 3 --speed-only --no-ours
fi
if [ -x "$bench/bench-linescan" ]; then
  for size in 480x360 640x480; do
    for v in 000-opencv chain-plane chain-poly; do
      printf 'linescan %s %-12s ' "$size" "$v"
      per_frame 20 linescan_bench_frames "$bench/bench-linescan" --variant "$v" --size "$size" --frames 20
    done
  done
fi
