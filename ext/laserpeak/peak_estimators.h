// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laserpeak kernels, internal: the sub-pixel estimators of peak_detect.h (weighted average,
 * window centroid, Gaussian and parabolic 3-point fits, Blais-Rioux) and the per-line scalar
 * refinement around the chosen peak that every line of Implementation::Reference, and every
 * line the SIMD window pass cannot finish, goes through. The vectorised paths reproduce these
 * expressions exactly (bit-identical profiles): this is the code to read first.
 */
#pragma once

#include "peak_kernel_config.h"

namespace laserpeak::detail {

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
    case PeakPolicy::Nearest: /* the strongest first; follow_continuity() may choose another */
    default: chosen = segment_containing(line, scan.argmax, p.threshold, true); break;
  }
  const bool ambiguous = scan.above > chosen.above;
  ProfileSample measured = sample;
  bool ok = measure<kMethod>(line, chosen.peak, p, scan, &measured);
  if (!ok && ambiguous) {
    /* The policy's stripe failed the gating: try the others in policy order (rare path). */
    std::vector<Segment> segments = all_segments(line, p.threshold);
    if (p.policy == PeakPolicy::Last) std::reverse(segments.begin(), segments.end());
    if (p.policy == PeakPolicy::Strongest || p.policy == PeakPolicy::Nearest)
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

}  // namespace laserpeak::detail
