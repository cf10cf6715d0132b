// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laserpeak kernels: the stripe-end rules on a detected profile (peak_detect.h,
 * locate_stripe_ends()). They read and write the profile only (one record per line, a few
 * hundred per frame), never the image, so both implementations of detect() feed them the same
 * records and stay bit-identical.
 *
 * Why: along the profile, the strength of a stripe falls at the end of a lit segment (an object's
 * edge, the end of the laser's or the camera's view) as the lens blur of the stripe's end,
 * P Phi((e - i) / sigma): half the plateau P exactly at the end e, and a blurred tail of a few
 * samples past it that an absolute threshold still detects, at the full height of the surface.
 * Cutting the tail where the strength crosses half of the local plateau puts the end at e to a
 * fraction of a sample, whatever the stripe's brightness. Dim detections far below the stripe
 * (ambient light on a surface the laser does not reach, in the shadow of an object) are taken
 * out by a floor relative to the profile's own stripe level.
 */
#include "peak_detect.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace laserpeak {

namespace {

using laser3d::ProfileSample;

bool measured(const ProfileSample &s) { return std::isfinite(s.position); }

/* The light of the stripe in a line, strength x FWHM (proportional to the area under a
 * Gaussian cross-section): where a slanted stripe ends, a line's brightest sample still sees the
 * lit part beside the end, its sum over the cross-section does not, so the sum crosses half its
 * plateau at the end and the peak past it. */
float light(const ProfileSample &s) { return s.strength * s.width; }

bool continues(const ProfileSample &a, const ProfileSample &b) {
  return std::fabs(a.position - b.position) <= kContinuityPx + 0.5f * (a.width + b.width);
}

/* Median light of samples [from, to] (a stack buffer for the usual short windows). */
float plateau(const ProfileSample *s, int from, int to, std::vector<float> *scratch) {
  constexpr int kStack = 64;
  float stack[kStack];
  const int n = to - from + 1;
  float *v = stack;
  if (n > kStack) {
    scratch->resize(size_t(n));
    v = scratch->data();
  }
  for (int i = 0; i < n; ++i) v[i] = light(s[from + i]);
  std::nth_element(v, v + n / 2, v + n);
  return v[n / 2];
}

/* 1. the floor relative to the profile's stripe level. The 75th percentile is taken over at most
 * about 128 of the measured samples, evenly spaced (the floor is a coarse gate: a few percent in
 * the level do not matter, the selection's cost over a whole profile would). */
/* The quantile q (0..1) of a field over at most about 128 of the measured samples, evenly
 * spaced; NaN without one. */
float profile_quantile(const ProfileSample *s, int count, float ProfileSample::*field, int numerator,
                       int denominator, std::vector<float> *scratch) {
  scratch->resize(size_t(count));
  float *v = scratch->data();
  int valid = 0;
  for (int i = 0; i < count; ++i) {
    v[valid] = s[i].*field;
    valid += measured(s[i]) ? 1 : 0;
  }
  if (valid == 0) return std::numeric_limits<float>::quiet_NaN();
  const int stride = std::max(1, valid / 128);
  int kept = 0;
  for (int k = 0; k < valid; k += stride) v[kept++] = v[k];
  std::nth_element(v, v + (kept * numerator) / denominator, v + kept);
  return v[(kept * numerator) / denominator];
}

void apply_floor(ProfileSample *s, int count, double fraction, std::vector<float> *scratch) {
  const float level = profile_quantile(s, count, &ProfileSample::strength, 3, 4, scratch);
  if (!std::isfinite(level)) return;
  const float floor = float(fraction * double(level));
  for (int i = 0; i < count; ++i)
    if (measured(s[i]) && s[i].strength < floor)
      s[i] = ProfileSample{std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f, 0u};
}

/* Where the strength crosses `level` past the last sample `k` at or above it: the next sample's
 * strength (0 when it was not measured), linearly; a jump to another surface without a fall is
 * half-way. */
double crossing_offset(const ProfileSample &last, const ProfileSample *next, bool jump, float level) {
  if (jump) return 0.5;
  const double g1 = next ? double(light(*next)) : 0.0;
  const double g0 = light(last);
  return g0 > g1 ? (g0 - double(level)) / (g0 - g1) : 0.5;
}

struct Span {
  int begin, end;
};

/* position = p0 + slope (line - l0), least squares over the lines of `lines` */
struct Track {
  double l0 = 0, p0 = 0, slope = 0, strength = 0, width = 0;
  bool valid = false;
  double at(double line) const { return p0 + slope * (line - l0); }
};

/* The track of the clean samples from line `start` walking in `dir` (at most `window` of them,
 * while they continue each other). */
Track fit_track(const ProfileSample *s, int count, int start, int dir, int window,
                std::vector<float> *scratch) {
  Track t;
  double sl = 0, sp = 0, sll = 0, slp = 0;
  int n = 0, last = -1;
  scratch->clear();
  std::vector<float> widths;
  for (int l = start; l >= 0 && l < count && n < window; l += dir) {
    if (!measured(s[l]) || (last >= 0 && !continues(s[last], s[l]))) break;
    sl += l;
    sp += s[l].position;
    sll += double(l) * l;
    slp += double(l) * s[l].position;
    scratch->push_back(s[l].strength);
    widths.push_back(s[l].width);
    last = l;
    ++n;
  }
  if (n < kMergeTrackMin) return t;
  const double den = n * sll - sl * sl;
  if (!(den > 0)) return t;
  t.slope = (n * slp - sl * sp) / den;
  t.l0 = sl / n;
  t.p0 = sp / n;
  std::nth_element(scratch->begin(), scratch->begin() + n / 2, scratch->end());
  t.strength = (*scratch)[size_t(n / 2)];
  std::nth_element(widths.begin(), widths.begin() + n / 2, widths.end());
  t.width = widths[size_t(n / 2)];
  t.valid = true;
  return t;
}

/* A dip inside a segment at k: a local minimum of the light below min_relative_strength x the
 * plateaus on both sides (medians of the plateau_window samples each side; checked only where
 * the light is below that fraction of the samples two and four away on both sides, cheaply). */
bool is_dip(const ProfileSample *s, Span seg, int k, const DetectorSettings &settings, std::vector<float> *scratch) {
  const float c = float(settings.min_relative_strength), g = light(s[k]);
  if (!settings.part_edges || k - 4 < seg.begin || k + 4 > seg.end) return false;
  if (!(g <= light(s[k - 1]) && g <= light(s[k + 1]))) return false;
  if (!(g < c * std::max(light(s[k - 2]), light(s[k - 4])) && g < c * std::max(light(s[k + 2]), light(s[k + 4]))))
    return false;
  const int window = std::max(1, settings.plateau_window);
  const float left = plateau(s, std::max(seg.begin, k - window), k - 1, scratch);
  const float right = plateau(s, k + 1, std::min(seg.end, k + window), scratch);
  return g < c * std::min(left, right);
}

/* 3. one segment [b, e]: the tails cut and the ends written */
void trim_segment(ProfileSample *s, int count, Span seg, const DetectorSettings &settings,
                  const ProfileSample *alternatives, std::vector<float> *scratch) {
  const int window = std::max(1, settings.plateau_window);
  const double c = settings.min_relative_strength;
  const int b = seg.begin, e = seg.end;
  const float level_high = float(c * plateau(s, std::max(b, e - window + 1), e, scratch));
  const float level_low = float(c * plateau(s, b, std::min(e, b + window - 1), scratch));
  /* an end the merge rule located at a corner (split_merged_stripes()) stays */
  const bool high_set = s[e].flags & laser3d::kFlagEdgeHigh, low_set = s[b].flags & laser3d::kFlagEdgeLow;
  int hi = e;
  while (!high_set && hi > b && light(s[hi]) < level_high) --hi;
  int lo = b;
  while (!low_set && lo < hi && light(s[lo]) < level_low) ++lo;
  /* the high end: an edge unless the segment runs into the image border untrimmed */
  uint32_t high_flags = 0, low_flags = 0;
  if (!high_set && (hi < e || e < count - 1)) {
    const bool tail = hi < e;
    const bool jump = !tail && e + 1 < count && measured(s[e + 1]);
    const double offset = crossing_offset(s[hi], tail ? &s[hi + 1] : nullptr, jump, level_high);
    high_flags = laser3d::kFlagEdgeHigh | (laser3d::encode_edge_offset(offset) << laser3d::kEdgeOffsetHighShift);
  }
  if (!low_set && (lo > b || b > 0)) {
    const bool tail = lo > b;
    const bool jump = !tail && b > 0 && measured(s[b - 1]);
    const double offset = crossing_offset(s[lo], tail ? &s[lo - 1] : nullptr, jump, level_low);
    low_flags = laser3d::kFlagEdgeLow | (laser3d::encode_edge_offset(offset) << laser3d::kEdgeOffsetLowShift);
  }
  auto replace = [&](int i) {
    const bool other = alternatives && measured(alternatives[i]);
    s[i] = other ? alternatives[i]
                 : ProfileSample{std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f, 0u};
  };
  for (int i = hi + 1; i <= e; ++i) replace(i);
  for (int i = b; i < lo; ++i) replace(i);
  s[hi].flags |= high_flags;
  s[lo].flags |= low_flags;
}

/* ---------------------------------------------------------------------------------------------
 * Merged stripes (split_merged_stripes()). Where a lit face adjoins a top and is steep in the
 * image (nearly along the search axis), the lines beside the corner see the top's end, the face
 * and the next surface's start as one stripe, wider than the surface's own (FWHM 6-11 px against
 * 4 at sigma 1.5 px), whose centroid lies between the surfaces. Such a line cannot be measured:
 * it is NaN, flagged merged. The corner itself is measured in the other direction: the face is
 * a stripe across the lines, so along each sample index between the two surfaces' tracks its
 * position across the lines is the centroid of the light above half its maximum; a line fitted
 * to those centroids, intersected with each surface's track (a straight-line fit to its
 * plateau), gives the ends of the top and of the next surface to a fraction of a line. The
 * samples between a track's last clean sample and its corner (their windows reach the face's
 * light, which pulls them toward it) take the track's position, flagged interpolated + merged.
 * ------------------------------------------------------------------------------------------- */

/* The face between lines [a, b]: at each sample index i in [lo, hi] its position across the
 * lines (centroid above half the maximum, over lines [a - 3, b + 3]); fitted as
 * line = A + B (i - i0). False with fewer than 3 indices. */
template <class Pixel>
bool fit_face(const ImageView<Pixel> &image, bool columns, int count, int a, int b, double lo,
              double hi, double *A, double *B, double *i0) {
  const int from = std::max(0, a - 3), to = std::min(count - 1, b + 3);
  const int length = columns ? image.height : image.width;
  const int first = std::max(0, int(std::ceil(lo))), last = std::min(length - 1, int(std::floor(hi)));
  auto pixel = [&](int line, int i) -> double {
    return columns ? double(image.row(i)[line]) : double(image.row(line)[i]);
  };
  double si = 0, sc = 0, sii = 0, sic = 0;
  int n = 0;
  for (int i = first; i <= last; ++i) {
    int peak = from;
    double top = pixel(from, i), bottom = top;
    for (int l = from + 1; l <= to; ++l) {
      const double v = pixel(l, i);
      if (v > top) top = v, peak = l;
      bottom = std::min(bottom, v);
    }
    const double half = 0.5 * (top + bottom);
    double w = 0, wl = 0;
    for (int l = peak; l <= to && pixel(l, i) > half; ++l) w += pixel(l, i) - half, wl += (pixel(l, i) - half) * l;
    for (int l = peak - 1; l >= from && pixel(l, i) > half; --l) w += pixel(l, i) - half, wl += (pixel(l, i) - half) * l;
    if (!(w > 0)) continue;
    const double c = wl / w;
    si += i, sc += c, sii += double(i) * i, sic += double(i) * c;
    ++n;
  }
  if (n < 3) return false;
  const double den = n * sii - si * si;
  *i0 = si / n;
  *A = sc / n;
  *B = den > 0 ? (n * sic - si * sc) / den : 0.0;
  return true;
}

/* Where the face line (line = A + B (i - i0)) meets the track; NaN when nearly parallel. */
double corner(const Track &t, double A, double B, double i0) {
  const double den = 1.0 - B * t.slope;
  if (std::fabs(den) < 0.2) return std::numeric_limits<double>::quiet_NaN();
  return (A + B * (t.p0 - t.slope * t.l0 - i0)) / den;
}

constexpr ProfileSample kMergedSample{std::numeric_limits<float>::quiet_NaN(), 0.0f, 0.0f,
                                      laser3d::kFlagMerged};

/* The samples of track t from line `from` to the corner (dir = +1: the corner lies above, the
 * corner line's sample carries the high end; -1 the low end): a measured sample that agrees
 * with the track (within kMergeAgreeFwhm x FWHM) is kept, up to the first that does not. */
void follow_to_corner(ProfileSample *s, int count, const Track &t, int from, double end, int dir) {
  const int last = dir > 0 ? int(std::floor(end)) : int(std::ceil(end));
  bool agrees = true;
  for (int l = from; dir > 0 ? l <= last : l >= last; l += dir) {
    agrees = agrees && measured(s[l]) && !(s[l].flags & laser3d::kFlagMerged) &&
             std::fabs(s[l].position - t.at(l)) <= kMergeAgreeFwhm * t.width;
    if (!agrees)
      s[l] = ProfileSample{float(t.at(l)), float(t.strength), float(t.width),
                           laser3d::kFlagInterpolated | laser3d::kFlagMerged};
  }
  /* past the corner up to the run's samples: no stripe of this surface */
  for (int l = last + dir; l >= 0 && l < count && measured(s[l]) && !(s[l].flags & laser3d::kFlagMerged); l += dir)
    s[l] = kMergedSample;
  const double offset = dir > 0 ? end - last : last - end;
  s[last].flags |= dir > 0 ? laser3d::kFlagEdgeHigh | (laser3d::encode_edge_offset(offset) << laser3d::kEdgeOffsetHighShift)
                           : laser3d::kFlagEdgeLow | (laser3d::encode_edge_offset(offset) << laser3d::kEdgeOffsetLowShift);
}

/* One run [a, b] of merged samples. */
template <class Pixel>
void split_run(ProfileSample *s, int count, int a, int b, float reference_width, const ImageView<Pixel> &image,
               bool columns, const DetectorSettings &settings, std::vector<float> *scratch) {
  /* the samples within the reach of the face's blur (3 sigma along the line, 1.3 FWHM) are
   * pulled toward it: the tracks are fitted beyond */
  const int reach = int(std::ceil(kMergeReachFwhm * reference_width));
  const int window = std::max(kMergeTrackMin, settings.plateau_window);
  const Track left = fit_track(s, count, a - 1 - reach, -1, window, scratch);
  const Track right = fit_track(s, count, b + 1 + reach, +1, window, scratch);
  for (int l = a; l <= b; ++l) s[l] = kMergedSample;
  if (!left.valid || !right.valid) return;
  const double middle = 0.5 * (a + b);
  const double p_left = left.at(middle), p_right = right.at(middle);
  const double margin = kMergeFaceMargin * reference_width;
  double A, B, i0;
  if (!fit_face(image, columns, count, a, b, std::min(p_left, p_right) + margin,
                std::max(p_left, p_right) - margin, &A, &B, &i0))
    return;
  const double end_left = corner(left, A, B, i0), end_right = corner(right, A, B, i0);
  const int left_from = std::max(0, a - reach), right_from = std::min(count - 1, b + reach);
  /* a corner is accepted between the track's last clean sample and the far side of the run */
  if (end_left >= left_from - 1 && end_left <= b + 1)
    follow_to_corner(s, count, left, left_from, std::max(end_left, double(left_from)), +1);
  if (end_right >= a - 1 && end_right <= right_from + 1)
    follow_to_corner(s, count, right, right_from, std::min(end_right, double(right_from)), -1);
}

}  // namespace

template <class Pixel>
void split_merged_stripes(ProfileSample *samples, int count, const ImageView<Pixel> &image, bool columns,
                          const DetectorSettings &settings, std::vector<float> *scratch) {
  if (count <= 0 || !settings.part_edges || !(settings.min_relative_strength > 0)) return;
  /* the profile's stripe width: median FWHM of at most about 128 measured samples */
  const float reference = profile_quantile(samples, count, &ProfileSample::width, 1, 2, scratch);
  if (!std::isfinite(reference)) return;
  const float wide = float(kMergeWidthRatio) * reference;
  for (int i = 0; i < count; ++i) {
    if (!measured(samples[i]) || !(samples[i].width > wide)) continue;
    int b = i;
    float strongest = samples[i].strength;
    while (b + 1 < count && measured(samples[b + 1]) && samples[b + 1].width > wide)
      strongest = std::max(strongest, samples[++b].strength);
    /* a merge holds a surface's stripe: as strong as its neighbours (not a dim, noise-widened
     * tail, which the stripe-end rule cuts) */
    const float left = i > 0 && measured(samples[i - 1]) ? samples[i - 1].strength : 0.0f;
    const float right = b + 1 < count && measured(samples[b + 1]) ? samples[b + 1].strength : 0.0f;
    if (strongest >= float(settings.min_relative_strength) * std::max(left, right) && left > 0 && right > 0)
      split_run(samples, count, i, b, reference, image, columns, settings, scratch);
    i = b;
  }
}

template void split_merged_stripes<uint8_t>(ProfileSample *, int, const ImageView<uint8_t> &, bool,
                                            const DetectorSettings &, std::vector<float> *);
template void split_merged_stripes<uint16_t>(ProfileSample *, int, const ImageView<uint16_t> &, bool,
                                             const DetectorSettings &, std::vector<float> *);

void locate_stripe_ends(ProfileSample *samples, int count, const DetectorSettings &settings,
                        const ProfileSample *alternatives, std::vector<float> *scratch) {
  if (count <= 0) return;
  if (settings.strength_floor > 0) apply_floor(samples, count, settings.strength_floor, scratch);
  if (!(settings.min_relative_strength > 0)) return;
  /* 2. the segments in order, each trimmed before the next is found (a trim touches only its
   * own samples, so the next segment starts from the detected samples) */
  for (int i = 0; i < count;) {
    if (!measured(samples[i])) {
      ++i;
      continue;
    }
    Span seg{i, i};
    while (seg.end + 1 < count && measured(samples[seg.end + 1]) &&
           continues(samples[seg.end], samples[seg.end + 1]))
      ++seg.end;
    /* a segment whose light falls and rises again (the top's end, then the belt's start in
     * the same row of positions) is two lit segments: split at the dip */
    int from = seg.begin;
    for (int k = seg.begin + 1; k < seg.end; ++k) {
      if (!is_dip(samples, seg, k, settings, scratch)) continue;
      trim_segment(samples, count, Span{from, k}, settings, alternatives, scratch);
      from = k + 1;
    }
    trim_segment(samples, count, Span{from, seg.end}, settings, alternatives, scratch);
    i = seg.end + 1;
  }
}

BandEdgeCuts cut_at_band_edges(ProfileSample *samples, int count, int line_length,
                               const laser3d::ColumnRange *ranges) {
  BandEdgeCuts cuts;
  const float last = float(line_length - 1);
  for (int i = 0; i < count; ++i) {
    ProfileSample &s = samples[i];
    if (!measured(s)) continue;
    const float reach = float(kBandEdgeFwhm) * std::max(s.width, 1.0f) + 0.5f;
    const bool low_edge = !ranges || ranges[i].first <= 0;
    const bool high_edge = !ranges || ranges[i].last >= line_length - 1;
    const bool low = low_edge && s.position < reach, high = high_edge && s.position > last - reach;
    if (!low && !high) {
      ++cuts.measured;
      continue;
    }
    cuts.low += low;
    cuts.high += high && !low;
    s.position = std::numeric_limits<float>::quiet_NaN();
    s.flags |= laser3d::kFlagBorder;
  }
  return cuts;
}

}  // namespace laserpeak
