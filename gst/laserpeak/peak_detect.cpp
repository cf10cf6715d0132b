#include "peak_detect.h"

#include <laser3d/core/numeric.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

using laser3d::ColumnRange;
using laser3d::kMadToSigma;
using laser3d::ProfileSample;

namespace laserpeak {

const char *to_string(Method method) {
  switch (method) {
    case Method::WeightedAverage: return "weighted-average";
    case Method::WindowCentroid: return "window-centroid";
    case Method::Gaussian: return "gaussian";
    case Method::Parabolic: return "parabolic";
    case Method::BlaisRioux: return "blais-rioux";
  }
  return "window-centroid";
}

const char *to_string(PeakPolicy policy) {
  switch (policy) {
    case PeakPolicy::Strongest: return "strongest";
    case PeakPolicy::First: return "first";
    case PeakPolicy::Last: return "last";
  }
  return "strongest";
}

namespace {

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

/* ---------------------------------------------------------------------------------------------
 * Per-line scalar refinement around the chosen peak (every line of Implementation::Reference,
 * and the lines the window pass cannot finish).
 * ------------------------------------------------------------------------------------------- */
template <class Pixel>
struct Line {
  const Pixel *p;
  ptrdiff_t step;
  int n;      /* samples in the line */
  int lo, hi; /* valid samples, inclusive (polar valid range or the whole line) */
  int operator[](int i) const { return int(p[ptrdiff_t(i) * step]); }
};

struct RefineParams {
  PeakPolicy policy;
  int half_window;
  int threshold; /* integer level: samples > threshold are "above" */
  int saturation;
  double min_width, max_width;
};

/* What the window pass already knows about a line (null: nothing). */
struct Known {
  bool centroid;  /* s0, s1: the window-centroid sums over [m - h, m + h] clamped */
  uint32_t s0;
  int64_t s1;
};

struct Segment {
  int begin, end; /* inclusive */
  int peak;       /* first index of the maximum inside */
  uint32_t above; /* above-threshold samples inside */
};

template <class Pixel>
int first_max_in(const Line<Pixel> &line, int a, int b) {
  int best = a;
  for (int i = a + 1; i <= b; ++i)
    if (line[i] > line[best]) best = i;
  return best;
}

/* The stripe (run of above-threshold samples, gaps < kStripeMergeDistance bridged) that contains
 * the above-threshold sample `seed`. */
template <class Pixel>
Segment segment_containing(const Line<Pixel> &line, int seed, int threshold, bool seed_is_peak) {
  Segment s{seed, seed, seed, 1};
  for (int i = seed - 1; i >= line.lo && s.begin - i <= kStripeMergeDistance; --i) {
    if (line[i] > threshold) {
      s.begin = i;
      ++s.above;
    }
  }
  for (int i = seed + 1; i <= line.hi && i - s.end <= kStripeMergeDistance; ++i) {
    if (line[i] > threshold) {
      s.end = i;
      ++s.above;
    }
  }
  /* The strongest policy's seed is the line's first maximum, hence also the segment's. */
  s.peak = seed_is_peak ? seed : first_max_in(line, s.begin, s.end);
  return s;
}

template <class Pixel>
std::vector<Segment> all_segments(const Line<Pixel> &line, int threshold) {
  std::vector<Segment> segments;
  for (int i = line.lo; i <= line.hi; ++i) {
    if (line[i] <= threshold) continue;
    Segment s = segment_containing(line, i, threshold, false);
    segments.push_back(s);
    i = s.end;
  }
  return segments;
}

/* Flags for an estimator that wants samples [a, b]: clamped at the image border, or at the end
 * of the valid (polar) range inside the image. */
template <class Pixel>
LASERPEAK_INLINE uint32_t window_flags(const Line<Pixel> &line, int a, int b) {
  uint32_t flags = 0;
  if (a < line.lo) flags |= line.lo == 0 ? laser3d::kFlagBorder : laser3d::kFlagOutside;
  if (b > line.hi) flags |= line.hi == line.n - 1 ? laser3d::kFlagBorder : laser3d::kFlagOutside;
  return flags;
}

LASERPEAK_INLINE double centroid_position(int64_t s0, int64_t s1, int fallback) {
  return s0 > 0 ? double(s1) / double(s0) : double(fallback);
}

/* Threshold-weighted centroid over [a, b] clamped to the valid samples (000 eq. 4 with the
 * threshold subtracted, 002's recommendation "a weighted average around the peak"). */
template <class Pixel>
double window_centroid(const Line<Pixel> &line, int a, int b, int threshold, int fallback) {
  a = std::max(a, line.lo);
  b = std::min(b, line.hi);
  int64_t s0 = 0, s1 = 0;
  for (int i = a; i <= b; ++i) {
    const int w = line[i] - threshold;
    if (w > 0) {
      s0 += w;
      s1 += int64_t(w) * i;
    }
  }
  return centroid_position(s0, s1, fallback);
}

template <class Pixel>
LASERPEAK_INLINE double background_around(const Line<Pixel> &line, int m, int half_window) {
  /* Mean of the two samples at each end of the +-hb window: the linear interpolation of the
   * background under the peak when both ends exist, one side at a border. */
  const int hb = std::max(half_window, 4);
  const bool left = m - hb >= line.lo, right = m + hb <= line.hi;
  if (left && right)
    return 0.25 * (line[m - hb] + line[m - hb + 1] + line[m + hb - 1] + line[m + hb]);
  if (left) return 0.5 * (line[m - hb] + line[m - hb + 1]);
  if (right) return 0.5 * (line[m + hb - 1] + line[m + hb]);
  int lowest = line[line.lo];
  for (int i = line.lo + 1; i <= line.hi; ++i) lowest = std::min(lowest, line[i]);
  return lowest;
}

/* Full width at half maximum with linear interpolation of both crossings; a crossing beyond the
 * valid samples is taken at their end. The walk from the peak outward visits only the samples
 * above half maximum (2-4 per side for a stripe of sigma 1.5 px). */
template <class Pixel>
LASERPEAK_INLINE double full_width_half_max(const Line<Pixel> &line, int m, double half) {
  /* g >= half <=> g >= ceil(half) for integer samples: the walk compares integers (half >= 0;
   * the truncation and one comparison are ceil without a libm call on the SSE2 baseline) */
  int level = int(half);
  level += double(level) < half ? 1 : 0;
  const ptrdiff_t step = line.step;
  const Pixel *q = line.p + ptrdiff_t(m) * step;
  int i = m;
  while (i > line.lo && int(q[-step]) >= level) {
    --i;
    q -= step;
  }
  const double left =
      i > line.lo ? (i - 1) + (half - int(q[-step])) / double(int(q[0]) - int(q[-step])) : line.lo;
  q = line.p + ptrdiff_t(m) * step;
  int j = m;
  while (j < line.hi && int(q[step]) >= level) {
    ++j;
    q += step;
  }
  const double right =
      j < line.hi ? j + (int(q[0]) - half) / double(int(q[0]) - int(q[step])) : line.hi;
  return right - left;
}

template <class Pixel>
double three_point(const Line<Pixel> &line, int m, Method method, double background) {
  double a = line[m - 1], b = line[m], c = line[m + 1];
  double delta = 0;
  if (method == Method::Gaussian) {
    /* ln of a Gaussian is a parabola: fit it through the 3 log values (background removed;
     * values floored at 0.5 DN so the logarithm exists). */
    a = std::log(std::max(a - background, 0.5));
    b = std::log(std::max(b - background, 0.5));
    c = std::log(std::max(c - background, 0.5));
  }
  const double denominator = a - 2 * b + c;
  if (denominator < 0) delta = 0.5 * (a - c) / denominator;
  return m + std::clamp(delta, -0.5, 0.5);
}

template <class Pixel>
double blais_rioux(const Line<Pixel> &line, int m) {
  auto d = [&](int i) { return line[i - 2] + line[i - 1] - line[i + 1] - line[i + 2]; };
  const int dm = d(m);
  if (dm == 0) return m;
  if (dm < 0) { /* the peak lies right of m: crossing in [m, m+1] */
    const int d1 = d(m + 1);
    const double t = d1 > dm ? double(dm) / double(dm - d1) : 1.0;
    return m + std::clamp(t, 0.0, 1.0);
  }
  const int d0 = d(m - 1); /* crossing in [m-1, m] */
  const double t = dm > d0 ? double(d0) / double(d0 - dm) : 0.0;
  return (m - 1) + std::clamp(t, 0.0, 1.0);
}

/* Measures the stripe whose maximum is at m. false: rejected (no contrast or width gating);
 * *flags may still say why (saturated). `known` (may be null) supplies the window sums the
 * window pass computed, so the window is not read again. Compiled per method (kMethod), so the
 * per-line code has no method dispatch. */
template <Method kMethod, class Pixel>
LASERPEAK_INLINE bool measure(const Line<Pixel> &line, int m, const RefineParams &p,
                              const LineScan &scan, ProfileSample *out,
                              const Known *known = nullptr) {
  const int peak = line[m];
  const double background = background_around(line, m, p.half_window);
  const double strength = peak - background;
  const bool saturated = peak >= p.saturation;
  uint32_t flags = saturated ? laser3d::kFlagSaturated : 0u;
  out->flags = flags;
  if (!(strength > 0)) return false;

  const int h = p.half_window;
  double position;
  if (saturated) {
    /* Flat top: the centre of the plateau of saturated samples around m. */
    int a = m, b = m;
    while (a > line.lo && line[a - 1] >= p.saturation) --a;
    while (b < line.hi && line[b + 1] >= p.saturation) ++b;
    position = 0.5 * (a + b);
    flags |= window_flags(line, a - 1, b + 1);
  } else if constexpr (kMethod == Method::WeightedAverage) {
    position = centroid_position(int64_t(scan.moment0), int64_t(scan.moment1), m);
    flags |= window_flags(line, m - h, m + h);
  } else if constexpr (kMethod == Method::WindowCentroid) {
    position = known && known->centroid ? centroid_position(known->s0, known->s1, m)
                                        : window_centroid(line, m - h, m + h, p.threshold, m);
    flags |= window_flags(line, m - h, m + h);
  } else if constexpr (kMethod == Method::Gaussian || kMethod == Method::Parabolic) {
    if (m - 1 >= line.lo && m + 1 <= line.hi) {
      position = three_point(line, m, kMethod, background);
    } else {
      position = window_centroid(line, m - h, m + h, p.threshold, m);
      flags |= window_flags(line, m - 1, m + 1);
    }
  } else {
    if (m - 3 >= line.lo && m + 3 <= line.hi) {
      position = blais_rioux(line, m);
    } else {
      position = window_centroid(line, m - h, m + h, p.threshold, m);
      flags |= window_flags(line, m - 3, m + 3);
    }
  }
  const double width = full_width_half_max(line, m, background + 0.5 * strength);
  out->flags = flags;
  if (p.min_width > 0 && width < p.min_width) return false;
  if (p.max_width > 0 && width > p.max_width) return false;
  out->position = float(position);
  out->strength = float(strength);
  out->width = float(width);
  return true;
}

constexpr ProfileSample kNoStripe{std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f, 0u};

template <Method kMethod, class Pixel>
ProfileSample refine_line(const Line<Pixel> &line, const RefineParams &p, const LineScan &scan) {
  ProfileSample sample = kNoStripe;
  if (line.lo > line.hi || int(scan.max_value) <= p.threshold) return sample;

  Segment chosen;
  switch (p.policy) {
    case PeakPolicy::First:
      chosen = segment_containing(line, scan.first_above, p.threshold, false);
      break;
    case PeakPolicy::Last:
      chosen = segment_containing(line, scan.last_above, p.threshold, false);
      break;
    case PeakPolicy::Strongest:
    default: chosen = segment_containing(line, scan.argmax, p.threshold, true); break;
  }
  const bool ambiguous = scan.above > chosen.above;
  ProfileSample measured = sample;
  bool ok = measure<kMethod>(line, chosen.peak, p, scan, &measured);
  if (!ok && ambiguous) {
    /* The policy's stripe failed the gating: try the others in policy order (rare path). */
    std::vector<Segment> segments = all_segments(line, p.threshold);
    if (p.policy == PeakPolicy::Last) std::reverse(segments.begin(), segments.end());
    if (p.policy == PeakPolicy::Strongest)
      std::stable_sort(segments.begin(), segments.end(), [&](const Segment &a, const Segment &b) {
        return line[a.peak] > line[b.peak];
      });
    for (const Segment &s : segments) {
      if (s.begin == chosen.begin) continue;
      if (measure<kMethod>(line, s.peak, p, scan, &measured)) {
        ok = true;
        break;
      }
    }
  }
  if (!ok) {
    sample.flags = measured.flags & laser3d::kFlagSaturated; /* says why, position stays NaN */
    return sample;
  }
  if (ambiguous) measured.flags |= laser3d::kFlagAmbiguous;
  return measured;
}

/* A line whose window holds all of its above-threshold samples as one stripe: whatever the
 * policy, that stripe is the chosen one, its maximum is the line's first maximum m = argmax
 * (every sample equal to the maximum is above the threshold, hence inside it), it is not
 * ambiguous, and no other stripe can replace it after a failed gating. This is refine_line()
 * for exactly that case, without the segment walk and, for window-centroid, without reading
 * the window again. */
template <Method kMethod, class Pixel>
LASERPEAK_INLINE ProfileSample refine_single_stripe(const Line<Pixel> &line, const RefineParams &p,
                                                    const LineScan &scan, const Known *known) {
  ProfileSample measured = kNoStripe;
  if (measure<kMethod>(line, scan.argmax, p, scan, &measured, known)) return measured;
  ProfileSample sample = kNoStripe;
  sample.flags = measured.flags & laser3d::kFlagSaturated;
  return sample;
}

/* ---------------------------------------------------------------------------------------------
 * Pass 2 drivers: one pass over the lines, compiled per method. Lines with nothing above the
 * threshold are NaN at once, a saturated maximum or a window the SIMD pass cannot take goes to
 * refine_line(), the rest get their window sums from the SIMD kernels and are finished by
 * refine_single_stripe() when the sums prove a single stripe (else refine_line()).
 * ------------------------------------------------------------------------------------------- */

/* How line l of the image is laid out (its first sample, step, valid range). */
template <class Pixel>
struct LineGeometry {
  ImageView<Pixel> image;
  bool columns;
  int length;
  const ColumnRange *ranges; /* columns only, may be null */
  Line<Pixel> line(int l) const {
    Line<Pixel> line;
    line.p = columns ? image.data + l : image.row(l);
    line.step = columns ? ptrdiff_t(image.stride) : 1;
    line.n = length;
    line.lo = 0;
    line.hi = length - 1;
    if (ranges) {
      line.lo = std::clamp(int(ranges[l].first), 0, length);
      line.hi = std::clamp(int(ranges[l].last), -1, length - 1);
    }
    return line;
  }
};

/* The per-line decision before the window pass. true: the line needs its window sums
 * ([*lo, *hi]); false: *out is final. */
template <Method kMethod, class Pixel>
LASERPEAK_INLINE bool needs_window(const Line<Pixel> &line, const RefineParams &p,
                                   const LineScan &scan, int *lo, int *hi, ProfileSample *out) {
  if (line.lo > line.hi || int(scan.max_value) <= p.threshold) {
    *out = kNoStripe;
    return false;
  }
  if (int(scan.max_value) >= p.saturation) { /* flat top: the plateau walk */
    *out = refine_line<kMethod>(line, p, scan);
    return false;
  }
  *lo = std::max(scan.argmax - p.half_window, line.lo);
  *hi = std::min(scan.argmax + p.half_window, line.hi);
  return true;
}

template <Method kMethod, class Pixel>
void refine_lines_reference(const LineGeometry<Pixel> &geometry, const RefineParams &p,
                            const LineScan *scan, ProfileSample *out, int lines) {
  for (int l = 0; l < lines; ++l) out[l] = refine_line<kMethod>(geometry.line(l), p, scan[l]);
}

/* The lanes of one block of lines that pass 2 finishes together: lines whose window holds their
 * only stripe, unsaturated. finish_lanes() runs measure()'s arithmetic for them in three steps:
 * per lane in scalar code the four background samples, the half-maximum level and the FWHM walk
 * from the peak (2-4 samples per side), and the 3-point / Blais-Rioux estimators; then, in one
 * loop over the lane arrays that the compiler vectorises, the crossing interpolation, the
 * centroid division, width, flags and gating; then the stores. A lane whose background would be
 * one-sided or whose estimator support reaches the line's ends goes through measure() itself.
 * Same expressions in the same order as measure(), so the results are bit-identical. */
template <class Pixel, int kLanes>
struct FinishLanes {
  const Pixel *base[kLanes]; /* sample 0 of the line */
  int32_t line[kLanes];      /* line index (output slot) */
  int32_t m[kLanes], peak[kLanes], lo[kLanes], hi[kLanes];
  uint8_t take[kLanes];      /* 1: finish this lane */
  int64_t s0[kLanes], s1[kLanes]; /* window-centroid sums (exact) */
  int count;                 /* lanes with take = 1 */
};

template <Method kMethod, class Pixel, int kLanes>
LASERPEAK_INLINE void finish_lanes(FinishLanes<Pixel, kLanes> &f, const ptrdiff_t step, const int n,
                  const RefineParams &p, const LineScan *scan, ProfileSample *out) {
  const int h = p.half_window, hb = std::max(h, 4);
  const int support = kMethod == Method::Gaussian || kMethod == Method::Parabolic ? 1
                      : kMethod == Method::BlaisRioux                            ? 3
                                                                                  : 0;
  double background[kLanes], half[kLanes], position[kLanes], centroid_s0[kLanes],
      centroid_s1[kLanes];
  /* the FWHM crossings: left i, g_i (as double) and g_{i+1} - g_i; right j, g_j and
   * g_j - g_{j+1} (measure()'s full_width_half_max) */
  int32_t left_i[kLanes], left_run[kLanes], right_j[kLanes], right_run[kLanes];
  double left_g0[kLanes], right_g0[kLanes];
  double out_width_exact[kLanes];
  float out_position[kLanes], out_strength[kLanes], out_width[kLanes];
  uint32_t out_flags[kLanes];
  /* 1. per lane, scalar: background, level, walks, 3-point estimators */
  for (int k = 0; k < kLanes; ++k) {
    background[k] = half[k] = position[k] = centroid_s1[k] = 0;
    centroid_s0[k] = 1; /* the unconditional divisions of step 2 never divide by zero */
    left_i[k] = right_j[k] = 0;
    left_g0[k] = right_g0[k] = 0;
    left_run[k] = right_run[k] = 1;
    if (!f.take[k]) continue;
    const int m = f.m[k], lo = f.lo[k], hi = f.hi[k];
    Line<Pixel> line{f.base[k], step, n, lo, hi};
    const bool simple = m - hb >= lo && m + hb <= hi && m - support >= lo && m + support <= hi;
    const Pixel *pm = f.base[k] + ptrdiff_t(m) * step;
    const double b = simple ? 0.25 * (int(pm[-hb * step]) + int(pm[(1 - hb) * step]) +
                                      int(pm[(hb - 1) * step]) + int(pm[hb * step]))
                            : 0.0;
    if (!simple || !(f.peak[k] - b > 0)) { /* one-sided background, short line, no contrast */
      f.take[k] = 0;
      const Known known{kMethod == Method::WindowCentroid, uint32_t(f.s0[k]), f.s1[k]};
      out[f.line[k]] = refine_single_stripe<kMethod>(line, p, scan[f.line[k]], &known);
      continue;
    }
    background[k] = b;
    centroid_s0[k] = double(f.s0[k]);
    centroid_s1[k] = double(f.s1[k]);
    const double strength = f.peak[k] - b;
    half[k] = b + 0.5 * strength;
    int level = int(half[k]);
    level += double(level) < half[k] ? 1 : 0;
    const Pixel *q = pm;
    int i = m;
    while (i > lo && int(q[-step]) >= level) {
      --i;
      q -= step;
    }
    if (i > lo) { /* g_{i-1} < level <= g_i: the run is positive */
      left_i[k] = i - 1;
      left_g0[k] = int(q[-step]);
      left_run[k] = int(q[0]) - int(q[-step]);
    } else { /* the crossing is taken at the end of the valid samples: lo + 0 */
      left_i[k] = lo;
      left_g0[k] = half[k];
    }
    q = pm;
    int j = m;
    while (j < hi && int(q[step]) >= level) {
      ++j;
      q += step;
    }
    if (j < hi) { /* g_{j+1} < level <= g_j */
      right_j[k] = j;
      right_g0[k] = int(q[0]);
      right_run[k] = int(q[0]) - int(q[step]);
    } else {
      right_j[k] = hi;
      right_g0[k] = half[k];
    }
    if constexpr (kMethod == Method::Gaussian || kMethod == Method::Parabolic)
      position[k] = three_point(line, m, kMethod, b);
    else if constexpr (kMethod == Method::BlaisRioux)
      position[k] = blais_rioux(line, m);
    else if constexpr (kMethod == Method::WeightedAverage)
      position[k] = centroid_position(int64_t(scan[f.line[k]].moment0),
                                      int64_t(scan[f.line[k]].moment1), m);
  }
  /* 2. all lanes at once: measure()'s arithmetic from the walk onwards, one loop without
   * control flow (it vectorises under the default -ftrapping-math). A lane without a crossing
   * on one side has i = lo, g = half there, so the same expression gives lo + 0.0 = lo. */
  for (int k = 0; k < kLanes; ++k) {
    const int m = f.m[k], lo = f.lo[k], hi = f.hi[k];
    const double strength = f.peak[k] - background[k];
    const double pos = kMethod == Method::WindowCentroid ? centroid_s1[k] / centroid_s0[k]
                                                         : position[k]; /* s0 >= peak - T > 0 */
    const double left = left_i[k] + (half[k] - left_g0[k]) / double(left_run[k]);
    const double right = right_j[k] + (right_g0[k] - half[k]) / double(right_run[k]);
    const double width = right - left;
    uint32_t flags = 0;
    if constexpr (kMethod == Method::WindowCentroid || kMethod == Method::WeightedAverage) {
      flags |= m - h < lo ? (lo == 0 ? laser3d::kFlagBorder : laser3d::kFlagOutside) : 0u;
      flags |= m + h > hi ? (hi == n - 1 ? laser3d::kFlagBorder : laser3d::kFlagOutside) : 0u;
    }
    out_width_exact[k] = width;
    out_position[k] = float(pos);
    out_strength[k] = float(strength);
    out_width[k] = float(width);
    out_flags[k] = flags;
  }
  /* 3. width gating and stores (a rejected unsaturated stripe is NaN without flags, as in
   * refine_line) */
  for (int k = 0; k < kLanes; ++k) {
    if (!f.take[k]) continue;
    const double width = out_width_exact[k];
    const bool ok = !(p.min_width > 0 && width < p.min_width) && !(p.max_width > 0 && width > p.max_width);
    out[f.line[k]] = ok ? ProfileSample{out_position[k], out_strength[k], out_width[k], out_flags[k]}
                        : kNoStripe;
  }
}

/* One block of kLanes columns [x0, x0 + kLanes) of which [x, x0 + kLanes) are still to do
 * (the last block overlaps its neighbour). One multi-versioned function with the band walk and
 * the finishing inlined, so the AVX2 clone vectorises all of its lane loops. */
template <Method kMethod, class Pixel>
LASERPEAK_VECTOR_CLONES void refine_column_block(const LineGeometry<Pixel> &geometry,
                                                 const RefineParams &p, const Pixel level,
                                                 const LineScan *scan, ProfileSample *out,
                                                 const int x0, const int x) {
  using Lanes = BandLanes<Pixel>;
  using Sum = typename Lanes::Sum;
  using SignedSum = std::make_signed_t<Sum>;
  constexpr int kLanes = Lanes::kLanes;
  constexpr Pixel kNone = std::numeric_limits<Pixel>::max();
  constexpr bool kMoments = kMethod == Method::WindowCentroid;
  const ImageView<Pixel> &image = geometry.image;
  const ColumnRange *ranges = geometry.ranges;
  const int n = geometry.length, h = p.half_window;
  const ptrdiff_t step = ptrdiff_t(image.stride);
  Lanes lanes;
  FinishLanes<Pixel, kLanes> f;
  /* Lane arrays of one block of columns (structure of arrays: the setup loops vectorise). */
  int32_t above[kLanes], wlo[kLanes], whi[kLanes];
  uint8_t pending[kLanes], group[kLanes];
  {
    const LineScan *s = scan + x0;
    for (int k = 0; k < kLanes; ++k) {
      f.base[k] = image.data + x0 + k;
      f.line[k] = x0 + k;
      f.m[k] = s[k].argmax;
      f.peak[k] = int32_t(s[k].max_value);
      above[k] = int32_t(s[k].above);
      f.lo[k] = ranges ? std::clamp(int(ranges[x0 + k].first), 0, n) : 0;
      f.hi[k] = ranges ? std::clamp(int(ranges[x0 + k].last), -1, n - 1) : n - 1;
    }
    int start = std::numeric_limits<int>::max(), end = -1;
    for (int k = 0; k < kLanes; ++k) {
      wlo[k] = std::max(f.m[k] - h, f.lo[k]);
      whi[k] = std::min(f.m[k] + h, f.hi[k]);
      pending[k] = (x0 + k >= x) & (f.lo[k] <= f.hi[k]) & (f.peak[k] > p.threshold) &
                   (f.peak[k] < p.saturation);
      start = std::min(start, pending[k] ? wlo[k] : std::numeric_limits<int>::max());
      end = std::max(end, pending[k] ? whi[k] : -1);
      f.take[k] = 0;
    }
    /* Nothing above the threshold (NaN) or a saturated maximum (the plateau walk). */
    for (int k = 0; k < kLanes; ++k)
      if (x0 + k >= x && !pending[k]) out[x0 + k] = refine_line<kMethod>(geometry.line(x0 + k), p, s[k]);
    while (end >= start) {
      if (end - start < kBlockRows) { /* the common case: one band holds every window */
        for (int k = 0; k < kLanes; ++k) group[k] = pending[k];
      } else { /* the windows ending within kBlockRows rows of the first start */
        end = start;
        for (int k = 0; k < kLanes; ++k) {
          group[k] = pending[k] & (whi[k] - start < kBlockRows);
          end = std::max(end, group[k] ? whi[k] : -1);
        }
      }
      for (int k = 0; k < kLanes; ++k) {
        lanes.lo[k] = group[k] ? Pixel(wlo[k] - start) : kNone;
        lanes.span[k] = group[k] ? Pixel(whi[k] - wlo[k]) : Pixel(0);
        pending[k] = pending[k] & !group[k];
      }
      const int rows = end - start + 1;
      walk_band<Pixel, kMoments>(image.row(start) + x0, image.stride, rows, level, &lanes);
      for (int k = 0; k < kLanes; ++k) {
        /* the window holds every above-threshold sample of the line, as one stripe */
        const int count = rows - lanes.not_above[k];
        const int holes = int(lanes.last[k]) - int(lanes.first[k]) + 1 - count;
        bool take = group[k] & (count == above[k]) & (holes < kStripeMergeDistance);
        if constexpr (kMoments) {
          const Sum s0 = lanes.s0[k];
          const SignedSum centred =
              SignedSum(Sum(uint32_t(rows - (f.m[k] - start)) * s0 - lanes.prefix[k]));
          const int64_t reach = std::max(f.m[k] - wlo[k], whi[k] - f.m[k]);
          take = take & (reach * int64_t(s0) <= int64_t(std::numeric_limits<SignedSum>::max()));
          f.s0[k] = s0;
          f.s1[k] = int64_t(f.m[k]) * int64_t(s0) + centred;
        }
        f.take[k] = take;
      }
      /* several stripes, or sums that may have wrapped: the per-line refinement */
      for (int k = 0; k < kLanes; ++k)
        if (group[k] && !f.take[k]) out[x0 + k] = refine_line<kMethod>(geometry.line(x0 + k), p, s[k]);
      finish_lanes<kMethod>(f, step, n, p, scan, out);
      start = std::numeric_limits<int>::max();
      end = -1;
      for (int k = 0; k < kLanes; ++k) {
        start = std::min(start, pending[k] ? wlo[k] : std::numeric_limits<int>::max());
        end = std::max(end, pending[k] ? whi[k] : -1);
      }
    }
  }
}

/* ---------------------------------------------------------------------------------------------
 * Columns, half-window >= 4 (the background samples m +- hb then lie on the window's ends,
 * hb = h): the whole refinement of the common line in SIMD across the block's columns, with
 * no per-line scalar code for window-centroid.
 *
 *   walk 1 over the band: per lane the masked window sums (s0, prefix, as walk_band), the
 *          above-threshold count and first/last row of the window, and the sum of the four
 *          background samples g_{m-h}, g_{m-h+1}, g_{m+h-1}, g_{m+h};
 *   then per lane: half maximum = b + (peak - b) / 2 with b = sum / 4, exactly
 *          (sum + 4 peak) / 8, and the walk's integer level ceil(half) = (sum + 4 peak + 7) >> 3;
 *   walk 2 over the band: per lane the last row r* in [m - h, m - 1] and the first row r** in
 *          [m + 1, m + h] with g < level, and the samples next to them: full_width_half_max()'s
 *          two crossings without walking;
 *   then per lane, vectorised: position, strength, width, gating.
 *
 * A lane takes this path only when measure() would compute exactly this: one stripe holding all
 * above-threshold samples inside [m - h, m + h] (so it is the chosen stripe for every policy, not
 * ambiguous), an unsaturated maximum, m +- h inside the valid range (two-sided background, no
 * border or outside flag, the 3-point / Blais-Rioux support inside), positive contrast and both
 * half-maximum crossings inside the window. Every other line takes refine_line(): the results are
 * bit-identical to the reference by construction (same integer inputs, same double expressions).
 * ------------------------------------------------------------------------------------------- */
/* The band lanes of walk_band (walk 1, same fields and code) plus the half-maximum walk's. */
template <class Pixel>
struct FastLanes : BandLanes<Pixel> {
  using Sum = typename BandLanes<Pixel>::Sum;
  static constexpr int kLanes = BandLanes<Pixel>::kLanes;
  Pixel level[kLanes];     /* in (walk 2): half-maximum level; 0: none */
  Pixel left_next[kLanes]; /* walk 2 out: r* + 1 (0: none) */
  Pixel right[kLanes];     /* r** (max: none) */
};

template <class Pixel>
LASERPEAK_INLINE void walk_band_crossings(const Pixel *__restrict top, const size_t stride,
                                          const int rows, const Pixel h,
                                          FastLanes<Pixel> *__restrict lanes) {
  constexpr int kLanes = FastLanes<Pixel>::kLanes;
  constexpr Pixel kNone = std::numeric_limits<Pixel>::max();
  Pixel lo[kLanes], level[kLanes], prev_below[kLanes] = {}, left_next[kLanes] = {}, right[kLanes];
  const Pixel h1 = Pixel(h - 1), h_plus = Pixel(h + 1);
  for (int k = 0; k < kLanes; ++k) {
    lo[k] = lanes->lo[k];
    level[k] = lanes->level[k];
    right[k] = kNone;
  }
  const Pixel *__restrict row = top;
  Pixel index = 0;
  for (int r = 0; r < rows; ++r, row += stride, ++index) {
    for (int k = 0; k < kLanes; ++k) {
      const Pixel d = Pixel(index - lo[k]);
      const Pixel below = Pixel(-Pixel(row[k] < level[k])); /* level 0 (no lane): never */
      /* left: the previous row r* lies in [m - h, m - 1] and is below the level; the last such
       * row wins (index = r* + 1 >= 1, so 0 stays "none") */
      const Pixel left = Pixel(prev_below[k] & Pixel(-Pixel(Pixel(d - 1) <= h1)));
      left_next[k] = std::max(left_next[k], Pixel(index & left));
      /* right: this row lies in [m + 1, m + h] and is below the level; the first one wins */
      const Pixel below_right = Pixel(below & Pixel(-Pixel(Pixel(d - h_plus) <= h1)));
      right[k] = std::min(right[k], Pixel(index | Pixel(~below_right)));
      prev_below[k] = below;
    }
  }
  for (int k = 0; k < kLanes; ++k) {
    lanes->left_next[k] = left_next[k];
    lanes->right[k] = right[k];
  }
}

template <Method kMethod, class Pixel>
LASERPEAK_VECTOR_CLONES void refine_column_block_fast(const LineGeometry<Pixel> &geometry,
                                                      const RefineParams &p, const Pixel level,
                                                      const LineScan *scan, ProfileSample *out,
                                                      const int x0, const int x) {
  using Lanes = FastLanes<Pixel>;
  using Sum = typename Lanes::Sum;
  using SignedSum = std::make_signed_t<Sum>;
  constexpr int kLanes = Lanes::kLanes;
  constexpr bool kMoments = kMethod == Method::WindowCentroid;
  constexpr Pixel kNone = std::numeric_limits<Pixel>::max();
  constexpr int32_t kFar = std::numeric_limits<int32_t>::max();
  const ImageView<Pixel> &image = geometry.image;
  const int32_t h = p.half_window, n = geometry.length;
  const int32_t threshold = p.threshold, saturation = p.saturation;
  /* h s0 <= max <=> s0 <= max / h: |sum (i - m) w| fits the signed lane sum */
  const uint32_t max_s0 = uint32_t(std::numeric_limits<SignedSum>::max()) / uint32_t(h);
  Lanes lanes;
  /* Lane arrays, 32-bit masks (0 / -1) and plain integer arithmetic: every lane loop below
   * vectorises; the scalar fallbacks run only when some lane needs them. */
  int32_t m[kLanes], peak[kLanes], above[kLanes], lane_lo[kLanes], lane_hi[kLanes];
  int32_t pending[kLanes], group[kLanes], fast[kLanes];
  const LineScan *s = scan + x0;
  if (const ColumnRange *ranges = geometry.ranges) {
    for (int k = 0; k < kLanes; ++k) {
      lane_lo[k] = std::clamp(int32_t(ranges[x0 + k].first), 0, n);
      lane_hi[k] = std::clamp(int32_t(ranges[x0 + k].last), -1, n - 1);
    }
  } else {
    for (int k = 0; k < kLanes; ++k) {
      lane_lo[k] = 0;
      lane_hi[k] = n - 1;
    }
  }
  for (int k = 0; k < kLanes; ++k) {
    m[k] = s[k].argmax;
    peak[k] = int32_t(s[k].max_value);
    above[k] = int32_t(s[k].above);
  }
  const int32_t first_lane = x - x0; /* lanes below it belong to the previous block */
  int32_t start = kFar, end = -1, fallback = 0;
  for (int k = 0; k < kLanes; ++k) {
    /* something above the threshold, unsaturated, the window and background inside */
    const int32_t todo = -int32_t(k >= first_lane);
    pending[k] = todo & -int32_t((peak[k] > threshold) & (peak[k] < saturation) &
                                 (m[k] - h >= lane_lo[k]) & (m[k] + h <= lane_hi[k]));
    start = std::min(start, ((m[k] - h) & pending[k]) | (kFar & ~pending[k]));
    end = std::max(end, (m[k] + h) | ~pending[k]);
    fallback |= todo & ~pending[k];
  }
  if (fallback) {
    for (int k = first_lane; k < kLanes; ++k)
      if (!pending[k]) out[x0 + k] = refine_line<kMethod>(geometry.line(x0 + k), p, s[k]);
  }
  while (end >= start) {
    if (end - start < kBlockRows) { /* the common case: one band holds every window */
      for (int k = 0; k < kLanes; ++k) group[k] = pending[k];
    } else { /* the windows ending within kBlockRows rows of the first start */
      end = start;
      for (int k = 0; k < kLanes; ++k) {
        group[k] = pending[k] & -int32_t(m[k] + h - start < kBlockRows);
        end = std::max(end, (m[k] + h) | ~group[k]);
      }
    }
    for (int k = 0; k < kLanes; ++k) {
      lanes.lo[k] = group[k] ? Pixel(m[k] - h - start) : kNone;
      lanes.span[k] = group[k] ? Pixel(2 * h) : Pixel(0);
      pending[k] = pending[k] & ~group[k];
    }
    const int rows = end - start + 1;
    const Pixel *band = image.row(start) + x0;
    walk_band<Pixel, kMoments>(band, image.stride, rows, level, &lanes);
    /* background_around(): the two samples at each end of the window */
    const ptrdiff_t stride = ptrdiff_t(image.stride);
    int32_t quads[kLanes];
    for (int k = 0; k < kLanes; ++k) {
      quads[k] = 0;
      if (!group[k]) continue;
      const Pixel *c = band + k + ptrdiff_t(lanes.lo[k]) * stride;
      quads[k] = int32_t(c[0]) + int32_t(c[stride]) + int32_t(c[(2 * h - 1) * stride]) +
                 int32_t(c[2 * h * stride]);
    }
    for (int k = 0; k < kLanes; ++k) {
      const int32_t count = rows - int32_t(lanes.not_above[k]);
      const int32_t holes = int32_t(lanes.last[k]) - int32_t(lanes.first[k]) + 1 - count;
      /* b < peak <=> 4 b < 4 peak: positive contrast */
      const int32_t quad = quads[k], peak4 = 4 * peak[k];
      int32_t take = group[k] & -int32_t((count == above[k]) & (holes < kStripeMergeDistance) &
                                         (quad < peak4));
      if constexpr (kMoments) take &= -int32_t(uint32_t(lanes.s0[k]) <= max_s0);
      fast[k] = take;
      /* ceil((quad + 4 peak) / 8) <= peak: fits the pixel */
      lanes.level[k] = Pixel(((quad + peak4 + 7) >> 3) & take);
    }
    walk_band_crossings<Pixel>(band, image.stride, rows, Pixel(h), &lanes);
    int32_t fast_count = 0, band_fallback = 0;
    for (int k = 0; k < kLanes; ++k) {
      fast[k] &= -int32_t((lanes.left_next[k] != 0) & (lanes.right[k] != kNone));
      fast_count -= fast[k];
      band_fallback |= group[k] & ~fast[k];
    }
    /* the samples on both sides of the two crossings (g_r*, g_r*+1, g_r**-1, g_r**) */
    int32_t left_row[kLanes], right_row[kLanes], left_g0[kLanes], left_g1[kLanes],
        right_g0[kLanes], right_g1[kLanes];
    for (int k = 0; k < kLanes; ++k) {
      left_row[k] = right_row[k] = 1;
      left_g0[k] = right_g1[k] = 0;
      left_g1[k] = right_g0[k] = 1;
      if (!fast[k]) continue;
      const Pixel *l = band + k + ptrdiff_t(lanes.left_next[k]) * stride;
      const Pixel *r = band + k + ptrdiff_t(lanes.right[k]) * stride;
      left_row[k] = lanes.left_next[k];
      right_row[k] = lanes.right[k];
      left_g0[k] = l[-stride];
      left_g1[k] = l[0];
      right_g0[k] = r[-stride];
      right_g1[k] = r[0];
    }
    /* the position estimators that read 3-5 samples (scalar, fast lanes only) */
    double position[kLanes];
    if constexpr (kMethod != Method::WindowCentroid) {
      for (int k = 0; k < kLanes; ++k) {
        position[k] = 0;
        if (!fast[k]) continue;
        const Line<Pixel> line = geometry.line(x0 + k);
        if constexpr (kMethod == Method::Gaussian || kMethod == Method::Parabolic)
          position[k] = three_point(line, m[k], kMethod, 0.25 * quads[k]);
        else if constexpr (kMethod == Method::BlaisRioux)
          position[k] = blais_rioux(line, m[k]);
        else
          position[k] = centroid_position(int64_t(s[k].moment0), int64_t(s[k].moment1), m[k]);
      }
    }
    /* measure()'s arithmetic, all lanes at once (same expressions: bit-identical); rejected by
     * the width gating: NaN without flags, as refine_line() */
    float out_position[kLanes], out_strength[kLanes], out_width[kLanes];
    double width_exact[kLanes];
    for (int k = 0; k < kLanes; ++k) {
      const double background = 0.25 * quads[k];
      const double strength = peak[k] - background;
      const double half = background + 0.5 * strength;
      /* full_width_half_max(): i - 1 = r*, j = r** - 1; the runs g_r*+1 - g_r* and
       * g_r**-1 - g_r** are > 0 on fast lanes, 1 elsewhere (nothing divides by zero) */
      const int32_t left_i = start + left_row[k] - 1, right_j = start + right_row[k] - 1;
      const double left = left_i + (half - left_g0[k]) / double(left_g1[k] - left_g0[k]);
      const double right = right_j + (right_g0[k] - half) / double(right_g0[k] - right_g1[k]);
      const double width = right - left;
      double pos;
      if constexpr (kMoments) {
        const Sum s0 = lanes.s0[k];
        const SignedSum centred =
            SignedSum(Sum(uint32_t(rows - (m[k] - start)) * s0 - lanes.prefix[k]));
        const double s1 = double(m[k]) * double(s0) + double(centred); /* exact integers */
        /* s0 >= peak - T > 0 on fast lanes; elsewhere s0 | 1 keeps the division finite */
        pos = s1 / double(int32_t(s0) | (~fast[k] & 1));
      } else {
        pos = position[k];
      }
      width_exact[k] = width;
      out_position[k] = float(pos);
      out_strength[k] = float(strength);
      out_width[k] = float(width);
    }
    /* width gating (off by default; a double compare in the loop above would stop the
     * vectoriser under -ftrapping-math) */
    const double min_width = p.min_width, max_width = p.max_width;
    if (min_width > 0 || max_width > 0) {
      for (int k = 0; k < kLanes; ++k) {
        const double width = width_exact[k];
        if ((min_width > 0 && width < min_width) || (max_width > 0 && width > max_width)) {
          out_position[k] = kNoStripe.position;
          out_strength[k] = kNoStripe.strength;
          out_width[k] = kNoStripe.width;
        }
      }
    }
    if (fast_count == kLanes) {
      for (int k = 0; k < kLanes; ++k)
        out[x0 + k] = ProfileSample{out_position[k], out_strength[k], out_width[k], 0u};
    } else {
      for (int k = 0; k < kLanes; ++k)
        if (fast[k]) out[x0 + k] = ProfileSample{out_position[k], out_strength[k], out_width[k], 0u};
    }
    /* several stripes, wrapped sums, a crossing beyond the window, no contrast: per line */
    if (band_fallback) {
      for (int k = 0; k < kLanes; ++k)
        if (group[k] && !fast[k]) out[x0 + k] = refine_line<kMethod>(geometry.line(x0 + k), p, s[k]);
    }
    start = kFar;
    end = -1;
    for (int k = 0; k < kLanes; ++k) {
      start = std::min(start, ((m[k] - h) & pending[k]) | (kFar & ~pending[k]));
      end = std::max(end, (m[k] + h) | ~pending[k]);
    }
  }
}

template <Method kMethod, class Pixel>
void refine_columns(const LineGeometry<Pixel> &geometry, const RefineParams &p, const Pixel level,
                    const LineScan *scan, ProfileSample *out) {
  constexpr int kLanes = BandLanes<Pixel>::kLanes;
  const int width = geometry.image.width;
  if (p.half_window >= 4) {
    for (int x = 0; x < width; x += kLanes)
      refine_column_block_fast<kMethod>(geometry, p, level, scan, out, std::min(x, width - kLanes), x);
    return;
  }
  for (int x = 0; x < width; x += kLanes)
    refine_column_block<kMethod>(geometry, p, level, scan, out, std::min(x, width - kLanes), x);
}

/* Rows: blocks of kRowLanes rows share one finish_lanes() call. */
constexpr int kRowLanes = 32;

template <Method kMethod, class Pixel, int kChunk>
LASERPEAK_VECTOR_CLONES void refine_row_block(const LineGeometry<Pixel> &geometry,
                                              const RefineParams &p, const Pixel level,
                                              const LineScan *scan, ProfileSample *out,
                                              const int y0) {
  const ImageView<Pixel> &image = geometry.image;
  const int n = image.width, h = p.half_window;
  FinishLanes<Pixel, kRowLanes> f;
  for (int k = 0; k < kRowLanes; ++k) {
    const int l = y0 + k;
    f.take[k] = 0;
    if (l >= image.height) continue;
    const LineScan &s = scan[l];
    f.base[k] = image.row(l);
    f.line[k] = l;
    f.m[k] = s.argmax;
    f.peak[k] = int32_t(s.max_value);
    f.lo[k] = 0;
    f.hi[k] = n - 1;
    if (int(s.max_value) <= p.threshold || int(s.max_value) >= p.saturation) {
      out[l] = refine_line<kMethod>(geometry.line(l), p, s); /* NaN, or the plateau walk */
      continue;
    }
    const int lo = std::max(s.argmax - h, 0), hi = std::min(s.argmax + h, n - 1);
    const int c = std::min(lo, n - kChunk); /* chunk [c, c + kChunk) covers the window */
    const ChunkSums sums = sum_row_window<Pixel, kChunk>(f.base[k] + c, lo - c, hi - c, level);
    if (sums.above != s.above || sums.starts != 1) {
      out[l] = refine_line<kMethod>(geometry.line(l), p, s);
      continue;
    }
    f.take[k] = 1;
    f.s0[k] = sums.s0;
    f.s1[k] = int64_t(c) * int64_t(sums.s0) + int64_t(sums.s1);
  }
  finish_lanes<kMethod>(f, 1, n, p, scan, out);
}

template <Method kMethod, class Pixel, int kChunk>
void refine_rows(const LineGeometry<Pixel> &geometry, const RefineParams &p, const Pixel level,
                 const LineScan *scan, ProfileSample *out) {
  for (int y0 = 0; y0 < geometry.image.height; y0 += kRowLanes)
    refine_row_block<kMethod, Pixel, kChunk>(geometry, p, level, scan, out, y0);
}

/* Pass 2 for one method: the SIMD window pass when the frame and window allow it (a band of
 * columns at least one block wide, a row at least one chunk long, h <= kMaxVectorHalfWindow),
 * else the per-line reference. */
template <Method kMethod, class Pixel>
void refine_all(const LineGeometry<Pixel> &geometry, const RefineParams &p, const Pixel level,
                const LineScan *scan, ProfileSample *out, int lines, bool vectorised) {
  const int h = p.half_window;
  int chunk = 32;
  while (chunk < 2 * h + 1) chunk *= 2;
  const bool columns = geometry.columns;
  if (!vectorised || h > kMaxVectorHalfWindow ||
      (columns ? lines < BandLanes<Pixel>::kLanes : geometry.length < chunk)) {
    refine_lines_reference<kMethod>(geometry, p, scan, out, lines);
  } else if (columns) {
    refine_columns<kMethod>(geometry, p, level, scan, out);
  } else if (chunk == 32) {
    refine_rows<kMethod, Pixel, 32>(geometry, p, level, scan, out);
  } else if (chunk == 64) {
    refine_rows<kMethod, Pixel, 64>(geometry, p, level, scan, out);
  } else if (chunk == 128) {
    refine_rows<kMethod, Pixel, 128>(geometry, p, level, scan, out);
  } else {
    refine_rows<kMethod, Pixel, 256>(geometry, p, level, scan, out);
  }
}

template <class Pixel>
std::vector<Pixel> &threshold_scratch(std::vector<uint8_t> &s8, std::vector<uint16_t> &s16);
template <>
std::vector<uint8_t> &threshold_scratch<uint8_t>(std::vector<uint8_t> &s8,
                                                 std::vector<uint16_t> &) {
  return s8;
}
template <>
std::vector<uint16_t> &threshold_scratch<uint16_t>(std::vector<uint8_t> &,
                                                   std::vector<uint16_t> &s16) {
  return s16;
}

}  // namespace

/* ------------------------------------------------------------------------------------------ */

/* The k-th smallest value (0-based) of a histogram. */
static int histogram_select(const uint32_t *histogram, int bins, size_t k) {
  size_t cumulative = 0;
  for (int v = 0; v < bins; ++v) {
    cumulative += histogram[v];
    if (cumulative > k) return v;
  }
  return bins - 1;
}

template <class Pixel>
uint32_t automatic_threshold(const ImageView<Pixel> &image, const ColumnRange *ranges, double k,
                             std::vector<Pixel> *scratch) {
  const int step_y = std::max(1, image.height / 64), step_x = std::max(1, image.width / 64);
  size_t count = 0;
  uint32_t median, mad;
  auto sampled = [&](int x, int y) { return !ranges || (y >= ranges[x].first && y <= ranges[x].last); };
  if constexpr (sizeof(Pixel) == 1) {
    /* 8 bit: median and MAD from a 256-bin histogram filled straight from the subsample (same
     * definition as nth_element on the sample values). */
    uint32_t histogram[256] = {0}, deviations[256] = {0};
    for (int y = step_y / 2; y < image.height; y += step_y) {
      const Pixel *row = image.row(y);
      if (!ranges) {
        for (int x = step_x / 2; x < image.width; x += step_x) ++histogram[row[x]];
        count += size_t((image.width - 1 - step_x / 2) / step_x + 1);
        continue;
      }
      for (int x = step_x / 2; x < image.width; x += step_x) {
        if (!sampled(x, y)) continue;
        ++histogram[row[x]];
        ++count;
      }
    }
    if (count == 0) return full_scale<Pixel>();
    const size_t mid = count / 2;
    median = uint32_t(histogram_select(histogram, 256, mid));
    for (int v = 0; v < 256; ++v) deviations[std::abs(v - int(median))] += histogram[v];
    mad = uint32_t(histogram_select(deviations, 256, mid));
  } else {
    std::vector<Pixel> &values = *scratch;
    values.resize(size_t((image.height + step_y - 1) / step_y) *
                  size_t((image.width + step_x - 1) / step_x));
    for (int y = step_y / 2; y < image.height; y += step_y) {
      const Pixel *row = image.row(y);
      for (int x = step_x / 2; x < image.width; x += step_x)
        if (sampled(x, y)) values[count++] = row[x];
    }
    if (count == 0) return full_scale<Pixel>();
    const size_t mid = count / 2;
    const auto begin = values.begin(), end = values.begin() + ptrdiff_t(count);
    std::nth_element(begin, begin + ptrdiff_t(mid), end);
    median = values[mid];
    for (auto it = begin; it != end; ++it)
      *it = Pixel(*it > median ? *it - median : median - *it);
    std::nth_element(begin, begin + ptrdiff_t(mid), end);
    mad = values[mid];
  }
  const double sigma = std::max(kMadToSigma * double(mad), 1.0);
  const double level = std::floor(double(median) + k * sigma);
  return uint32_t(std::clamp(level, 0.0, double(full_scale<Pixel>())));
}

template <class Pixel>
uint32_t PeakDetector::detect(const ImageView<Pixel> &image, const DetectorSettings &settings,
                              const ColumnRange *ranges, ProfileSample *out,
                              Implementation implementation) {
  const bool columns = settings.axis == Axis::Columns;
  if (!columns) ranges = nullptr;
  const int lines = columns ? image.width : image.height;
  const int length = columns ? image.height : image.width;
  if (lines <= 0 || length <= 0) return 0;

  const uint32_t threshold =
      settings.threshold < 0
          ? automatic_threshold(image, ranges, settings.threshold_k,
                                &threshold_scratch<Pixel>(threshold_scratch8_,
                                                          threshold_scratch16_))
          : uint32_t(std::clamp(std::floor(settings.threshold), 0.0, double(full_scale<Pixel>())));
  const Pixel level = Pixel(std::min(threshold, full_scale<Pixel>()));
  const bool first_last = settings.policy != PeakPolicy::Strongest;
  const bool moments = settings.method == Method::WeightedAverage;
  const bool vectorised = implementation == Implementation::Vectorised;

  /* Valid part of every line. */
  auto valid_range = [&](int line, int *lo, int *hi) {
    *lo = 0;
    *hi = length - 1;
    if (ranges) {
      *lo = std::clamp(int(ranges[line].first), 0, length);
      *hi = std::clamp(int(ranges[line].last), -1, length - 1);
    }
  };

  /* ---- pass 1 ---- */
  scan_.resize(size_t(lines));
  bool scanned = false;
  if (vectorised && columns) {
    if (ranges) {
      range_first_.resize(size_t(lines));
      range_last_.resize(size_t(lines));
      for (int l = 0; l < lines; ++l) {
        int lo, hi;
        valid_range(l, &lo, &hi);
        const bool empty = lo > hi;
        range_first_[size_t(l)] = empty ? kNoIndex : uint16_t(lo);
        range_last_[size_t(l)] = empty ? 0 : uint16_t(hi);
      }
    }
    const uint16_t *rf = range_first_.data(), *rl = range_last_.data();
    LineScan *s = scan_.data();
    using T = std::true_type;
    using F = std::false_type;
    auto run = [&](auto r, auto fl, auto mo) {
      return scan_columns_vectorised<Pixel, decltype(r)::value, decltype(fl)::value,
                                     decltype(mo)::value>(image, level, rf, rl, s);
    };
    if (ranges) {
      if (first_last) scanned = moments ? run(T{}, T{}, T{}) : run(T{}, T{}, F{});
      else scanned = moments ? run(T{}, F{}, T{}) : run(T{}, F{}, F{});
    } else {
      if (first_last) scanned = moments ? run(F{}, T{}, T{}) : run(F{}, T{}, F{});
      else scanned = moments ? run(F{}, F{}, T{}) : run(F{}, F{}, F{});
    }
  } else if (vectorised) {
    for (int l = 0; l < lines; ++l) {
      const Pixel *row = image.row(l);
      LineScan &s = scan_[size_t(l)];
      if (first_last) {
        s = moments ? scan_row_vectorised<Pixel, true, true>(row, length, level)
                    : scan_row_vectorised<Pixel, true, false>(row, length, level);
      } else {
        s = moments ? scan_row_vectorised<Pixel, false, true>(row, length, level)
                    : scan_row_vectorised<Pixel, false, false>(row, length, level);
      }
    }
    scanned = true;
  }
  if (!scanned) { /* the reference, or a frame narrower than one strip of columns */
    for (int l = 0; l < lines; ++l) {
      int lo, hi;
      valid_range(l, &lo, &hi);
      const Pixel *start = columns ? image.data + l : image.row(l);
      const ptrdiff_t step = columns ? ptrdiff_t(image.stride) : 1;
      scan_[size_t(l)] = scan_line_reference(start, step, lo, hi, threshold, first_last, moments);
    }
  }

  RefineParams params;
  params.policy = settings.policy;
  params.half_window = std::max(1, settings.half_window);
  params.threshold = int(threshold);
  params.saturation = settings.saturation > 0
                          ? int(std::min(uint32_t(settings.saturation), full_scale<Pixel>()))
                          : int(full_scale<Pixel>());
  params.min_width = settings.min_width;
  params.max_width = settings.max_width;

  /* ---- pass 2 ---- */
  const LineGeometry<Pixel> geometry{image, columns, length, ranges};
  const LineScan *scan = scan_.data();
  switch (settings.method) {
    case Method::WeightedAverage:
      refine_all<Method::WeightedAverage>(geometry, params, level, scan, out, lines, vectorised);
      break;
    case Method::WindowCentroid:
      refine_all<Method::WindowCentroid>(geometry, params, level, scan, out, lines, vectorised);
      break;
    case Method::Gaussian:
      refine_all<Method::Gaussian>(geometry, params, level, scan, out, lines, vectorised);
      break;
    case Method::Parabolic:
      refine_all<Method::Parabolic>(geometry, params, level, scan, out, lines, vectorised);
      break;
    case Method::BlaisRioux:
    default:
      refine_all<Method::BlaisRioux>(geometry, params, level, scan, out, lines, vectorised);
      break;
  }
  fill_gaps(out, lines, settings.max_gap, settings.wrap);
  return threshold;
}

/* ------------------------------------------------------------------------------------------ */

void fill_gaps(ProfileSample *samples, int count, int max_gap, bool wrap) {
  if (max_gap <= 0 || count < 3) return;
  auto measured = [&](int i) { return std::isfinite(samples[i].position); };
  auto fill = [&](int from, int to, int run) { /* from, to measured; `run` samples between */
    const ProfileSample &a = samples[from], &b = samples[to];
    for (int k = 1; k <= run; ++k) {
      const float t = float(k) / float(run + 1);
      ProfileSample &s = samples[(from + k) % count];
      s.position = a.position + t * (b.position - a.position);
      s.strength = a.strength + t * (b.strength - a.strength);
      s.width = a.width + t * (b.width - a.width);
      s.flags = laser3d::kFlagInterpolated;
    }
  };
  if (!wrap) {
    int i = 0;
    while (i < count) {
      if (measured(i)) {
        ++i;
        continue;
      }
      const int begin = i;
      while (i < count && !measured(i)) ++i;
      const int run = i - begin;
      if (begin > 0 && i < count && run <= max_gap) fill(begin - 1, i, run);
    }
    return;
  }
  int start = -1;
  for (int i = 0; i < count && start < 0; ++i)
    if (measured(i)) start = i;
  if (start < 0) return;
  int i = start, visited = 0;
  while (visited < count) {
    int j = (i + 1) % count, run = 0;
    while (!measured(j) && run < count) {
      j = (j + 1) % count;
      ++run;
    }
    if (run > 0 && run <= max_gap && j != i) fill(i, j, run);
    visited += run + 1;
    i = j;
  }
}

template <class Pixel>
LASERPEAK_VECTOR_CLONES void subtract_background(const ImageView<Pixel> &a,
                                                 const ImageView<Pixel> &b, Pixel *out) {
  /* Sizes in locals: 8-bit stores may alias anything, so a.width re-read from memory after
   * every store would stop the vectoriser. */
  const int width = a.width, height = a.height;
  for (int y = 0; y < height; ++y) {
    const Pixel *__restrict ra = a.row(y);
    const Pixel *__restrict rb = b.row(y);
    Pixel *__restrict ro = out + size_t(y) * size_t(width);
    for (int x = 0; x < width; ++x) ro[x] = ra[x] > rb[x] ? Pixel(ra[x] - rb[x]) : Pixel(0);
  }
}

GaussianKernel::GaussianKernel(double sigma) {
  radius = std::max(1, int(std::ceil(3.0 * sigma)));
  std::vector<double> g(size_t(2 * radius + 1));
  double total = 0;
  for (int k = -radius; k <= radius; ++k) {
    g[size_t(k + radius)] = std::exp(-0.5 * k * k / (sigma * sigma));
    total += g[size_t(k + radius)];
  }
  weights.resize(g.size());
  uint32_t sum = 0;
  for (size_t k = 0; k < g.size(); ++k) {
    weights[k] = uint32_t(std::lround(16384.0 * g[k] / total));
    sum += weights[k];
  }
  weights[size_t(radius)] += 16384u - sum; /* exact unit gain */
}

namespace {

/* One output span of the blur: out[j] = (sum_k weights[k] taps[k][x0 + j] + 2^13) >> 14 for
 * j < kSpan, the kSpan 32-bit sums held in vector registers while the taps stream past (the
 * taps are rows for the vertical blur, shifted views of a padded row for the horizontal one). */
constexpr int kBlurSpan = 32;

template <class Pixel>
LASERPEAK_INLINE void blur_span(const Pixel *const *taps, const uint32_t *weights, int count, int x0,
                      Pixel *__restrict out) {
  uint32_t acc[kBlurSpan] = {};
  for (int k = 0; k < count; ++k) {
    const Pixel *__restrict src = taps[k] + x0;
    const uint32_t weight = weights[k];
    for (int j = 0; j < kBlurSpan; ++j) acc[j] += weight * src[j];
  }
  for (int j = 0; j < kBlurSpan; ++j) out[x0 + j] = Pixel((acc[j] + 8192u) >> 14);
}

/* The blur of one output line of `width` samples from `count` taps (the last span overlaps its
 * neighbour when width is not a multiple of kBlurSpan). */
template <class Pixel>
LASERPEAK_VECTOR_CLONES void blur_line(const Pixel *const *taps, const uint32_t *weights,
                                       int count, int width, Pixel *__restrict out) {
  if (width >= kBlurSpan) {
    for (int x = 0; x < width; x += kBlurSpan)
      blur_span(taps, weights, count, std::min(x, width - kBlurSpan), out);
    return;
  }
  for (int x = 0; x < width; ++x) {
    uint32_t acc = 0;
    for (int k = 0; k < count; ++k) acc += weights[k] * taps[k][x];
    out[x] = Pixel((acc + 8192u) >> 14);
  }
}

}  // namespace

template <class Pixel>
void blur_along_axis(const ImageView<Pixel> &in, Axis axis, const GaussianKernel &kernel,
                     Pixel *out, std::vector<Pixel> *scratch) {
  const int w = in.width, h = in.height, r = kernel.radius, taps = 2 * r + 1;
  const uint32_t *weights = kernel.weights.data();
  std::vector<const Pixel *> tap(static_cast<size_t>(taps));
  if (axis == Axis::Columns) {
    /* Vertical: taps are the 2r + 1 source rows around y (edges replicated), SIMD across x. */
    for (int y = 0; y < h; ++y) {
      for (int k = 0; k < taps; ++k) tap[size_t(k)] = in.row(std::clamp(y + k - r, 0, h - 1));
      blur_line(tap.data(), weights, taps, w, out + size_t(y) * size_t(w));
    }
    return;
  }
  /* Horizontal: the row copied once with r replicated samples at each end, taps are views of
   * it shifted by k, SIMD along x. */
  scratch->resize(size_t(w + 2 * r));
  Pixel *padded = scratch->data();
  for (int k = 0; k < taps; ++k) tap[size_t(k)] = padded + k;
  for (int y = 0; y < h; ++y) {
    const Pixel *src = in.row(y);
    std::fill(padded, padded + r, src[0]);
    std::memcpy(padded + r, src, size_t(w) * sizeof(Pixel));
    std::fill(padded + r + w, padded + 2 * r + w, src[w - 1]);
    blur_line(tap.data(), weights, taps, w, out + size_t(y) * size_t(w));
  }
}

template <class Pixel>
LASERPEAK_VECTOR_CLONES uint64_t frame_sum(const ImageView<Pixel> &image) {
  const int width = image.width, height = image.height;
  uint64_t total = 0;
  for (int y = 0; y < height; ++y) {
    const Pixel *__restrict row = image.row(y);
    if constexpr (sizeof(Pixel) == 1) {
      /* 16-bit partial sums over blocks of 256 pixels cannot overflow (256 x 255 < 65536)
       * and vectorise at 16/32 pixels per instruction. */
      int x = 0;
      for (; x < width; x += 256) {
        const int end = std::min(width, x + 256);
        uint16_t block = 0;
        for (int i = x; i < end; ++i) block = uint16_t(block + row[i]);
        total += block;
      }
    } else {
      uint64_t sum = 0;
      for (int x = 0; x < width; ++x) sum += row[x];
      total += sum;
    }
  }
  return total;
}

#define LASERPEAK_INSTANTIATE(Pixel)                                                           \
  template uint32_t automatic_threshold<Pixel>(const ImageView<Pixel> &, const ColumnRange *,  \
                                               double, std::vector<Pixel> *);                  \
  template uint32_t PeakDetector::detect<Pixel>(const ImageView<Pixel> &,                      \
                                                const DetectorSettings &, const ColumnRange *, \
                                                ProfileSample *, Implementation);              \
  template void subtract_background<Pixel>(const ImageView<Pixel> &, const ImageView<Pixel> &, \
                                           Pixel *);                                           \
  template void blur_along_axis<Pixel>(const ImageView<Pixel> &, Axis, const GaussianKernel &, \
                                       Pixel *, std::vector<Pixel> *);                         \
  template uint64_t frame_sum<Pixel>(const ImageView<Pixel> &);

LASERPEAK_INSTANTIATE(uint8_t)
LASERPEAK_INSTANTIATE(uint16_t)

}  // namespace laserpeak
