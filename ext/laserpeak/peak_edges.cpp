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
void apply_floor(ProfileSample *s, int count, double fraction, std::vector<float> *scratch) {
  scratch->resize(size_t(count));
  float *v = scratch->data();
  int valid = 0;
  for (int i = 0; i < count; ++i) {
    v[valid] = s[i].strength;
    valid += measured(s[i]) ? 1 : 0;
  }
  if (valid == 0) return;
  const int stride = std::max(1, valid / 128);
  int kept = 0;
  for (int k = 0; k < valid; k += stride) v[kept++] = v[k];
  std::nth_element(v, v + (kept * 3) / 4, v + kept);
  const float floor = float(fraction * double(v[(kept * 3) / 4]));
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

/* 3. one segment [b, e]: the tails cut and the ends written */
void trim_segment(ProfileSample *s, int count, Span seg, const DetectorSettings &settings,
                  const ProfileSample *alternatives, std::vector<float> *scratch) {
  const int window = std::max(1, settings.plateau_window);
  const double c = settings.min_relative_strength;
  const int b = seg.begin, e = seg.end;
  const float level_high = float(c * plateau(s, std::max(b, e - window + 1), e, scratch));
  const float level_low = float(c * plateau(s, b, std::min(e, b + window - 1), scratch));
  int hi = e;
  while (hi > b && light(s[hi]) < level_high) --hi;
  int lo = b;
  while (lo < hi && light(s[lo]) < level_low) ++lo;
  /* the high end: an edge unless the segment runs into the image border untrimmed */
  uint32_t high_flags = 0, low_flags = 0;
  if (hi < e || e < count - 1) {
    const bool tail = hi < e;
    const bool jump = !tail && e + 1 < count && measured(s[e + 1]);
    const double offset = crossing_offset(s[hi], tail ? &s[hi + 1] : nullptr, jump, level_high);
    high_flags = laser3d::kFlagEdgeHigh | (laser3d::encode_edge_offset(offset) << laser3d::kEdgeOffsetHighShift);
  }
  if (lo > b || b > 0) {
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

}  // namespace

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
    trim_segment(samples, count, seg, settings, alternatives, scratch);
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
