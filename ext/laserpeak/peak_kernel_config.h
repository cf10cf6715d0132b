// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laserpeak kernels: what every kernel source shares (internal to ext/laserpeak). The public
 * API is peak_detect.h; the sources are
 *   peak_estimators.h  the sub-pixel estimators and the per-line scalar refinement (read first)
 *   peak_scan.h        pass 1 (the full-frame scan) and the SIMD window sums of pass 2
 *   peak_detect.cpp    pass 2's drivers (rows, columns, the all-SIMD column path) and detect()
 *   peak_frame.cpp     the frame-level helpers: automatic threshold, gap filling, background
 *                      subtraction, blur, frame sum
 */
#pragma once

#include "peak_detect.h"

#include <laser3d/core/numeric.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

namespace laserpeak::detail {

using laser3d::ColumnRange;
using laser3d::kMadToSigma;
using laser3d::ProfileSample;

using LineScan = PeakDetector::LineScan;

/* x86-64: the vector kernels are compiled twice, for the SSE2 baseline and for AVX2, and the
 * dynamic loader picks the clone the CPU supports (GCC/clang function multi-versioning).
 * AArch64 / ARMv7 NEON: one version for the target's vector unit. The kernels are plain loops
 * over small lane arrays with no dependency between lanes; GCC turns them into vector code
 * (checked with -fopt-info-vec for x86-64, aarch64 and armhf Cortex-A8, see
 * docs/benchmarks.md). */
#if defined(__SANITIZE_ADDRESS__)
#define LASERPEAK_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define LASERPEAK_SANITIZED 1
#endif
#endif
/* Sanitizer builds compile the portable (SSE2 / NEON) version only: the AVX2 clone doubles the
 * slowest compile of the ASan build and is held bit-identical to the reference by the unit tests
 * of the normal build. */
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(LASERPEAK_SANITIZED)
#define LASERPEAK_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define LASERPEAK_VECTOR_CLONES
#endif
/* Kernels inlined into the cloned functions get the clone's instruction set. */
#if defined(__GNUC__) || defined(__clang__)
#define LASERPEAK_INLINE inline __attribute__((always_inline))
#else
#define LASERPEAK_INLINE inline
#endif
constexpr uint16_t kNoIndex = 0xFFFF; /* lines are at most 65535 long: indices <= 65534 */

template <class Pixel>
constexpr uint32_t full_scale() {
  return std::numeric_limits<Pixel>::max();
}

/* The column kernels walk at most this many rows with one set of lane state, so a row index
 * relative to the block start (0..254), a count of rows and the "none" marker (255) all fit
 * the pixel's own lane width: 8-bit frames are processed in 8-bit lanes without widening. */
constexpr int kBlockRows = 255;
/* Windows of at most this half-window take the SIMD window pass (2h + 1 <= kBlockRows). */
constexpr int kMaxVectorHalfWindow = (kBlockRows - 1) / 2;

}  // namespace laserpeak::detail
