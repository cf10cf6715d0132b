#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# Instructions per frame of the pipe and line chains, and the board time estimates they give,
# printed as the two tables of docs/benchmarks.md "The chains on the boards", ready to paste:
#
#   cross/count-insns.sh [x86_64] [arm64] [armhf]      (default: all three, in that order)
#   cross/count-insns.sh --saved [x86_64] [arm64] [armhf]
#                      the tables from the counts an earlier run saved (<build>/insns-per-frame.txt),
#                      nothing counted: e.g. after counting the architectures one at a time
#
#   x86_64  the native build (./build, BUILD_DIR) counted by valgrind's callgrind, the project's
#           x86 counter
#   arm64, armhf  the cross builds (build-<arch>, CROSS_BUILD_DIR; after cross/run.sh <arch> build)
#           counted by a qemu TCG plugin (cross/qemu-insn-count.c) under qemu-user, -cpu
#           cortex-a53 / cortex-a8 as cross/qemu-run sets them
#
# Each variant runs twice, with F1 and F2 frames; (count(F2) - count(F1)) / (F2 - F1) is the
# steady-state cost of one frame, start-up (plugin loading, the 16 rendered scene frames, caps
# negotiation, LUT building) cancelled out. Progress and each architecture's counts go to stderr
# as they come; stdout is the two markdown tables (an architecture not counted in this run is
# "-"). The estimates use the IPC assumptions written in docs/benchmarks.md (IPC_* below): the
# Cortex-A8 from the armhf counts, the Cortex-A53 and A72 from the arm64 counts. The qemu plugin
# is built against qemu-plugin.h from Debian's qemu source package (fetched once with a private
# deb-src apt state under the sysroot cache; the header of the qemu-user that runs it).
# Env: F1, F2 (default 10, 40), BUILD_DIR, CROSS_BUILD_DIR, LASER3D_SYSROOT_CACHE.
set -euo pipefail
cd "$(dirname "$0")/.."
F1=${F1:-10} F2=${F2:-40}
saved=0
if [ "${1:-}" = --saved ]; then saved=1; shift; fi
archs=("$@")
[ ${#archs[@]} -gt 0 ] || archs=(x86_64 arm64 armhf)
for arch in "${archs[@]}"; do
  case "$arch" in
    x86_64|arm64|armhf) ;;
    *) echo "cross/count-insns.sh: unknown architecture '$arch' (x86_64, arm64, armhf)" >&2; exit 2 ;;
  esac
done

# The variants, in the order of the table: key program args-before-frames...
variants=(
  "pipe.polarmap bench-pipeline --only polarmap"
  "pipe.laserpeak bench-pipeline --only laserpeak"
  "pipe.triangulate bench-pipeline --only triangulate"
  "pipe.ours bench-pipeline --only ours"
  "pipe.baseline bench-pipeline --only baseline"
  "line.chain-plane bench-linescan --variant chain-plane --size 640x480"
  "line.chain-poly bench-linescan --variant chain-poly --size 640x480"
  "line.laserpeak bench-linescan --variant laserpeak --size 640x480"
  "line.linetriangulate bench-linescan --variant linetriangulate --size 640x480"
  "line.000-gray bench-linescan --variant 000-gray --size 640x480"
)

# qemu-plugin.h of the installed qemu-user's source package -> $1 (the cross build directory)
qemu_plugin() {
  local build=$1 cache=${LASER3D_SYSROOT_CACHE:-/var/cache/gst-laser3d}
  local version src header
  version=$(dpkg-query -W -f='${source:Version}' qemu-user)
  src="$cache/qemu-src"
  header="$src/qemu-plugin-$version.h"
  if [ ! -f "$header" ]; then
    mkdir -p "$src/lists/partial" "$src/archives/partial"
    : > "$src/status"
    # the host's own Debian sources (/etc/apt/sources.list*), as deb-src
    rm -rf "$src/sources.list.d" && mkdir -p "$src/sources.list.d"
    for f in /etc/apt/sources.list.d/*.sources; do
      if [ -e "$f" ]; then sed 's/^Types:.*/Types: deb-src/' "$f" > "$src/sources.list.d/$(basename "$f")"; fi
    done
    for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list; do
      if [ -e "$f" ]; then sed -n 's/^deb /deb-src /p' "$f" > "$src/sources.list.d/$(basename "$f").list"; fi
    done
    local APT=(apt-get -q -o "Dir::Etc::SourceList=/nonexistent" -o "Dir::Etc::SourceParts=$src/sources.list.d"
         -o "Dir::State::Lists=$src/lists" -o "Dir::State::status=$src/status"
         -o "Dir::Cache::archives=$src/archives" -o "Dir::Cache::pkgcache=" -o "Dir::Cache::srcpkgcache="
         -o "APT::Sandbox::User=root")
    "${APT[@]}" update >&2
    (cd "$src" && "${APT[@]}" source --download-only "qemu=$version" >&2)
    local orig
    orig=$(ls "$src"/qemu_*.orig.tar.xz | tail -n 1)
    tar -xJf "$orig" -C "$src" --wildcards '*/include/qemu/qemu-plugin.h'
    cp "$(ls "$src"/qemu-*/include/qemu/qemu-plugin.h | tail -n 1)" "$header"
  fi
  local plugin="$build/libqemu-insn-count.so"
  if [ ! -f "$plugin" ] || [ cross/qemu-insn-count.c -nt "$plugin" ]; then
    mkdir -p "$build/qemu-plugin-include"
    cp "$header" "$build/qemu-plugin-include/qemu-plugin.h"
    cc -O2 -shared -fPIC -Wall -Wextra -Werror -I "$build/qemu-plugin-include" \
      -o "$plugin" cross/qemu-insn-count.c
  fi
}

# Counts every variant on one architecture: prints "key instructions-per-frame" lines.
count_arch() (
  arch=$1
  if [ "$arch" = x86_64 ]; then
    build=${BUILD_DIR:-build}
    command -v valgrind >/dev/null || { echo "cross/count-insns.sh: valgrind missing (apt-get install valgrind)" >&2; exit 1; }
    [ -x "$build/tests/bench/bench-pipeline" ] || { echo "cross/count-insns.sh: no $build/tests/bench/bench-pipeline (./setup.sh build)" >&2; exit 1; }
    run() { "$@"; }
    count() { # program args... -> instructions
      valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 >/dev/null |
        sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
    }
  else
    build=${CROSS_BUILD_DIR:-build-$arch}
    if [ "$arch" = arm64 ]; then qemu="qemu-aarch64"; else qemu="qemu-arm"; fi
    [ -x "$build/tests/bench/bench-pipeline" ] || { echo "cross/count-insns.sh: no $build/tests/bench/bench-pipeline (cross/run.sh $arch build)" >&2; exit 1; }
    command -v "$qemu" >/dev/null || { echo "cross/count-insns.sh: $qemu missing (apt-get install qemu-user)" >&2; exit 1; }
    sysroot=$(cross/sysroot.sh "$arch" | tail -n 1)
    qemu_plugin "$build"
    export LASER3D_QEMU="$qemu"
    run() { cross/qemu-run "$arch" "$sysroot" "$@"; }
    count() { # program args... -> instructions
      local out="$build/insns.$$"
      LASER3D_QEMU_ARGS="-plugin $PWD/$build/libqemu-insn-count.so,out=$PWD/$out" run "$@" >/dev/null 2>&1 ||
        { echo "cross/count-insns.sh: $* failed under $qemu" >&2; exit 1; }
      awk '{print $2}' "$out"
      rm -f "$out"
    }
  fi
  plugin_path=$(meson devenv -C "$build" --dump 2>/dev/null | sed -n 's/^GST_PLUGIN_PATH_1_0="\(.*\)"$/\1/p')
  [ -n "$plugin_path" ] || { echo "cross/count-insns.sh: no GST_PLUGIN_PATH_1_0 from meson devenv -C $build" >&2; exit 1; }
  export GST_PLUGIN_PATH_1_0="$plugin_path" GST_REGISTRY_1_0="$PWD/$build/tests/registry-count.bin"
  export LASER3D_SOURCE_ROOT="$PWD" GST_DEBUG='*:1'
  # a first run fills the registry (scanning the plugins is not a frame)
  rm -f "$GST_REGISTRY_1_0"
  run "$build/tests/bench/bench-pipeline" --only polarmap --frames 1 >/dev/null 2>&1
  for v in "${variants[@]}"; do
    read -r key program args <<< "$v"
    # shellcheck disable=SC2086
    a=$(count "$build/tests/bench/$program" $args --frames "$F1")
    # shellcheck disable=SC2086
    b=$(count "$build/tests/bench/$program" $args --frames "$F2")
    if [ -z "$a" ] || [ -z "$b" ]; then echo "cross/count-insns.sh: no count for $key on $arch" >&2; exit 1; fi
    echo "$key $(( (b - a) / (F2 - F1) ))"
    echo "   $arch $key $(( (b - a) / (F2 - F1) ))" >&2
  done
)

results=$(mktemp -d)
trap 'rm -rf "$results"' EXIT
saved_file() { # arch -> where its counts are kept
  if [ "$1" = x86_64 ]; then echo "${BUILD_DIR:-build}/insns-per-frame.txt"; else echo "${CROSS_BUILD_DIR:-build-$1}/insns-per-frame.txt"; fi
}
for arch in "${archs[@]}"; do
  file=$(saved_file "$arch")
  if [ "$saved" = 1 ]; then
    [ -f "$file" ] || { echo "cross/count-insns.sh: no saved counts $file (count $arch first)" >&2; exit 1; }
    echo ">> $arch: the counts saved in $file ($(head -n 1 "$file"))" >&2
    tail -n +2 "$file" > "$results/$arch"
    continue
  fi
  t0=$(date +%s)
  echo ">> counting $arch (F1=$F1, F2=$F2 frames)" >&2
  count_arch "$arch" > "$results/$arch"
  { echo "# $(git rev-parse --short HEAD 2>/dev/null || echo '?') $(date -u +%FT%TZ) F1=$F1 F2=$F2"; cat "$results/$arch"; } > "$file"
  echo ">> $arch: $(( $(date +%s) - t0 )) s (saved in $file)" >&2
done
F1=$(sed -n 's/.* F1=\([0-9]*\).*/\1/p' "$(saved_file "${archs[0]}")" 2>/dev/null || echo "$F1")
F2=$(sed -n 's/.* F2=\([0-9]*\).*/\1/p' "$(saved_file "${archs[0]}")" 2>/dev/null || echo "$F2")

# The tables of docs/benchmarks.md, from the counts of this run.
python3 - "$results" "$F1" "$F2" <<'PY'
import os, sys

results, f1, f2 = sys.argv[1], sys.argv[2], sys.argv[3]
counts = {}
for arch in ("x86_64", "arm64", "armhf"):
    path = os.path.join(results, arch)
    if os.path.exists(path):
        counts[arch] = {k: int(v) for k, v in (line.split() for line in open(path) if line.strip())}

# IPC assumptions (docs/benchmarks.md, "Assumed IPC"): the Cortex-A8 runs the integer/NEON
# stages (polarmap, laserpeak) at 0.5 and the double-precision stages (conetriangulate, the pipe
# fit, linetriangulate) at 0.3; the A53 and A72 run everything at 0.8 and 1.5.
A8_HZ, A8_IPC_INT, A8_IPC_DOUBLE = 720e6, 0.5, 0.3
A53_HZ, A53_IPC = 1.2e9, 0.8
A72_HZ, A72_IPC = 1.5e9, 1.5
PIPE_GOAL_MS, LINE_GOAL_MS = 10.0, 2.0

def n(arch, key):
    c = counts.get(arch)
    return None if c is None else c[key]

def fmt(v, bold=False):
    if v is None:
        return "-"
    s = f"{v:,}".replace(",", " ")
    return f"**{s}**" if bold else s

rows = [
    ("polarmap (bilinear, fused undistortion + unwrap)", "pipe.polarmap", False),
    ("+ laserpeak", "pipe.laserpeak", False),
    ("+ conetriangulate `fit=false` (pipe chain, fit off)", "pipe.triangulate", False),
    ("+ pipe fit (pipe chain, fit on)", "pipe.ours", True),
    ("002's chain with OpenCV calls (baseline)", "pipe.baseline", False),
    ("line chain: laserpeak ! linetriangulate (plane)", "line.chain-plane", True),
    ("line chain, polynomial model", "line.chain-poly", False),
    ("laserpeak alone (line chain)", "line.laserpeak", False),
    ("linetriangulate alone", "line.linetriangulate", False),
    ("000's method with OpenCV calls (gray)", "line.000-gray", False),
]
print(f"Instructions per frame (({f2} - {f1})-frame difference; cumulative stages of the pipe chain,")
print("640x480 YUY2, 720 angles x 256 radii; line chain 640x480 GRAY8, 640 samples):")
print()
print("| variant | x86-64 (callgrind) | arm64 (qemu) | armhf Cortex-A8 (qemu) |")
print("|---|---|---|---|")
for label, key, bold in rows:
    print(f"| {label} | " + " | ".join(fmt(n(a, key), bold) for a in ("x86_64", "arm64", "armhf")) + " |")

def ms(insns, ipc, hz):
    return insns / (ipc * hz) * 1e3

def a8_split(integer, double):
    """Cortex-A8 time of an integer/NEON part and a double-precision part (ms)."""
    return ms(integer, A8_IPC_INT, A8_HZ), ms(double, A8_IPC_DOUBLE, A8_HZ)

def goal(total, limit):
    if total <= limit:
        return f"< {limit:g} ms on the A8: **met** ({total / limit * 100:.0f} % of it)"
    return f"< {limit:g} ms on the A8: **not met** (by {(total / limit - 1) * 100:.0f} %)"

def a53_a72(key):
    v = n("arm64", key)
    if v is None:
        return "-", "-"
    return f"{ms(v, A53_IPC, A53_HZ):.1f} ms", f"{ms(v, A72_IPC, A72_HZ):.1f} ms"

def a53_a72_fine(key):
    v = n("arm64", key)
    if v is None:
        return "-", "-"
    return f"{ms(v, A53_IPC, A53_HZ):.2f} ms", f"{ms(v, A72_IPC, A72_HZ):.2f} ms"

time_rows = []
hf = counts.get("armhf")
if hf:
    det = hf["pipe.laserpeak"]
    d, t = a8_split(det, hf["pipe.ours"] - det)
    pipe_on = (f"**{d + t:.1f} ms** ({d:.1f} detection + {t:.1f} triangulation and fit)", goal(d + t, PIPE_GOAL_MS))
    d, t = a8_split(det, hf["pipe.triangulate"] - det)
    pipe_off = (f"{d + t:.1f} ms ({d:.1f} detection + {t:.1f} triangulation)", "")
    peak = hf["line.laserpeak"]
    p, t = a8_split(peak, hf["line.chain-plane"] - peak)
    line = (f"**{p + t:.2f} ms** ({p:.2f} laserpeak + {t:.2f} linetriangulate)", goal(p + t, LINE_GOAL_MS))
    base = (f"{ms(hf['pipe.baseline'], A8_IPC_INT, A8_HZ):.1f} ms (002 measured < 50 ms for its own)", "")
else:
    pipe_on = pipe_off = line = base = ("-", "")
print()
print("| variant | Cortex-A8 720 MHz (armhf) | Cortex-A53 1.2 GHz, Pi 3 (arm64) | Cortex-A72 1.5 GHz, Pi 4 (arm64) | goal |")
print("|---|---|---|---|---|")
for label, (a8, g), key, fine in (
    ("pipe chain, fit on", pipe_on, "pipe.ours", False),
    ("pipe chain, fit off", pipe_off, "pipe.triangulate", False),
    ("line chain (plane)", line, "line.chain-plane", True),
    ("002's chain with OpenCV calls", base, "pipe.baseline", False),
):
    a53, a72 = a53_a72_fine(key) if fine else a53_a72(key)
    print(f"| {label} | {a8} | {a53} | {a72} | {g} |")
PY
