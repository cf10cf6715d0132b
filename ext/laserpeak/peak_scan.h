// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laserpeak kernels, internal: pass 1, the full-frame scan that finds every line's maximum and
 * counts (columns in strips of lanes, rows by vector reductions), and the SIMD window sums of
 * pass 2 (peak_detect.h describes both passes; peak_kernel_config.h lists the sources).
 */
#pragma once

#include "peak_kernel_config.h"

namespace laserpeak::detail {

/* ---------------------------------------------------------------------------------------------
 * Pass 1, vectorised, columns. The frame is walked in strips of kLanes adjacent columns, every
 * column's running state (maximum, its row, above-threshold count, ...) in one lane of small
 * local arrays that stay in vector registers while the strip's rows stream past; 255-row blocks
 * keep indices and counts in the pixel width, and each block is merged into the line's totals.
 * ------------------------------------------------------------------------------------------- */
template <class Pixel, int kLanes, bool kRanges, bool kFirstLast, bool kMoments>
LASERPEAK_VECTOR_CLONES void scan_column_strip(const Pixel *__restrict top, const size_t stride,
                                               const int height, const Pixel level,
                                               const uint16_t *__restrict range_first,
                                               const uint16_t *__restrict range_last,
                                               LineScan *__restrict out) {
  using Index = Pixel; /* block-relative row, 0..254; kNone = 255 (65535) */
  using Cum = std::conditional_t<sizeof(Pixel) == 1, uint16_t, uint32_t>;
  constexpr Index kNone = std::numeric_limits<Index>::max();
  /* The line totals, also lane arrays so that merging a block is vector code too. Lines are at
   * most 65535 long: rows, counts and kNoIndex fit 16 bits. */
  Pixel line_max[kLanes] = {};
  uint16_t line_argmax[kLanes] = {}, line_above[kLanes] = {}, line_first[kLanes],
      line_last[kLanes];
  uint64_t line_m0[kLanes] = {}, line_m1[kLanes] = {};
  for (int k = 0; k < kLanes; ++k) line_first[k] = line_last[k] = kNoIndex;
  for (int b0 = 0; b0 < height; b0 += kBlockRows) {
    const int rows = std::min(kBlockRows, height - b0);
    Pixel block_max[kLanes] = {};
    Index block_argmax[kLanes] = {}, block_not_above[kLanes] = {}, block_first[kLanes],
        block_last1[kLanes] = {}, lo[kLanes], hi[kLanes];
    Cum cum[kLanes] = {};     /* running sum of (g - T)+ down the block */
    uint32_t tot[kLanes] = {}; /* sum of the running sums: sum_i (rows - i) (g_i - T)+ */
    for (int k = 0; k < kLanes; ++k) block_first[k] = kNone;
    if constexpr (kRanges) {
      for (int k = 0; k < kLanes; ++k) {
        const int first = range_first[k], last = range_last[k]; /* empty: 65535, 0 */
        const int a = std::max(first - b0, 0), b = std::min(last - b0, rows - 1);
        const bool empty = first > last || a > b;
        lo[k] = empty ? kNone : Index(a);
        hi[k] = empty ? Index(0) : Index(b);
      }
    }
    /* The row pointer and the lane index advance with the row (recomputing them from r costs
     * GCC a widening chain per row). */
    const Pixel *__restrict row = top + size_t(b0) * stride;
    Index index = 0;
    for (int r = 0; r < rows; ++r, row += stride, ++index) {
      for (int k = 0; k < kLanes; ++k) {
        /* Branch-free lane arithmetic (masks are 0 or all ones) so that every variant
         * if-converts and vectorises. */
        Pixel v = row[k];
        if constexpr (kRanges)
          v = Pixel(v & Pixel(-Pixel((index >= lo[k]) & (index <= hi[k]))));
        const Pixel greater = Pixel(-Pixel(v > block_max[k])); /* strictly: first index of the max */
        block_argmax[k] = Pixel((block_argmax[k] & Pixel(~greater)) | (index & greater));
        block_max[k] = std::max(block_max[k], v);
        const Pixel not_above = Pixel(-Pixel(v <= level));
        block_not_above[k] = Pixel(block_not_above[k] - not_above);
        if constexpr (kFirstLast) {
          block_first[k] = std::min(block_first[k], Pixel(index | not_above));
          block_last1[k] = Pixel((block_last1[k] & not_above) | (Pixel(index + 1) & Pixel(~not_above)));
        }
        if constexpr (kMoments) {
          cum[k] = Cum(cum[k] + Cum(std::max(v, level) - level));
          tot[k] += cum[k];
        }
      }
    }
    const uint16_t base = uint16_t(b0);
    for (int k = 0; k < kLanes; ++k) {
      const bool greater = block_max[k] > line_max[k]; /* an earlier block keeps a tie */
      line_argmax[k] = greater ? uint16_t(base + block_argmax[k]) : line_argmax[k];
      line_max[k] = std::max(line_max[k], block_max[k]);
      line_above[k] = uint16_t(line_above[k] + (rows - block_not_above[k]));
      if constexpr (kFirstLast) {
        const bool first = line_first[k] == kNoIndex && block_first[k] != kNone;
        line_first[k] = first ? uint16_t(base + block_first[k]) : line_first[k];
        line_last[k] = block_last1[k] != 0 ? uint16_t(base + block_last1[k] - 1) : line_last[k];
      }
    }
    if constexpr (kMoments) {
      /* sum_i (b0 + i) w_i = (b0 + rows) sum_i w_i - sum_i (rows - i) w_i; tot <= 255 x 255 x
       * 65535 < 2^32 even for 16-bit pixels. */
      for (int k = 0; k < kLanes; ++k) {
        line_m0[k] += cum[k];
        line_m1[k] += uint64_t(b0 + rows) * cum[k] - tot[k];
      }
    }
  }
  for (int k = 0; k < kLanes; ++k) {
    out[k] = LineScan{line_max[k],
                      line_argmax[k],
                      line_above[k],
                      line_first[k] == kNoIndex ? -1 : int32_t(line_first[k]),
                      line_last[k] == kNoIndex ? -1 : int32_t(line_last[k]),
                      line_m0[k],
                      line_m1[k]};
  }
}

/* Runs the strip kernel over the whole width (the last strip overlaps its neighbour, which
 * recomputes a few columns identically). false: the frame is narrower than a strip. */
template <class Pixel, bool kRanges, bool kFirstLast, bool kMoments>
bool scan_columns_vectorised(const ImageView<Pixel> &image, const Pixel level,
                             const uint16_t *range_first, const uint16_t *range_last,
                             LineScan *out) {
  /* 64 bytes of columns per strip (two AVX2 / four SSE2 or NEON registers per state); the
   * moment sums are wider, so their strips are half as wide. */
  constexpr int kWide = (kMoments ? 32 : 64) / int(sizeof(Pixel));
  const int width = image.width;
  auto run = [&](auto lanes) {
    constexpr int kLanes = decltype(lanes)::value;
    for (int x = 0; x < width; x += kLanes) {
      const int x0 = std::min(x, width - kLanes);
      scan_column_strip<Pixel, kLanes, kRanges, kFirstLast, kMoments>(
          image.data + x0, image.stride, image.height, level,
          kRanges ? range_first + x0 : nullptr, kRanges ? range_last + x0 : nullptr, out + x0);
    }
  };
  if (width >= kWide) {
    run(std::integral_constant<int, kWide>{});
  } else if (width >= kWide / 2) {
    run(std::integral_constant<int, kWide / 2>{});
  } else {
    return false;
  }
  return true;
}

/* First index in [0, n) whose value satisfies pred, -1 if none. Blocks of 32 are tested with a
 * vectorised any-of before the scalar search inside the block that hit. */
template <class Pixel, class Pred>
int find_first(const Pixel *__restrict row, int n, Pred pred) {
  constexpr int kBlock = 32;
  int x = 0;
  for (; x + kBlock <= n; x += kBlock) {
    unsigned any = 0;
    for (int k = 0; k < kBlock; ++k) any |= pred(row[x + k]) ? 1u : 0u;
    if (any) break;
  }
  for (; x < n; ++x)
    if (pred(row[x])) return x;
  return -1;
}

template <class Pixel, class Pred>
int find_last(const Pixel *__restrict row, int n, Pred pred) {
  constexpr int kBlock = 32;
  int end = n; /* search [0, end) backwards */
  for (; end - kBlock >= 0; end -= kBlock) {
    unsigned any = 0;
    for (int k = 0; k < kBlock; ++k) any |= pred(row[end - kBlock + k]) ? 1u : 0u;
    if (any) break;
  }
  for (int x = end - 1; x >= 0; --x)
    if (pred(row[x])) return x;
  return -1;
}

/* Pass 1, vectorised, rows: reductions along the row. */
template <class Pixel, bool kFirstLast, bool kMoments>
LASERPEAK_VECTOR_CLONES LineScan scan_row_vectorised(const Pixel *__restrict row, int n, const Pixel threshold) {
  LineScan s{0, 0, 0, -1, -1, 0, 0};
  /* 32 independent lanes (one AVX2 vector of 8-bit pixels, two SSE2/NEON vectors): running
   * maximum and an 8-bit above-threshold count per lane, flushed every 255 steps so it cannot
   * overflow; one horizontal reduction per row instead of one per vector. */
  constexpr int kLanes = 32;
  Pixel lane_max[kLanes] = {};
  uint32_t above = 0;
  int x = 0;
  while (x + kLanes <= n) {
    uint8_t lane_count[kLanes] = {};
    const int steps = std::min((n - x) / kLanes, 255);
    for (int step = 0; step < steps; ++step, x += kLanes) {
      for (int k = 0; k < kLanes; ++k) {
        const Pixel v = row[x + k];
        lane_max[k] = v > lane_max[k] ? v : lane_max[k];
        lane_count[k] = uint8_t(lane_count[k] + (v > threshold ? 1 : 0));
      }
    }
    for (int k = 0; k < kLanes; ++k) above += lane_count[k];
  }
  Pixel max_value = 0;
  for (int k = 0; k < kLanes; ++k) max_value = lane_max[k] > max_value ? lane_max[k] : max_value;
  for (; x < n; ++x) {
    max_value = row[x] > max_value ? row[x] : max_value;
    above += row[x] > threshold ? 1u : 0u;
  }
  s.max_value = max_value;
  s.above = above;
  if (max_value > 0) {
    if constexpr (sizeof(Pixel) == 1) { /* glibc's memchr is the vectorised first-equal search */
      s.argmax = int(static_cast<const uint8_t *>(std::memchr(row, max_value, size_t(n))) - row);
    } else {
      s.argmax = find_first(row, n, [max_value](Pixel v) { return v == max_value; });
    }
  }
  if (kFirstLast && above > 0) {
    s.first_above = find_first(row, n, [threshold](Pixel v) { return v > threshold; });
    s.last_above = find_last(row, n, [threshold](Pixel v) { return v > threshold; });
  }
  if (kMoments) {
    /* 32-bit partial sums over blocks of 256 samples (sum (i - b) w < 255 x 256 x 65535 < 2^32),
     * which vectorise; the 64-bit totals are updated once per block. */
    uint64_t m0 = 0, m1 = 0;
    for (int b = 0; b < n; b += 256) {
      const int e = std::min(n, b + 256);
      uint32_t p0 = 0, p1 = 0;
      for (int i = b; i < e; ++i) {
        const uint32_t weight = uint32_t(std::max(row[i], threshold) - threshold);
        p0 += weight;
        p1 += uint32_t(i - b) * weight;
      }
      m0 += p0;
      m1 += p1 + uint64_t(b) * p0;
    }
    s.moment0 = m0;
    s.moment1 = m1;
  }
  return s;
}

/* Pass 1, reference: one line at a time, straightforward scalar code. */
template <class Pixel>
LineScan scan_line_reference(const Pixel *p, ptrdiff_t step, int lo, int hi, uint32_t threshold,
                             bool first_last, bool moments) {
  LineScan s{0, 0, 0, -1, -1, 0, 0};
  for (int i = lo; i <= hi; ++i) {
    const uint32_t v = p[ptrdiff_t(i) * step];
    if (v > s.max_value) {
      s.max_value = v;
      s.argmax = i;
    }
    if (v > threshold) {
      ++s.above;
      if (first_last) {
        if (s.first_above < 0) s.first_above = i;
        s.last_above = i;
      }
      if (moments) {
        s.moment0 += v - threshold;
        s.moment1 += uint64_t(v - threshold) * uint64_t(i);
      }
    }
  }
  return s;
}

/* ---------------------------------------------------------------------------------------------
 * Pass 2, vectorised window sums.
 *
 * Columns: blocks of kBandBytes bytes of adjacent columns, one lane per column. The rows from
 * the first window start to the last window end of the block's lines (the band) are walked
 * once; each lane masks its own window lo <= i <= hi and accumulates
 *   s0 = sum w,  prefix = sum over the band rows of the running s0 = sum_i (rows - i) w_i,
 * (w = (g - T)+ inside the window, i = band-relative row) from which
 *   sum_i (i - m) w_i = (rows - m) s0 - prefix
 * follows; computed modulo the lane width it is exact whenever |sum (i - m) w| fits the signed
 * lane type, which h s0 bounds (checked per line). The lanes also count their above-threshold
 * samples and record the first and last one, which proves (with pass 1's line count) that the
 * window holds the line's only stripe. Windows that do not fit one band of kBlockRows rows are
 * taken in further bands.
 * ------------------------------------------------------------------------------------------- */
constexpr int kBandBytes = 32;

template <class Pixel>
struct BandLanes {
  using Sum = std::conditional_t<sizeof(Pixel) == 1, uint16_t, uint32_t>;
  static constexpr int kLanes = kBandBytes / int(sizeof(Pixel));
  Pixel lo[kLanes], span[kLanes]; /* in: window [lo, lo + span] in band rows; lo = max: none */
  Pixel first[kLanes], last[kLanes], not_above[kLanes]; /* out */
  Sum s0[kLanes], prefix[kLanes];
};

template <class Pixel, bool kMoments>
LASERPEAK_INLINE void walk_band(const Pixel *__restrict top, const size_t stride,
                                       const int rows, const Pixel level,
                                       BandLanes<Pixel> *__restrict lanes) {
  constexpr int kLanes = BandLanes<Pixel>::kLanes;
  using Sum = typename BandLanes<Pixel>::Sum;
  constexpr Pixel kNone = std::numeric_limits<Pixel>::max();
  Pixel lo[kLanes], span[kLanes], first[kLanes], last[kLanes] = {}, not_above[kLanes] = {};
  Sum s0[kLanes] = {}, prefix[kLanes] = {};
  for (int k = 0; k < kLanes; ++k) {
    lo[k] = lanes->lo[k];
    span[k] = lanes->span[k];
    first[k] = kNone;
  }
  const Pixel *__restrict row = top;
  Pixel index = 0;
  for (int r = 0; r < rows; ++r, row += stride, ++index) {
    for (int k = 0; k < kLanes; ++k) {
      const Pixel v = row[k];
      /* lo <= index <= lo + span in one unsigned comparison (lo + span <= 254: no wrap);
       * masks are 0 or all ones (branch-free, so the loop vectorises) */
      const Pixel inside = Pixel(-Pixel(Pixel(index - lo[k]) <= span[k]));
      const Pixel w = Pixel(Pixel(std::max(v, level) - level) & inside);
      const Pixel above = Pixel(-Pixel(w != 0));
      not_above[k] = Pixel(not_above[k] + Pixel(above + 1));
      first[k] = std::min(first[k], Pixel(index | Pixel(~above)));
      last[k] = std::max(last[k], Pixel(index & above));
      if constexpr (kMoments) {
        s0[k] = Sum(s0[k] + w);
        prefix[k] = Sum(prefix[k] + s0[k]);
      }
    }
  }
  for (int k = 0; k < kLanes; ++k) {
    lanes->first[k] = first[k];
    lanes->last[k] = last[k];
    lanes->not_above[k] = not_above[k];
    lanes->s0[k] = s0[k];
    lanes->prefix[k] = prefix[k];
  }
}

/* Rows: the window [lo, hi] of one row lies inside one chunk of kChunk samples (a power of two
 * >= 2h + 1, chunk[0] .. chunk[kChunk - 1] inside the row); lanes outside the window are
 * masked. Sum reductions only, which vectorise: the moments, the above-threshold count, and the
 * number of stripe starts (an above-threshold sample with none in the kStripeMergeDistance
 * samples before it), taken over a marks array with kStripeMergeDistance leading zeros. */
struct ChunkSums {
  uint32_t s0, s1; /* sum w, sum k w (k = chunk index) */
  uint32_t above, starts;
};

template <class Pixel, int kChunk>
LASERPEAK_INLINE ChunkSums sum_row_window(const Pixel *__restrict chunk, const int lo_rel, const int hi_rel,
                                const Pixel level) {
  constexpr int kPad = kStripeMergeDistance;
  uint8_t marks[kChunk + kPad];
  for (int k = 0; k < kPad; ++k) marks[k] = 0;
  const Pixel lo = Pixel(lo_rel), span = Pixel(hi_rel - lo_rel);
  uint32_t s0 = 0, s1 = 0, above = 0, starts = 0;
  for (int k = 0; k < kChunk; ++k) {
    const Pixel v = chunk[k];
    const Pixel inside = Pixel(-Pixel(Pixel(Pixel(k) - lo) <= span));
    const Pixel w = Pixel(Pixel(std::max(v, level) - level) & inside);
    const uint8_t mark = uint8_t(w != 0);
    s0 += w;
    s1 += uint32_t(k) * w;
    above += mark;
    marks[k + kPad] = mark;
  }
  static_assert(kStripeMergeDistance == 3, "the start test below looks 3 samples back");
  for (int k = 0; k < kChunk; ++k)
    starts += uint32_t(marks[k + kPad] & ~(marks[k + 2] | marks[k + 1] | marks[k]) & 1);
  return {s0, s1, above, starts};
}

}  // namespace laserpeak::detail
