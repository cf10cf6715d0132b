// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laserpeak kernels: sub-pixel laser stripe detection, one sample per image line.
 *
 * A "line" is one image column (axis = Columns, also every polar column = one angle) or one
 * image row (axis = Rows). Detection runs in two passes:
 *
 *  1. a full-frame scan that, for every line, finds the brightest sample and its first index,
 *     counts the samples above the threshold and (when asked) the first/last such sample and
 *     the threshold-weighted moments of the whole line. Columns: the frame is walked in strips
 *     of 64 bytes of columns, every column's state is one lane of a small array the compiler
 *     keeps in vector registers (SSE2/AVX2/NEON), rows are taken in blocks of 255 so that row
 *     indices and counts fit the pixel's own lane width (no widening). Rows: vectorised
 *     reductions along each row.
 *  2. a refinement that touches only the samples around each line's maximum. Columns: all
 *     columns at once, SIMD across 32 (8-bit) or 16 (16-bit) columns: for each block of
 *     columns only the band of rows holding their windows [m - h, m + h] is walked, and every
 *     lane accumulates its own masked window sums (sum w, and sum of the prefix sums of w from
 *     which sum i w follows exactly), its above-threshold count and first/last above-threshold
 *     row. With half-window >= 4 (the default 10) the block then also finishes its lines in
 *     SIMD: the four background samples at the window's ends give each lane its half-maximum
 *     level, a second walk over the band finds both half-maximum crossings, and position,
 *     strength and FWHM come out of one vectorised loop with the scalar code's own expressions.
 *     Rows: the same window sums with vector loads over the window. A line whose window
 *     holds every above-threshold sample of the line as one stripe (the common case) is then
 *     finished with a few scalar operations (background, strength, FWHM from the samples next
 *     to the peak); every other line (several stripes, a saturated top, a window reaching past
 *     the data, a stripe wider than the window) takes the per-line scalar refinement.
 *
 * Implementation::Reference runs the straightforward per-line scalar scan and the scalar
 * refinement for every line; both implementations give bit-identical profiles (the unit test
 * and tests/cross/peak_kernels_selftest.cpp prove it, also on aarch64 and armhf NEON).
 *
 * The estimators (x = sample index along the line, g = grey value, T = threshold, m = index of
 * the chosen maximum, h = half-window):
 *   weighted-average  x = sum_i i (g_i - T)+ / sum_i (g_i - T)+ over the whole line (002 III.B.5)
 *   window-centroid   the same sum over i in [m-h, m+h] (000 eq. 4; T = 0 is eq. 4 verbatim)
 *   gaussian          x = m + (ln a - ln c) / (2 (ln a - 2 ln b + ln c)), a, b, c = g_{m-1},
 *                     g_m, g_{m+1} minus the background (3-point log-parabola, Fisher & Naidu)
 *   parabolic         x = m + (a - c) / (2 (a - 2 b + c)) on the raw values
 *   blais-rioux       d_i = g_{i-2} + g_{i-1} - g_{i+1} - g_{i+2}; x = the linear zero crossing
 *                     of d next to m (Blais & Rioux 4th-order FIR derivative)
 *
 * Nothing here depends on GStreamer (records.h holds the record layouts), so the kernels build
 * and are tested on their own (also cross-compiled for aarch64 and armhf).
 */
#pragma once

#include <laser3d/core/records.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace laserpeak {

enum class Method : int { WeightedAverage = 0, WindowCentroid, Gaussian, Parabolic, BlaisRioux };
/* Nearest: the stripe that continues the line from the neighbouring samples (peak_edges.h). */
enum class PeakPolicy : int { Strongest = 0, First, Last, Nearest };
enum class Axis : int { Rows = 0, Columns };
/* Vectorised = the full-frame pass-1 scan; Reference = the straightforward per-line scalar scan.
 * Both produce identical profiles. */
enum class Implementation { Vectorised, Reference };

const char *to_string(Method method);
const char *to_string(PeakPolicy policy);

/* Lines are at most this long (indices are 16-bit lanes in the vectorised scan). */
inline constexpr int kMaxLineLength = 65535;
/* Above-threshold samples separated by fewer than this many samples at or below the threshold
 * belong to one stripe (noise at the threshold crossing must not split a stripe in two). */
inline constexpr int kStripeMergeDistance = 3;

/* A read-only view of a greyscale image; stride in elements. */
template <class Pixel>
struct ImageView {
  const Pixel *data = nullptr;
  int width = 0, height = 0;
  size_t stride = 0;
  const Pixel *row(int y) const { return data + size_t(y) * stride; }
};

struct DetectorSettings {
  Method method = Method::WindowCentroid;
  PeakPolicy policy = PeakPolicy::Strongest;
  Axis axis = Axis::Columns;
  int half_window = 10;       /* samples each side of the maximum (000: 10) */
  double threshold = -1;      /* DN; < 0: automatic, median + k * 1.4826 * MAD */
  double threshold_k = 5;     /* k of the automatic threshold */
  double min_width = 0;       /* FWHM gating, px; 0 = no limit */
  double max_width = 0;
  int saturation = 0;         /* DN at which a sample counts as saturated; 0 = full scale */
  int max_gap = 0;            /* fill NaN runs up to this many samples; 0 = never */
  bool wrap = false;          /* the profile is circular (polar, 360 deg): gaps may wrap */
  /* Stripe ends along the profile (locate_stripe_ends(), run after pass 2 on the profile
   * itself): a lit segment ends where its strength crosses this fraction of its plateau, the
   * median strength of the plateau_window samples nearest that end; 0 = off. Off here (the raw
   * detector); the element's defaults turn them on (docs/elements/laserpeak.md). */
  double min_relative_strength = 0;
  int plateau_window = 16;
  /* Samples whose strength is below this fraction of the profile's stripe level (the 75th
   * percentile of the strengths) are no stripe; 0 = off. */
  double strength_floor = 0;
  /* With min_relative_strength > 0: split segments at light dips and apply the merge rule
   * (split_merged_stripes()); off by default (laserpeak's part-edges property). */
  bool part_edges = false;
};

/* The stripe-end rules on a detected profile (peak_edges.cpp; detect() runs them after pass 2):
 *  1. the floor: samples below strength_floor x the profile's stripe level become NaN;
 *  2. segments: runs of measured samples whose positions continue each other (a step of at
 *     most kContinuityPx + half the two widths);
 *  3. each end of a segment: P = median strength of its plateau_window samples nearest the end,
 *     c = min_relative_strength; the samples past the last one >= c P are the stripe's blurred
 *     tail: they become NaN, or take `alternatives[i]` (another stripe of that line, when given
 *     and finite); the end is where the strength crosses c P, interpolated linearly between the
 *     last sample >= c P and the next (0 when none was measured), and is written as
 *     kFlagEdgeLow / kFlagEdgeHigh + the sub-sample offset (records.h). A segment that ends by a
 *     jump to another surface with no fall (the stripe turns onto a face) ends half-way between
 *     the two samples. The profile's own ends (the image border) are not edges.
 * `scratch` is reused between calls. */
inline constexpr float kContinuityPx = 2.0f;
void locate_stripe_ends(laser3d::ProfileSample *samples, int count, const DetectorSettings &settings,
                        const laser3d::ProfileSample *alternatives, std::vector<float> *scratch);

/* Merged stripes (peak_edges.cpp; detect() runs it before locate_stripe_ends() when
 * min_relative_strength > 0): a run of samples wider than kMergeWidthRatio x the profile's
 * median FWHM saw several surfaces' stripes as one (a lit face, steep in the image, between an
 * object's top and the belt); they become NaN + kFlagMerged. The face is then located across
 * the lines (centroids of its light above half maximum along each sample index between the two
 * surfaces' tracks, kMergeFaceMargin x FWHM inside them), fitted as a line and intersected with
 * each neighbour's track (a straight-line fit to at least kMergeTrackMin, at most plateau_window
 * clean samples beyond kMergeReachFwhm x FWHM from the run): each surface ends at its corner,
 * written as kFlagEdgeHigh / kFlagEdgeLow + offset; from kMergeReachFwhm x FWHM before the run
 * to the corner, the samples that agree with the track (within kMergeAgreeFwhm x FWHM) stay,
 * the rest from the first that does not take the track's position, flagged kFlagInterpolated |
 * kFlagMerged (their windows reach the face's light, which pulls them toward it).
 * Without a track on both sides or three face centroids the run stays NaN and the neighbours
 * end by the stripe-end rule. */
inline constexpr double kMergeWidthRatio = 1.5, kMergeReachFwhm = 1.3, kMergeFaceMargin = 0.3,
                        kMergeAgreeFwhm = 0.1;
inline constexpr int kMergeTrackMin = 4;
template <class Pixel>
void split_merged_stripes(laser3d::ProfileSample *samples, int count, const ImageView<Pixel> &image,
                          bool columns, const DetectorSettings &settings, std::vector<float> *scratch);

/* The band edges of a polar image (polarmap: row 0 and the last row are the band's ends, not
 * the image's): a stripe whose centre lies within kBandEdgeFwhm x max(FWHM, 1 px) + 0.5 px of
 * row 0 or row line_length - 1 is cut by the edge (part of its light is outside the band, so the
 * centroid is pulled inward and the sample is no point of the wall). Such samples become NaN,
 * keep their other flags and get kFlagBorder; a line whose valid rows (`ranges`, may be null)
 * end before the band's edge is left alone there (the source image ends first: kFlagOutside).
 * 1.5 FWHM = 3.5 sigma of a Gaussian stripe: what lies beyond moves the centroid by < 0.002 px. */
inline constexpr double kBandEdgeFwhm = 1.5;
struct BandEdgeCuts {
  int low = 0, high = 0; /* samples cut at row 0 / at the last row */
  int measured = 0;      /* finite samples left */
};
BandEdgeCuts cut_at_band_edges(laser3d::ProfileSample *samples, int count, int line_length,
                               const laser3d::ColumnRange *ranges);

/* Automatic threshold: median + k * sigma of a regular subsample (at most 64 x 64 points) of
 * the search region, sigma = max(1.4826 * MAD, 1 DN). Returns the threshold in DN, clamped to
 * the pixel range; `ranges` (may be null; one per column) restricts the sampled rows. */
template <class Pixel>
uint32_t automatic_threshold(const ImageView<Pixel> &image, const laser3d::ColumnRange *ranges,
                             double k, std::vector<Pixel> *scratch);

/* The detector. Holds scratch memory only (no settings): one instance per element, reused
 * every frame; not thread-safe (one streaming thread). */
class PeakDetector {
 public:
  /* Detects one profile into out[0 .. lines-1] (lines = width for Columns, height for Rows).
   * `ranges` (Columns only, may be null): valid rows of each column (polarmap's meta); samples
   * outside are ignored and a window that would reach them is clamped and flagged outside.
   * Returns the threshold used, in DN. */
  template <class Pixel>
  uint32_t detect(const ImageView<Pixel> &image, const DetectorSettings &settings,
                  const laser3d::ColumnRange *ranges, laser3d::ProfileSample *out,
                  Implementation implementation = Implementation::Vectorised);

  /* Pass-1 results of the last detect(), one entry per line (exposed for the tests). */
  struct LineScan {
    uint32_t max_value;
    int32_t argmax;       /* first index of the maximum */
    uint32_t above;       /* samples > threshold */
    int32_t first_above;  /* -1: none (filled only for the first/last policies) */
    int32_t last_above;
    uint64_t moment0;     /* sum (g - T)+ (weighted-average only) */
    uint64_t moment1;     /* sum i (g - T)+ */
  };
  const std::vector<LineScan> &last_scan() const { return scan_; }

 private:
  std::vector<LineScan> scan_;
  std::vector<uint16_t> range_first_, range_last_;
  std::vector<uint8_t> threshold_scratch8_;
  std::vector<uint16_t> threshold_scratch16_;
  /* peak=nearest and the stripe-end rules (peak_detect.cpp, peak_edges.cpp) */
  std::vector<laser3d::ProfileSample> candidates_, alternatives_;
  std::vector<int32_t> candidate_begin_;
  std::vector<int8_t> forward_, backward_;
  std::vector<float> forward_plateau_, backward_plateau_, edge_scratch_;
};

/* Fills runs of at most max_gap NaN samples lying between two measured samples by linear
 * interpolation of position, strength and width; filled samples get kFlagInterpolated and
 * nothing else. A run touching either end is left alone unless `wrap` (circular profile); the
 * stripe ends located on both sides of a filled run (kFlagEdgeHigh / kFlagEdgeLow facing it)
 * are withdrawn. */
void fill_gaps(laser3d::ProfileSample *samples, int count, int max_gap, bool wrap);

/* out = max(a - b, 0) per pixel; `out` is packed (stride = width). */
template <class Pixel>
void subtract_background(const ImageView<Pixel> &a, const ImageView<Pixel> &b, Pixel *out);

/* A 1-D Gaussian in fixed point: weights sum to 2^14, radius ceil(3 sigma). */
struct GaussianKernel {
  int radius = 0;
  std::vector<uint32_t> weights; /* 2 * radius + 1 */
  explicit GaussianKernel(double sigma);
};

/* Blurs along the search axis (columns: vertically, rows: horizontally), edges replicated;
 * out packed. Exact fixed point: out = (sum_k w_k in_k + 2^13) >> 14 with 32-bit sums, SIMD
 * across 32 outputs (columns: across x; rows: along x over a padded copy of the row).
 * `scratch` (the padded row) is reused between calls. */
template <class Pixel>
void blur_along_axis(const ImageView<Pixel> &in, Axis axis, const GaussianKernel &kernel,
                     Pixel *out, std::vector<Pixel> *scratch);

/* Sum of all pixels (the memory-bandwidth reference, and the laser-on/off test). */
template <class Pixel>
uint64_t frame_sum(const ImageView<Pixel> &image);

}  // namespace laserpeak
