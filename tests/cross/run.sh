#!/usr/bin/env bash
# Cross-builds the element kernels (plain C++17, no GStreamer/OpenCV) for the ARM boards the
# robots carry and runs their self-tests under qemu-user:
#   aarch64 (Cortex-A53/A72 class, NEON mandatory)
#   armhf with -mcpu=cortex-a8 -mfpu=neon (002's Gumstix Overo class of board)
# and natively, so the portable/NEON code paths are proven to give the same answers as the x86
# ones. Needs: g++-aarch64-linux-gnu g++-arm-linux-gnueabihf qemu-user-static (./setup.sh cross).
set -euo pipefail
cd "$(dirname "$0")/../.."
out=${CROSS_BUILD_DIR:-build-cross}
mkdir -p "$out"

# self-test source : kernel sources : include dirs
SELFTESTS=(
  "tests/cross/polar_kernels_selftest.cpp:ext/polarmap/polar_kernels.cpp:ext/polarmap"
)
if [ -f tests/cross/sweep_kernels_selftest.cpp ]; then
  SELFTESTS+=("tests/cross/sweep_kernels_selftest.cpp:ext/multiviewstereo/sweep_kernels_portable.cpp:ext/multiviewstereo")
fi
if [ -f tests/cross/peak_kernels_selftest.cpp ]; then
  SELFTESTS+=("tests/cross/peak_kernels_selftest.cpp:gst/laserpeak/peak_detect.cpp:gst/laserpeak gst-libs")
fi

TARGETS=(
  "native|g++|-O3|"
  "aarch64|aarch64-linux-gnu-g++|-O3 -static|qemu-aarch64-static"
  "armhf-cortex-a8|arm-linux-gnueabihf-g++|-O3 -static -mcpu=cortex-a8 -mfpu=neon -mfloat-abi=hard -Wno-psabi|qemu-arm-static"
)

status=0
for t in "${TARGETS[@]}"; do
  IFS='|' read -r name cxx flags runner <<< "$t"
  for s in "${SELFTESTS[@]}"; do
    IFS=':' read -r main sources includes <<< "$s"
    exe="$out/$(basename "$main" .cpp)-$name"
    # shellcheck disable=SC2086
    incflags=(); for i in $includes; do incflags+=("-I$i"); done # space-separated list
    $cxx -std=c++17 -Wall -Wextra -Werror $flags "${incflags[@]}" "$main" $sources -o "$exe"
    if ! ${runner:+$runner} "$exe"; then
      echo "FAILED: $exe ($name)"
      status=1
    fi
  done
done
exit $status
