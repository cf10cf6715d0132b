#!/usr/bin/env bash
# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# Builds the libFuzzer targets with clang (libFuzzer + AddressSanitizer + UndefinedBehavior-
# Sanitizer, coverage on the element code) in their own build directory and runs each for a
# bounded time. Any crash, leak, sanitizer report or timeout fails (exit status != 0).
#
#   tests/fuzz/run.sh                      CI: a fixed number of inputs per target from seed 1
#                                          (100000 depayloader, 25000 round trip: ~20-30 s
#                                          each here; 200000 caps grammar ~18 s, 100000 bare
#                                          receiver ~20-60 s), the same inputs on every run
#   FUZZ_SECONDS=3600 tests/fuzz/run.sh    longer, time-bounded runs with random seeds;
#                                          FUZZ_JOBS=2 for two workers each
#   FUZZ_TARGETS=rtppolardepay tests/fuzz/run.sh
#
# New inputs found go to build-fuzz/corpus/<target>/ (kept between runs); the committed seeds
# in tests/fuzz/corpus/<target>/ are only read. A crash leaves crash-* in build-fuzz/; replay
# it with: build-fuzz/tests/fuzz/fuzz-<target> build-fuzz/crash-<hash>
set -euo pipefail
cd "$(dirname "$0")/../.."

BUILD=${FUZZ_BUILD_DIR:-build-fuzz}
SECONDS_PER_TARGET=${FUZZ_SECONDS:-}
# inputs per target in the deterministic (CI) mode; FUZZ_RUNS overrides both
runs_for() {
  case $1 in
    rtppolar_roundtrip) echo "${FUZZ_RUNS:-25000}" ;;
    caps_text) echo "${FUZZ_RUNS:-200000}" ;;
    rig_command) echo "${FUZZ_RUNS:-200000}" ;;
    *) echo "${FUZZ_RUNS:-100000}" ;;
  esac
}
JOBS=${FUZZ_JOBS:-1}
TARGETS=${FUZZ_TARGETS:-"rtppolardepay rtppolar_roundtrip caps_text depacketizer rig_command"}

if [ ! -f "$BUILD/build.ninja" ]; then
  CC=clang CXX=clang++ meson setup "$BUILD" \
    -Dfuzzing=true -Dauto_features=disabled -Drtppolar=enabled -Dtests=enabled -Dbenchmarks=false -Dwerror=false \
    -Doptimization=1 -Ddebug=false -Db_sanitize=address,undefined -Db_lundef=false \
    "-Dcpp_args=-fsanitize=fuzzer-no-link -g1 -fno-sanitize=vptr" "-Dc_args=-fsanitize=fuzzer-no-link -g1"
fi
targets=()
for t in $TARGETS; do targets+=("tests/fuzz/fuzz-$t"); done
ninja -C "$BUILD" -j2 "${targets[@]}"

# Fast unwinding: 6x more executions per second than the test suite's full unwinding.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:detect_odr_violation=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizer/lsan.supp:print_suppressions=0"

for t in $TARGETS; do
  corpus="$BUILD/corpus/$t"
  mkdir -p "$corpus"
  if [ -n "$SECONDS_PER_TARGET" ]; then
    bound=(-max_total_time="$SECONDS_PER_TARGET")
    echo ">> fuzz-$t for ${SECONDS_PER_TARGET}s (seeds: tests/fuzz/corpus/$t)"
  else
    bound=(-runs="$(runs_for "$t")" -seed="${FUZZ_SEED:-1}")
    echo ">> fuzz-$t: $(runs_for "$t") inputs from seed ${FUZZ_SEED:-1} (seeds: tests/fuzz/corpus/$t)"
  fi
  parallel=()
  if [ "$JOBS" -gt 1 ]; then parallel=(-jobs="$JOBS" -workers="$JOBS"); fi
  (cd "$BUILD" && "./tests/fuzz/fuzz-$t" "${bound[@]}" -timeout=20 \
      -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 "${parallel[@]}" \
      "corpus/$t" "$OLDPWD/tests/fuzz/corpus/$t")
done
echo ">> fuzzing: no crash, leak or sanitizer report"
