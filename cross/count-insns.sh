#!/usr/bin/env bash
# Instructions per frame of the pipe and line chains on an ARM build, counted by a qemu TCG
# plugin (cross/qemu-insn-count.c) while the benchmark programs run under qemu-user:
#
#   cross/count-insns.sh arm64|armhf      (after cross/run.sh <arch> build; docs/benchmarks.md)
#   cross/count-insns.sh x86_64           the same programs of the native build (./build) counted
#                                         by valgrind's callgrind, the project's x86 counter
#
# Each variant runs twice, with F1 and F2 frames; (count(F2) - count(F1)) / (F2 - F1) is the
# steady-state cost of one frame, start-up (plugin loading, the 16 rendered scene frames, caps
# negotiation, LUT building) cancelled out. The plugin is built against qemu-plugin.h from
# Debian's qemu source package (fetched once with a private deb-src apt state under the sysroot
# cache; the header of the qemu-user that runs it). Env: F1, F2 (default 10, 40).
set -euo pipefail
cd "$(dirname "$0")/.."
arch=${1:?usage: cross/count-insns.sh arm64|armhf}
case "$arch" in
  arm64) qemu=qemu-aarch64 ;;
  armhf) qemu=qemu-arm ;;
  x86_64) qemu="" ;;
  *) echo "cross/count-insns.sh: unknown architecture '$arch'" >&2; exit 2 ;;
esac
F1=${F1:-10} F2=${F2:-40}
if [ "$arch" = x86_64 ]; then
  build=${BUILD_DIR:-build}
  plugin_path=$(meson devenv -C "$build" --dump 2>/dev/null | sed -n 's/^GST_PLUGIN_PATH_1_0="\(.*\)"$/\1/p')
  export GST_PLUGIN_PATH_1_0="$plugin_path" GST_REGISTRY_1_0="$PWD/$build/tests/registry-count.bin"
  export LASER3D_SOURCE_ROOT="$PWD" GST_DEBUG='*:1'
  count() {
    valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 >/dev/null |
      sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
  }
  runner="valgrind --tool=callgrind"
  "$build/tests/bench/bench-pipeline" --only polarmap --frames 1 >/dev/null 2>&1 # the registry
else
build=${CROSS_BUILD_DIR:-build-$arch}
cache=${LASER3D_SYSROOT_CACHE:-/var/cache/gst-laser3d}
sysroot=$(cross/sysroot.sh "$arch" | tail -n 1)
command -v "$qemu" >/dev/null || { echo "cross/count-insns.sh: $qemu missing (apt-get install qemu-user)" >&2; exit 1; }

# qemu-plugin.h of the installed qemu-user's source package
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
  APT=(apt-get -q -o "Dir::Etc::SourceList=/nonexistent" -o "Dir::Etc::SourceParts=$src/sources.list.d"
       -o "Dir::State::Lists=$src/lists" -o "Dir::State::status=$src/status"
       -o "Dir::Cache::archives=$src/archives" -o "Dir::Cache::pkgcache=" -o "Dir::Cache::srcpkgcache="
       -o "APT::Sandbox::User=root")
  "${APT[@]}" update >&2
  (cd "$src" && "${APT[@]}" source --download-only "qemu=$version" >&2)
  orig=$(ls "$src"/qemu_*.orig.tar.xz | tail -n 1)
  tar -xJf "$orig" -C "$src" --wildcards '*/include/qemu/qemu-plugin.h'
  cp "$(ls "$src"/qemu-*/include/qemu/qemu-plugin.h | tail -n 1)" "$header"
fi
plugin="$build/libqemu-insn-count.so"
if [ ! -f "$plugin" ] || [ cross/qemu-insn-count.c -nt "$plugin" ]; then
  mkdir -p "$build/qemu-plugin-include"
  cp "$header" "$build/qemu-plugin-include/qemu-plugin.h"
  cc -O2 -shared -fPIC -Wall -Wextra -Werror -I "$build/qemu-plugin-include" \
    -o "$plugin" cross/qemu-insn-count.c
fi

plugin_path=$(meson devenv -C "$build" --dump 2>/dev/null | sed -n 's/^GST_PLUGIN_PATH_1_0="\(.*\)"$/\1/p')
export GST_PLUGIN_PATH_1_0="$plugin_path" GST_REGISTRY_1_0="$PWD/$build/tests/registry-count.bin"
export LASER3D_SOURCE_ROOT="$PWD" LASER3D_QEMU="$qemu" GST_DEBUG='*:1'
count() { # program args... -> instructions
  local out="$build/insns.$$"
  LASER3D_QEMU_ARGS="-plugin $PWD/$plugin,out=$PWD/$out" cross/qemu-run "$arch" "$sysroot" "$@" >/dev/null 2>&1 ||
    { echo "cross/count-insns.sh: $* failed under qemu" >&2; exit 1; }
  awk '{print $2}' "$out"
  rm -f "$out"
}
runner="$qemu TCG plugin"
# a first run fills the registry (scanning the sysroot's plugins under qemu is not a frame)
cross/qemu-run "$arch" "$sysroot" "$build/tests/bench/bench-pipeline" --only polarmap --frames 1 >/dev/null 2>&1
fi
per_frame() { # label program args-before-frames...
  local label=$1; shift
  local a b
  a=$(count "$@" "$F1")
  b=$(count "$@" "$F2")
  printf '%-52s %12d\n' "$label" $(( (b - a) / (F2 - F1) ))
}
echo "instructions per frame on $arch ($runner, ($F2 - $F1)-frame difference)"
for v in polarmap laserpeak triangulate ours baseline; do
  per_frame "pipe chain --only $v (640x480 YUY2)" "$build/tests/bench/bench-pipeline" --only "$v" --frames
done
for v in chain-plane chain-poly laserpeak linetriangulate 000-gray; do
  per_frame "line chain --variant $v (640x480)" "$build/tests/bench/bench-linescan" --variant "$v" --size 640x480 --frames
done
