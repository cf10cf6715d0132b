#!/usr/bin/env bash
# The pipelines suite N times in a row on a busy machine: what a CI runner shared with other work
# sees. A test with a timing race (a sleep instead of an event, a duration that does not scale
# with a slow sanitizer build) fails here long before it fails in CI.
#
# Usage: tests/pipelines/stress.sh [options] [-- meson test arguments]
#   -n N           runs (20)
#   -C DIR         build directory to test (build); with --sanitize: the sanitizer build
#                  (build-asan), tested through `./setup.sh sanitize` (its environment)
#   --sanitize     test the ASan+UBSan build the way .ci/run does
#   --load N       compiler processes kept busy beside the tests (2): N ninja -j1 builds of this
#                  source tree in build-load/<i> (no ccache), cleaned and rebuilt in a loop
#   --keep-going   run all N even after a failure (default: stop at the first)
#   anything after -- goes to meson test (default: --suite pipelines)
#
# Prints one line per run and the summary "PASSED k of N runs ... in S s"; the log of every
# failed run is kept in build-load/stress-logs/. Exit status 0 only when every run passed.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cd "$root"

runs=20
build=""
sanitize=0
load=2
keep_going=0
while [ $# -gt 0 ]; do
  case "$1" in
    -n) runs=$2; shift 2 ;;
    -C) build=$2; shift 2 ;;
    --sanitize) sanitize=1; shift ;;
    --load) load=$2; shift 2 ;;
    --keep-going) keep_going=1; shift ;;
    --) shift; break ;;
    -h | --help) sed -n '2,17p' "$0"; exit 0 ;;
    *) echo "stress.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done
[[ "$runs" =~ ^[1-9][0-9]*$ ]] || { echo "stress.sh: -n needs a positive count" >&2; exit 2; }
[[ "$load" =~ ^[0-9]+$ ]] || { echo "stress.sh: --load needs a count" >&2; exit 2; }
test_args=("$@")
[ ${#test_args[@]} -gt 0 ] || test_args=(--suite pipelines)
if [ -z "$build" ]; then
  if [ $sanitize = 1 ]; then build=build-asan; else build=build; fi
fi
[ -f "$build/build.ninja" ] || { echo "stress.sh: $build is not a configured build directory" >&2; exit 2; }

scratch=$root/build-load
logs=$scratch/stress-logs
mkdir -p "$logs"
load_pids=()
stop_load() {
  # each load loop is its own process group (setsid): stop it and the compiler it runs
  for pid in "${load_pids[@]}"; do kill -TERM -- "-$pid" 2>/dev/null || true; done
  for pid in "${load_pids[@]}"; do wait "$pid" 2>/dev/null || true; done
}
trap stop_load EXIT
trap 'exit 130' INT TERM

for ((i = 1; i <= load; i++)); do
  dir=$scratch/$i
  if [ ! -f "$dir/build.ninja" ]; then
    meson setup "$dir" -Dbenchmarks=false >"$logs/setup-load-$i.log" 2>&1 \
      || { echo "stress.sh: meson setup $dir failed ($logs/setup-load-$i.log)" >&2; exit 1; }
  fi
  setsid bash -c "while :; do ninja -C '$dir' -t clean >/dev/null; CCACHE_DISABLE=1 ninja -C '$dir' -j1 >/dev/null 2>&1; done" &
  load_pids+=($!)
done

if [ $sanitize = 1 ]; then
  run_suite() { SAN_BUILD_DIR=$build ./setup.sh sanitize "${test_args[@]}"; }
else
  run_suite() { meson test -C "$build" --print-errorlogs --num-processes 2 "${test_args[@]}"; }
fi

echo ">> $runs runs of: meson test ${test_args[*]} in $build$([ $sanitize = 1 ] && echo ' (sanitizers)'), $load load builds beside"
start=$(date +%s)
passed=0
failed=0
for ((run = 1; run <= runs; run++)); do
  t0=$(date +%s)
  if run_suite >"$logs/run.log" 2>&1; then
    passed=$((passed + 1))
    echo "run $run: ok ($(($(date +%s) - t0)) s, load $(cut -d' ' -f1 /proc/loadavg))"
  else
    failed=$((failed + 1))
    cp "$logs/run.log" "$logs/failed-run-$run.log"
    [ -f "$build/meson-logs/testlog.txt" ] && cp "$build/meson-logs/testlog.txt" "$logs/failed-run-$run.testlog.txt"
    echo "run $run: FAILED ($(($(date +%s) - t0)) s): $(grep -E '^ *[0-9]+/[0-9]+ .*(FAIL|TIMEOUT)' "$logs/run.log" | sed 's/  */ /g' | tr '\n' ';') log: $logs/failed-run-$run.log"
    [ $keep_going = 1 ] || break
  fi
done
total=$((passed + failed))
echo "PASSED $passed of $total runs ($failed failed) of ${test_args[*]} in $build, $load load builds, in $(($(date +%s) - start)) s"
[ $failed -eq 0 ] && [ $total -eq "$runs" ]
