# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# Sourced by the streaming tests (test_robot_host_*.sh, test_host_recording_kill.sh): paths, free
# ports, the sanitizer runtimes, and waiting for an event instead of sleeping.
ROOT=${LASER3D_SOURCE_ROOT:-$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)}
BUILD=${LASER3D_BUILD_ROOT:-$ROOT/build}
work=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# N free UDP ports, each with port+1 and port+11 free too (bound while choosing, then released).
free_ports() {
  python3 - "$1" <<'EOF'
import socket, sys
held, ports = [], []
while len(ports) < int(sys.argv[1]):
    a = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    a.bind(("127.0.0.1", 0))
    p = a.getsockname()[1]
    try:
        b = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); b.bind(("127.0.0.1", p + 1))
        c = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); c.bind(("127.0.0.1", p + 11))
    except OSError:
        held.append(a)
        continue
    held += [a, b, c]
    ports.append(p)
print(" ".join(map(str, ports)))
EOF
}

# Sanitizer build: gst-launch-1.0 and laser3d-launch load our instrumented plugins, so the
# runtimes are preloaded (meson sets LD_PRELOAD for the pipeline tests; this covers a manual run).
if [ -z "${LD_PRELOAD:-}" ] && ldd "$BUILD/gst/rtppolar/libgstrtppolar.so" 2>/dev/null | grep -q libasan; then
  export LD_PRELOAD="$(gcc -print-file-name=libasan.so):$(gcc -print-file-name=libubsan.so)"
  export ASAN_OPTIONS="${ASAN_OPTIONS:-}:detect_leaks=0"
fi

# wait_for FILE PATTERN PID [SECONDS]: until FILE has a line matching PATTERN (an event the
# process prints), failing when PID exits first or after SECONDS (120: the sanitizer build on a
# loaded machine takes seconds to start a pipeline; the bound only stops a hang).
wait_for() {
  local file=$1 pattern=$2 pid=$3 limit=${4:-120} i
  for ((i = 0; i < limit * 20; i++)); do
    grep -q -- "$pattern" "$file" 2>/dev/null && return 0
    kill -0 "$pid" 2>/dev/null || { cat "$file" >&2; fail "process $pid ended before '$pattern'"; }
    sleep 0.05
  done
  cat "$file" >&2
  fail "no '$pattern' in $file within $limit s"
}

# The profiler's plugins, checked against the configured list (meson passes LASER3D_PLUGINS):
# a plugin left out at configure time skips the test (exit 77); one configured but not loadable
# fails it.
need_plugins() {
  local configured=",${LASER3D_PLUGINS:-laserpeak,rtppolar,pointcloud,laserscene,polarmap,triangulate,linescan,profileplot},"
  local p
  for p in "$@"; do
    if [[ "$configured" != *",$p,"* ]]; then
      echo "SKIP: plugin '$p' is not built (-D$p=disabled, or a dependency missing)"
      exit 77
    fi
  done
}
need_elements() {
  local e
  for e in "$@"; do
    gst-inspect-1.0 "$e" >/dev/null 2>&1 || fail "element $e is configured but does not load"
  done
}

# The default pipe radius of laserscenesrc scene=pipe (what the robot script films), from the
# element's own documentation: the test's truth is the scene, not the triangulation.
scene_pipe_radius() {
  # (awk reads to the end: an early exit would kill gst-inspect-1.0 with SIGPIPE)
  gst-inspect-1.0 laserscenesrc | awk '/^  pipe-radius/ {found = 1} found && !done && /Default:/ {print $NF; done = 1}'
}

# The robot -> host profiler's plugins, elements and launcher (skip with 77 when a plugin is not
# built), and the scene's true pipe radius, printed: radius=$(need_streaming_profiler)
need_streaming_profiler() {
  need_plugins laserscene polarmap laserpeak triangulate profileplot pointcloud rtppolar
  command -v laser3d-launch >/dev/null || fail "laser3d-launch is not on PATH (build the tools)"
  need_elements laserscenesrc polarmap laserpeak conetriangulate profileplot pointcloudsink \
    rtppolarpay rtppolardepay
  local r
  r=$(scene_pipe_radius)
  [ -n "$r" ] || fail "no pipe-radius default in gst-inspect-1.0 laserscenesrc"
  echo "$r"
}
