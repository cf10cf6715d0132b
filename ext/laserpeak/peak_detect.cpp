// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "peak_detect.h"

#include "peak_estimators.h"
#include "peak_kernel_config.h"
#include "peak_scan.h"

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
    case PeakPolicy::Nearest: return "nearest";
  }
  return "strongest";
}

namespace detail {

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

/* The lane state of one block of columns in refine_column_block_fast: per lane its maximum's
 * row m, value and above-threshold count, valid rows, and the masks (0 / -1) of the lanes still
 * pending, in the current band (`group`) and finished in SIMD (`fast`). Lane arrays, 32-bit
 * masks and plain integer arithmetic: every lane loop of the stages vectorises; the scalar
 * fallbacks run only when some lane needs them. */
template <class Pixel>
struct FastBlock {
  using Lanes = FastLanes<Pixel>;
  static constexpr int kLanes = Lanes::kLanes;
  static constexpr int32_t kFar = std::numeric_limits<int32_t>::max();
  Lanes lanes;
  int32_t m[kLanes], peak[kLanes], above[kLanes], lane_lo[kLanes], lane_hi[kLanes];
  int32_t pending[kLanes], group[kLanes], fast[kLanes];
  int32_t quads[kLanes]; /* the four background samples' sum, per band */
  int32_t start = kFar, end = -1; /* rows of the next band */
};

/* Stage 1: the block's lanes, and the lines that take refine_line() at once (nothing above
 * the threshold, saturated, the window or its background outside the valid rows). */
template <Method kMethod, class Pixel>
LASERPEAK_INLINE void fast_block_setup(const LineGeometry<Pixel> &geometry, const RefineParams &p,
                                       const LineScan *s, ProfileSample *out, const int x0,
                                       const int first_lane, FastBlock<Pixel> &b) {
  constexpr int kLanes = FastBlock<Pixel>::kLanes;
  const int32_t h = p.half_window, n = geometry.length;
  const int32_t threshold = p.threshold, saturation = p.saturation;
  if (const ColumnRange *ranges = geometry.ranges) {
    for (int k = 0; k < kLanes; ++k) {
      b.lane_lo[k] = std::clamp(int32_t(ranges[x0 + k].first), 0, n);
      b.lane_hi[k] = std::clamp(int32_t(ranges[x0 + k].last), -1, n - 1);
    }
  } else {
    for (int k = 0; k < kLanes; ++k) {
      b.lane_lo[k] = 0;
      b.lane_hi[k] = n - 1;
    }
  }
  for (int k = 0; k < kLanes; ++k) {
    b.m[k] = s[k].argmax;
    b.peak[k] = int32_t(s[k].max_value);
    b.above[k] = int32_t(s[k].above);
  }
  int32_t fallback = 0;
  for (int k = 0; k < kLanes; ++k) {
    /* something above the threshold, unsaturated, the window and background inside */
    const int32_t todo = -int32_t(k >= first_lane);
    b.pending[k] = todo & -int32_t((b.peak[k] > threshold) & (b.peak[k] < saturation) &
                                   (b.m[k] - h >= b.lane_lo[k]) & (b.m[k] + h <= b.lane_hi[k]));
    b.start = std::min(b.start, ((b.m[k] - h) & b.pending[k]) | (b.kFar & ~b.pending[k]));
    b.end = std::max(b.end, (b.m[k] + h) | ~b.pending[k]);
    fallback |= todo & ~b.pending[k];
  }
  if (fallback) {
    for (int k = first_lane; k < kLanes; ++k)
      if (!b.pending[k]) out[x0 + k] = refine_line<kMethod>(geometry.line(x0 + k), p, s[k]);
  }
}

/* Stage 2: the lanes of the next band: all pending ones when one band of kBlockRows rows holds
 * every window, else those whose window ends within kBlockRows rows of the first start. */
template <class Pixel>
LASERPEAK_INLINE void select_band(const int32_t h, FastBlock<Pixel> &b) {
  constexpr int kLanes = FastBlock<Pixel>::kLanes;
  constexpr Pixel kNone = std::numeric_limits<Pixel>::max();
  if (b.end - b.start < kBlockRows) { /* the common case: one band holds every window */
    for (int k = 0; k < kLanes; ++k) b.group[k] = b.pending[k];
  } else { /* the windows ending within kBlockRows rows of the first start */
    b.end = b.start;
    for (int k = 0; k < kLanes; ++k) {
      b.group[k] = b.pending[k] & -int32_t(b.m[k] + h - b.start < kBlockRows);
      b.end = std::max(b.end, (b.m[k] + h) | ~b.group[k]);
    }
  }
  for (int k = 0; k < kLanes; ++k) {
    b.lanes.lo[k] = b.group[k] ? Pixel(b.m[k] - h - b.start) : kNone;
    b.lanes.span[k] = b.group[k] ? Pixel(2 * h) : Pixel(0);
    b.pending[k] = b.pending[k] & ~b.group[k];
  }
}

/* Stage 3 (after walk 1): background_around()'s two samples at each end of the window, and the
 * lanes whose window holds the line's only stripe with positive contrast: their half-maximum
 * level for walk 2. */
template <Method kMethod, class Pixel>
LASERPEAK_INLINE void fast_lanes_and_levels(const Pixel *band, const ptrdiff_t stride,
                                            const int rows, const int32_t h,
                                            const uint32_t max_s0, FastBlock<Pixel> &b) {
  constexpr int kLanes = FastBlock<Pixel>::kLanes;
  constexpr bool kMoments = kMethod == Method::WindowCentroid;
  for (int k = 0; k < kLanes; ++k) {
    b.quads[k] = 0;
    if (!b.group[k]) continue;
    const Pixel *c = band + k + ptrdiff_t(b.lanes.lo[k]) * stride;
    b.quads[k] = int32_t(c[0]) + int32_t(c[stride]) + int32_t(c[(2 * h - 1) * stride]) +
                 int32_t(c[2 * h * stride]);
  }
  for (int k = 0; k < kLanes; ++k) {
    const int32_t count = rows - int32_t(b.lanes.not_above[k]);
    const int32_t holes = int32_t(b.lanes.last[k]) - int32_t(b.lanes.first[k]) + 1 - count;
    /* b < peak <=> 4 b < 4 peak: positive contrast */
    const int32_t quad = b.quads[k], peak4 = 4 * b.peak[k];
    int32_t take = b.group[k] & -int32_t((count == b.above[k]) & (holes < kStripeMergeDistance) &
                                         (quad < peak4));
    if constexpr (kMoments) take &= -int32_t(uint32_t(b.lanes.s0[k]) <= max_s0);
    b.fast[k] = take;
    /* ceil((quad + 4 peak) / 8) <= peak: fits the pixel */
    b.lanes.level[k] = Pixel(((quad + peak4 + 7) >> 3) & take);
  }
}

/* Stage 4 (after walk 2): measure()'s arithmetic for the fast lanes, all lanes at once (same
 * expressions: bit-identical), width gating, stores; the other lanes of the band take
 * refine_line() (several stripes, wrapped sums, a crossing beyond the window, no contrast). */
template <Method kMethod, class Pixel>
LASERPEAK_INLINE void finish_fast_band(const LineGeometry<Pixel> &geometry, const RefineParams &p,
                                       const LineScan *s, ProfileSample *out, const int x0,
                                       const Pixel *band, const ptrdiff_t stride, const int rows,
                                       FastBlock<Pixel> &b) {
  using Sum = typename FastLanes<Pixel>::Sum;
  using SignedSum = std::make_signed_t<Sum>;
  constexpr int kLanes = FastBlock<Pixel>::kLanes;
  constexpr bool kMoments = kMethod == Method::WindowCentroid;
  constexpr Pixel kNone = std::numeric_limits<Pixel>::max();
  const int32_t start = b.start;
  int32_t fast_count = 0, band_fallback = 0;
  /* fast lanes need both crossings inside the window */
  for (int k = 0; k < kLanes; ++k) {
    b.fast[k] &= -int32_t((b.lanes.left_next[k] != 0) & (b.lanes.right[k] != kNone));
    fast_count -= b.fast[k];
    band_fallback |= b.group[k] & ~b.fast[k];
  }
  /* the samples on both sides of the two crossings (g_r*, g_r*+1, g_r**-1, g_r**) */
  int32_t left_row[kLanes], right_row[kLanes], left_g0[kLanes], left_g1[kLanes],
      right_g0[kLanes], right_g1[kLanes];
  for (int k = 0; k < kLanes; ++k) {
    left_row[k] = right_row[k] = 1;
    left_g0[k] = right_g1[k] = 0;
    left_g1[k] = right_g0[k] = 1;
    if (!b.fast[k]) continue;
    const Pixel *l = band + k + ptrdiff_t(b.lanes.left_next[k]) * stride;
    const Pixel *r = band + k + ptrdiff_t(b.lanes.right[k]) * stride;
    left_row[k] = b.lanes.left_next[k];
    right_row[k] = b.lanes.right[k];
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
      if (!b.fast[k]) continue;
      const Line<Pixel> line = geometry.line(x0 + k);
      if constexpr (kMethod == Method::Gaussian || kMethod == Method::Parabolic)
        position[k] = three_point(line, b.m[k], kMethod, 0.25 * b.quads[k]);
      else if constexpr (kMethod == Method::BlaisRioux)
        position[k] = blais_rioux(line, b.m[k]);
      else
        position[k] = centroid_position(int64_t(s[k].moment0), int64_t(s[k].moment1), b.m[k]);
    }
  }
  /* rejected by the width gating: NaN without flags, as refine_line() */
  float out_position[kLanes], out_strength[kLanes], out_width[kLanes];
  double width_exact[kLanes];
  for (int k = 0; k < kLanes; ++k) {
    const double background = 0.25 * b.quads[k];
    const double strength = b.peak[k] - background;
    const double half = background + 0.5 * strength;
    /* full_width_half_max(): i - 1 = r*, j = r** - 1; the runs g_r*+1 - g_r* and
     * g_r**-1 - g_r** are > 0 on fast lanes, 1 elsewhere (nothing divides by zero) */
    const int32_t left_i = start + left_row[k] - 1, right_j = start + right_row[k] - 1;
    const double left = left_i + (half - left_g0[k]) / double(left_g1[k] - left_g0[k]);
    const double right = right_j + (right_g0[k] - half) / double(right_g0[k] - right_g1[k]);
    const double width = right - left;
    double pos;
    if constexpr (kMoments) {
      const Sum s0 = b.lanes.s0[k];
      const SignedSum centred =
          SignedSum(Sum(uint32_t(rows - (b.m[k] - start)) * s0 - b.lanes.prefix[k]));
      const double s1 = double(b.m[k]) * double(s0) + double(centred); /* exact integers */
      /* s0 >= peak - T > 0 on fast lanes; elsewhere s0 | 1 keeps the division finite */
      pos = s1 / double(int32_t(s0) | (~b.fast[k] & 1));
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
      if (b.fast[k]) out[x0 + k] = ProfileSample{out_position[k], out_strength[k], out_width[k], 0u};
  }
  if (band_fallback) {
    for (int k = 0; k < kLanes; ++k)
      if (b.group[k] && !b.fast[k]) out[x0 + k] = refine_line<kMethod>(geometry.line(x0 + k), p, s[k]);
  }
}

/* The block of columns [x0, x0 + kLanes) (lanes below x - x0 belong to the previous block):
 * the stages above, band after band until no lane is pending. */
template <Method kMethod, class Pixel>
LASERPEAK_VECTOR_CLONES void refine_column_block_fast(const LineGeometry<Pixel> &geometry,
                                                      const RefineParams &p, const Pixel level,
                                                      const LineScan *scan, ProfileSample *out,
                                                      const int x0, const int x) {
  using Sum = typename FastLanes<Pixel>::Sum;
  using SignedSum = std::make_signed_t<Sum>;
  constexpr int kLanes = FastBlock<Pixel>::kLanes;
  constexpr bool kMoments = kMethod == Method::WindowCentroid;
  const int32_t h = p.half_window;
  /* h s0 <= max <=> s0 <= max / h: |sum (i - m) w| fits the signed lane sum */
  const uint32_t max_s0 = uint32_t(std::numeric_limits<SignedSum>::max()) / uint32_t(h);
  const ImageView<Pixel> &image = geometry.image;
  const ptrdiff_t stride = ptrdiff_t(image.stride);
  const LineScan *s = scan + x0;
  FastBlock<Pixel> b;
  fast_block_setup<kMethod>(geometry, p, s, out, x0, x - x0, b);
  while (b.end >= b.start) {
    select_band(h, b);
    const int rows = b.end - b.start + 1;
    const Pixel *band = image.row(b.start) + x0;
    walk_band<Pixel, kMoments>(band, image.stride, rows, level, &b.lanes); /* walk 1 */
    fast_lanes_and_levels<kMethod>(band, stride, rows, h, max_s0, b);
    walk_band_crossings<Pixel>(band, image.stride, rows, Pixel(h), &b.lanes); /* walk 2 */
    finish_fast_band<kMethod>(geometry, p, s, out, x0, band, stride, rows, b);
    b.start = b.kFar;
    b.end = -1;
    for (int k = 0; k < kLanes; ++k) {
      b.start = std::min(b.start, ((b.m[k] - h) & b.pending[k]) | (b.kFar & ~b.pending[k]));
      b.end = std::max(b.end, (b.m[k] + h) | ~b.pending[k]);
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

/* ---------------------------------------------------------------------------------------------
 * peak=nearest: the stripe that continues the line. Pass 2 chose the strongest stripe of every
 * line; a line where several stripes competed (kFlagAmbiguous) has every stripe measured as a
 * candidate. The line is then followed twice, forward and backward: each pass takes, on an
 * ambiguous line, the candidate nearest to the position its track predicts (the last measured
 * sample of the track within kTrackMemory lines) if it continues the track (a step of at most
 * kContinuityPx + its width), else the strongest (a new track). Where the two passes disagree
 * (two surfaces overlap along the profile, e.g. the belt seen beside an object's top), the
 * track of the higher plateau strength (mean of its last kTrackPlateau samples) keeps the line
 * as long as it lasts and the other is the line's alternative, which the stripe-end rules put
 * in place of a cut tail: the profile switches surfaces once, never back and forth.
 * ------------------------------------------------------------------------------------------- */
constexpr int kTrackMemory = 3, kTrackPlateau = 8, kMaxCandidates = 4;

struct Track {
  int last_line = -1000000;
  float last_position = 0;
  float strengths[kTrackPlateau] = {};
  int count = 0;
  void restart() { count = 0; }
  void add(int line, const ProfileSample &s) {
    last_line = line;
    last_position = s.position;
    strengths[count % kTrackPlateau] = s.strength;
    ++count;
  }
  float plateau() const {
    const int n = std::min(count, kTrackPlateau);
    float sum = 0;
    for (int i = 0; i < n; ++i) sum += strengths[i];
    return n > 0 ? sum / float(n) : 0.0f;
  }
};

/* One pass over the lines in direction `dir`: chosen candidate per line (-1: none) and the
 * plateau of its track there. */
void follow_one_way(const std::vector<ProfileSample> &candidates, const std::vector<int32_t> &begin,
                    int lines, int dir, std::vector<int8_t> *choice, std::vector<float> *plateau) {
  Track track;
  for (int step = 0; step < lines; ++step) {
    const int l = dir > 0 ? step : lines - 1 - step;
    const int first = begin[size_t(l)], n = begin[size_t(l) + 1] - first;
    (*choice)[size_t(l)] = -1;
    if (n == 0) continue;
    int pick = 0; /* candidates are stored strongest first */
    const bool predicted = std::abs(l - track.last_line) <= kTrackMemory && track.count > 0;
    if (predicted && n > 1) {
      float best = std::numeric_limits<float>::infinity();
      for (int c = 0; c < n; ++c) {
        const float d = std::fabs(candidates[size_t(first + c)].position - track.last_position);
        if (d < best) {
          best = d;
          pick = c;
        }
      }
    }
    const ProfileSample &s = candidates[size_t(first + pick)];
    if (!predicted || std::fabs(s.position - track.last_position) > kContinuityPx + s.width) track.restart();
    track.add(l, s);
    (*choice)[size_t(l)] = int8_t(pick);
    (*plateau)[size_t(l)] = track.plateau();
  }
}

struct NearestScratch { /* PeakDetector's members */
  std::vector<ProfileSample> &candidates;
  std::vector<int32_t> &begin;
  std::vector<int8_t> &forward, &backward;
  std::vector<float> &forward_plateau, &backward_plateau;
};

template <Method kMethod, class Pixel>
void follow_continuity(const LineGeometry<Pixel> &geometry, const RefineParams &p, const LineScan *scan,
                       ProfileSample *out, ProfileSample *alternatives, int lines, NearestScratch &w) {
  w.candidates.clear();
  w.begin.assign(size_t(lines) + 1, 0);
  for (int l = 0; l < lines; ++l) {
    w.begin[size_t(l)] = int32_t(w.candidates.size());
    alternatives[l] = kNoStripe;
    if (!std::isfinite(out[l].position)) continue;
    if (!(out[l].flags & laser3d::kFlagAmbiguous)) {
      w.candidates.push_back(out[l]);
      continue;
    }
    const Line<Pixel> line = geometry.line(l);
    const size_t first = w.candidates.size();
    for (const Segment &seg : all_segments(line, p.threshold)) {
      ProfileSample m = kNoStripe;
      if (measure<kMethod>(line, seg.peak, p, scan[l], &m)) {
        m.flags |= laser3d::kFlagAmbiguous;
        w.candidates.push_back(m);
      }
    }
    auto from = w.candidates.begin() + std::ptrdiff_t(first);
    std::stable_sort(from, w.candidates.end(),
                     [](const ProfileSample &a, const ProfileSample &b) { return a.strength > b.strength; });
    if (w.candidates.size() - first > size_t(kMaxCandidates)) w.candidates.resize(first + kMaxCandidates);
  }
  w.begin[size_t(lines)] = int32_t(w.candidates.size());
  w.forward.resize(size_t(lines));
  w.backward.resize(size_t(lines));
  w.forward_plateau.assign(size_t(lines), 0.0f);
  w.backward_plateau.assign(size_t(lines), 0.0f);
  follow_one_way(w.candidates, w.begin, lines, +1, &w.forward, &w.forward_plateau);
  follow_one_way(w.candidates, w.begin, lines, -1, &w.backward, &w.backward_plateau);
  for (int l = 0; l < lines; ++l) {
    const int f = w.forward[size_t(l)], b = w.backward[size_t(l)];
    if (f < 0) continue;
    const ProfileSample *c = &w.candidates[size_t(w.begin[size_t(l)])];
    if (f == b) {
      out[l] = c[f];
      continue;
    }
    const bool forward_wins = w.forward_plateau[size_t(l)] >= w.backward_plateau[size_t(l)];
    out[l] = c[forward_wins ? f : b];
    alternatives[l] = c[forward_wins ? b : f];
  }
}

template <class Pixel>
void follow_continuity_for(Method method, const LineGeometry<Pixel> &geometry, const RefineParams &p,
                           const LineScan *scan, ProfileSample *out, ProfileSample *alternatives,
                           int lines, NearestScratch &w) {
  switch (method) {
    case Method::WeightedAverage:
      follow_continuity<Method::WeightedAverage>(geometry, p, scan, out, alternatives, lines, w);
      break;
    case Method::WindowCentroid:
      follow_continuity<Method::WindowCentroid>(geometry, p, scan, out, alternatives, lines, w);
      break;
    case Method::Gaussian:
      follow_continuity<Method::Gaussian>(geometry, p, scan, out, alternatives, lines, w);
      break;
    case Method::Parabolic:
      follow_continuity<Method::Parabolic>(geometry, p, scan, out, alternatives, lines, w);
      break;
    case Method::BlaisRioux:
    default:
      follow_continuity<Method::BlaisRioux>(geometry, p, scan, out, alternatives, lines, w);
      break;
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

}  // namespace detail

using namespace detail;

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
  const bool first_last = settings.policy == PeakPolicy::First || settings.policy == PeakPolicy::Last;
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
  const bool nearest = settings.policy == PeakPolicy::Nearest;
  if (nearest) {
    alternatives_.resize(size_t(lines));
    NearestScratch w{candidates_, candidate_begin_, forward_, backward_, forward_plateau_, backward_plateau_};
    follow_continuity_for(settings.method, geometry, params, scan, out, alternatives_.data(), lines, w);
  }
  split_merged_stripes(out, lines, image, columns, settings, &edge_scratch_);
  locate_stripe_ends(out, lines, settings, nearest ? alternatives_.data() : nullptr, &edge_scratch_);
  fill_gaps(out, lines, settings.max_gap, settings.wrap);
  return threshold;
}

template uint32_t PeakDetector::detect<uint8_t>(const ImageView<uint8_t> &, const DetectorSettings &,
                                                const ColumnRange *, ProfileSample *,
                                                Implementation);
template uint32_t PeakDetector::detect<uint16_t>(const ImageView<uint16_t> &,
                                                 const DetectorSettings &, const ColumnRange *,
                                                 ProfileSample *, Implementation);

}  // namespace laserpeak
