// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laserpeak kernels against ground truth: stripes rendered here with known sub-pixel centres
 * (pixel-integrated Gaussians, seeded noise), the accuracy targets, the vectorised scan
 * against the per-line reference (bit-identical), gaps, saturation, dark/white frames, borders,
 * competing stripes, width gating, polar valid ranges, background subtraction, blur. */
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "peak_detect.h"
#include "stripe_render.h"

using laser3d::ProfileSample;
using namespace laserpeak;

namespace {

constexpr double kBackground = 10.0;

struct Stripe {
  double centre, sigma, peak;
};

/* An image whose every row (Axis::Rows) or column (Axis::Columns) holds the given stripes. */
template <class Pixel>
struct Frame {
  int width, height;
  std::vector<Pixel> pixels;
  Frame(int w, int h) : width(w), height(h), pixels(size_t(w) * size_t(h), 0) {}
  ImageView<Pixel> view() const { return {pixels.data(), width, height, size_t(width)}; }
  /* Renders line `l` along `axis` with stripes, background and noise (x scale). */
  void render_line(Axis axis, int l, const std::vector<Stripe> &stripes, double noise,
                   double scale, std::mt19937 *rng, double background = kBackground) {
    const int n = axis == Axis::Rows ? width : height;
    std::vector<double> line(size_t(n), background);
    for (const Stripe &s : stripes) synthetic::add_stripe(&line, s.centre, s.sigma, s.peak);
    Pixel *start = axis == Axis::Rows ? pixels.data() + size_t(l) * size_t(width) : pixels.data() + l;
    synthetic::quantise<Pixel>(line, noise, scale, rng, start, axis == Axis::Rows ? 1 : width);
  }
};

struct ErrorStats {
  double bias = 0, rms = 0;
  int detected = 0;
};

/* Renders `lines` lines of one stripe at random centres and measures bias and RMS error. */
template <class Pixel>
ErrorStats measure_accuracy(Method method, Axis axis, double sigma, double peak, double noise,
                            int lines, uint32_t seed) {
  const double scale = sizeof(Pixel) == 2 ? 256.0 : 1.0;
  const int length = 64;
  Frame<Pixel> frame(axis == Axis::Rows ? length : lines, axis == Axis::Rows ? lines : length);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> centre(24.0, 40.0);
  std::vector<double> truth(static_cast<size_t>(lines));
  for (int l = 0; l < lines; ++l) {
    truth[size_t(l)] = centre(rng);
    frame.render_line(axis, l, {{truth[size_t(l)], sigma, peak}}, noise, scale, &rng);
  }
  DetectorSettings settings;
  settings.method = method;
  settings.axis = axis;
  PeakDetector detector;
  std::vector<ProfileSample> out(static_cast<size_t>(lines));
  detector.detect(frame.view(), settings, nullptr, out.data());
  ErrorStats stats;
  double sum = 0, sum2 = 0;
  for (int l = 0; l < lines; ++l) {
    if (!std::isfinite(out[size_t(l)].position)) continue;
    const double e = out[size_t(l)].position - truth[size_t(l)];
    sum += e;
    sum2 += e * e;
    ++stats.detected;
  }
  if (stats.detected > 0) {
    stats.bias = sum / stats.detected;
    stats.rms = std::sqrt(sum2 / stats.detected);
  }
  return stats;
}

bool same_bits(const std::vector<ProfileSample> &a, const std::vector<ProfileSample> &b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0;
}

/* ---- accuracy targets (issue 4) ---------------------------------------------------------- */

/* Issue 4's targets on rows and columns: 4000 lines, sigma 1.5 px, peak 200 DN, noise 3 DN. */
template <class Pixel>
void expect_targets(uint32_t seed) {
  for (Method method : {Method::Gaussian, Method::WindowCentroid}) {
    for (Axis axis : {Axis::Rows, Axis::Columns}) {
      SCOPED_TRACE(to_string(method));
      const ErrorStats s = measure_accuracy<Pixel>(method, axis, 1.5, 200, 3, 4000, seed);
      EXPECT_EQ(s.detected, 4000);
      EXPECT_LE(s.rms, 0.05);
      EXPECT_LE(std::fabs(s.bias), 0.01);
    }
  }
}

TEST(PeakAccuracy, TargetsGaussianAndWindowCentroid8Bit) { expect_targets<uint8_t>(11); }

TEST(PeakAccuracy, TargetsGaussianAndWindowCentroid16Bit) { expect_targets<uint16_t>(12); }

TEST(PeakAccuracy, WindowCentroidRmsIsTheQuotedFigure) {
  /* docs/peak-methods.md quotes 0.0254 px RMS for window-centroid at sigma 1.5 px, peak 200 DN,
   * noise 3 DN (8-bit); the target above is 0.05. The RMS of N independent errors has a relative
   * standard error of about 1 / sqrt(2 N): 0.6 % for 4 x 4000 lines, so the quoted figure is
   * held to +-10 % (over 15 standard errors, room for the scene's random centres). */
  for (Axis axis : {Axis::Rows, Axis::Columns}) {
    double square = 0;
    int n = 0;
    for (uint32_t seed = 21; seed < 25; ++seed) {
      const ErrorStats s = measure_accuracy<uint8_t>(Method::WindowCentroid, axis, 1.5, 200, 3, 4000, seed);
      square += s.rms * s.rms * s.detected;
      n += s.detected;
    }
    const double rms = std::sqrt(square / n);
    std::printf("window-centroid RMS %.4f px over %d lines (%s)\n", rms, n, axis == Axis::Rows ? "rows" : "columns");
    EXPECT_NEAR(rms, 0.0254, 0.1 * 0.0254);
  }
}

TEST(PeakAccuracy, EveryMethodIsSubPixelWithoutNoise) {
  /* Noise-free: what remains is each estimator's systematic (position-dependent) error. */
  for (Method method : {Method::WeightedAverage, Method::WindowCentroid, Method::Gaussian,
                        Method::Parabolic, Method::BlaisRioux}) {
    SCOPED_TRACE(to_string(method));
    const ErrorStats s = measure_accuracy<uint8_t>(method, Axis::Rows, 1.5, 200, 0, 2000, 13);
    EXPECT_EQ(s.detected, 2000);
    EXPECT_LE(s.rms, 0.06);
    EXPECT_LE(std::fabs(s.bias), 0.01);
  }
}

TEST(PeakAccuracy, ParabolicPeakLocksGaussianDoesNot) {
  /* Fisher & Naidu: the 3-point parabola pulls estimates towards the pixel centre for narrow
   * stripes; the log-parabola is exact for a Gaussian. Measured noise-free at sigma 0.8. */
  const ErrorStats parabolic = measure_accuracy<uint8_t>(Method::Parabolic, Axis::Rows, 0.8, 200, 0, 2000, 14);
  const ErrorStats gaussian = measure_accuracy<uint8_t>(Method::Gaussian, Axis::Rows, 0.8, 200, 0, 2000, 14);
  EXPECT_GT(parabolic.rms, 0.03);
  EXPECT_LT(gaussian.rms, 0.01);
  EXPECT_GT(parabolic.rms, 5 * gaussian.rms);
}

TEST(PeakAccuracy, StrengthAndWidthAreMeasured) {
  /* One stripe, sigma 2, centred on a pixel: FWHM of the pixel-integrated Gaussian is close to
   * 2.3548 sqrt(sigma^2 + 1/12); strength = peak pixel minus the background. */
  Frame<uint8_t> frame(64, 1);
  std::mt19937 rng(1);
  frame.render_line(Axis::Rows, 0, {{30.0, 2.0, 150}}, 0, 1, &rng);
  DetectorSettings s;
  s.axis = Axis::Rows;
  PeakDetector d;
  ProfileSample out;
  d.detect(frame.view(), s, nullptr, &out);
  const double peak_pixel = std::round(kBackground + synthetic::pixel_integrated_gaussian(30, 30.0, 2.0, 150));
  EXPECT_NEAR(out.strength, peak_pixel - kBackground, 0.5);
  EXPECT_NEAR(out.width, 2.3548 * std::sqrt(4.0 + 1.0 / 12), 0.15);
  EXPECT_NEAR(out.position, 30.0, 0.01);
  EXPECT_EQ(out.flags, 0u);
}

/* ---- vectorised scan == reference scan ---------------------------------------------------- */

template <class Pixel>
void check_implementations_agree(Axis axis, uint32_t seed) {
  std::mt19937 rng(seed);
  const double scale = sizeof(Pixel) == 2 ? 256.0 : 1.0;
  /* Odd sizes exercise the vector loops' tails. */
  Frame<Pixel> frame(axis == Axis::Rows ? 203 : 157, axis == Axis::Rows ? 61 : 97);
  const int lines = axis == Axis::Rows ? frame.height : frame.width;
  const int length = axis == Axis::Rows ? frame.width : frame.height;
  std::uniform_real_distribution<double> where(-2.0, length + 2.0), sigma(0.5, 4.0),
      peak(20.0, 300.0), noise(0.0, 6.0);
  std::uniform_int_distribution<int> count(0, 3);
  for (int l = 0; l < lines; ++l) {
    std::vector<Stripe> stripes;
    for (int k = count(rng); k > 0; --k) stripes.push_back({where(rng), sigma(rng), peak(rng)});
    frame.render_line(axis, l, stripes, noise(rng), scale, &rng);
  }
  std::vector<laser3d::ColumnRange> ranges(size_t(frame.width));
  std::uniform_int_distribution<int> edge(-3, frame.height + 3);
  for (auto &r : ranges) r = {edge(rng), edge(rng)}; /* some empty, some out of bounds */

  /* h = 2: the generic window pass; 4, 10, 37: the column fast path (h >= 4) */
  for (int half_window : {2, 4, 10, 37})
  for (Method method : {Method::WeightedAverage, Method::WindowCentroid, Method::Gaussian,
                        Method::Parabolic, Method::BlaisRioux}) {
    for (PeakPolicy policy : {PeakPolicy::Strongest, PeakPolicy::First, PeakPolicy::Last}) {
      for (bool with_ranges : {false, true}) {
        if (with_ranges && axis == Axis::Rows) continue;
        for (double threshold : {-1.0, 40.0 * scale}) {
          SCOPED_TRACE(std::string(to_string(method)) + " " + to_string(policy) +
                       (with_ranges ? " ranges" : "") + " threshold " + std::to_string(threshold) +
                       " half-window " + std::to_string(half_window));
          DetectorSettings s;
          s.axis = axis;
          s.method = method;
          s.policy = policy;
          s.half_window = half_window;
          s.threshold = threshold;
          s.max_width = policy == PeakPolicy::First ? 6.0 : 0.0; /* exercise the gating path */
          s.max_gap = 3;
          PeakDetector vectorised, reference;
          std::vector<ProfileSample> a(static_cast<size_t>(lines)), b(static_cast<size_t>(lines));
          const auto *r = with_ranges ? ranges.data() : nullptr;
          const uint32_t ta = vectorised.detect(frame.view(), s, r, a.data(), Implementation::Vectorised);
          const uint32_t tb = reference.detect(frame.view(), s, r, b.data(), Implementation::Reference);
          EXPECT_EQ(ta, tb);
          ASSERT_EQ(vectorised.last_scan().size(), reference.last_scan().size());
          for (size_t l = 0; l < size_t(lines); ++l) {
            const auto &x = vectorised.last_scan()[l], &y = reference.last_scan()[l];
            ASSERT_EQ(x.max_value, y.max_value) << "line " << l;
            if (x.max_value > 0) {
              ASSERT_EQ(x.argmax, y.argmax) << "line " << l;
            }
            ASSERT_EQ(x.above, y.above) << "line " << l;
            if (policy != PeakPolicy::Strongest) {
              ASSERT_EQ(x.first_above, y.first_above) << "line " << l;
              ASSERT_EQ(x.last_above, y.last_above) << "line " << l;
            }
            if (method == Method::WeightedAverage) {
              ASSERT_EQ(x.moment0, y.moment0) << "line " << l;
              ASSERT_EQ(x.moment1, y.moment1) << "line " << l;
            }
          }
          EXPECT_TRUE(same_bits(a, b));
          int found = 0;
          for (const auto &p : a) found += std::isfinite(p.position);
          EXPECT_GT(found, with_ranges ? lines / 8 : lines / 4) << "the random frame has stripes";
        }
      }
    }
  }
}

TEST(PeakScan, VectorisedEqualsReferenceColumns8) { check_implementations_agree<uint8_t>(Axis::Columns, 21); }
TEST(PeakScan, VectorisedEqualsReferenceColumns16) { check_implementations_agree<uint16_t>(Axis::Columns, 22); }
TEST(PeakScan, VectorisedEqualsReferenceRows8) { check_implementations_agree<uint8_t>(Axis::Rows, 23); }
TEST(PeakScan, VectorisedEqualsReferenceRows16) { check_implementations_agree<uint16_t>(Axis::Rows, 24); }

/* ---- gaps ---------------------------------------------------------------------------------- */

std::vector<ProfileSample> measured_profile(int n, double (*position)(int)) {
  std::vector<ProfileSample> p(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) p[size_t(i)] = {float(position(i)), 100.0f, 3.0f, 0u};
  return p;
}

double sloped(int i) { return 50.0 + 0.25 * i; }

TEST(Gaps, SixSampleOcclusionIsFilledFortyIsNot) {
  auto p = measured_profile(200, sloped);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 30; i < 36; ++i) p[size_t(i)] = {nan, 0, 0, 0};   /* 6 samples */
  for (int i = 100; i < 140; ++i) p[size_t(i)] = {nan, 0, 0, 0}; /* 40 samples */
  fill_gaps(p.data(), 200, 10, false);
  for (int i = 30; i < 36; ++i) {
    EXPECT_NEAR(p[size_t(i)].position, sloped(i), 1e-4) << i;
    EXPECT_EQ(p[size_t(i)].flags, laser3d::kFlagInterpolated) << i;
    EXPECT_FLOAT_EQ(p[size_t(i)].strength, 100.0f);
  }
  for (int i = 100; i < 140; ++i) EXPECT_TRUE(std::isnan(p[size_t(i)].position)) << i;
  EXPECT_EQ(p[29].flags, 0u);
  EXPECT_EQ(p[36].flags, 0u);
}

TEST(Gaps, RunsTouchingTheEndsWrapOnlyInCircularProfiles) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  auto make = [&]() {
    auto p = measured_profile(100, sloped);
    for (int i : {0, 1, 2, 97, 98, 99}) p[size_t(i)] = {nan, 0, 0, 0};
    return p;
  };
  auto open = make();
  fill_gaps(open.data(), 100, 10, false);
  for (int i : {0, 1, 2, 97, 98, 99}) EXPECT_TRUE(std::isnan(open[size_t(i)].position));
  auto circular = make();
  fill_gaps(circular.data(), 100, 10, true);
  /* 6 missing samples between index 96 and index 3 (wrapping): linear in the sample index. */
  const double a = sloped(96), b = sloped(3);
  const int order[] = {97, 98, 99, 0, 1, 2};
  for (int k = 0; k < 6; ++k) {
    const int i = order[k];
    EXPECT_NEAR(circular[size_t(i)].position, a + (b - a) * (k + 1) / 7.0, 1e-4) << i;
    EXPECT_EQ(circular[size_t(i)].flags, laser3d::kFlagInterpolated);
  }
}

/* ---- saturation, dark and white frames, borders ------------------------------------------- */

TEST(Robustness, SaturatedFlatTopGivesPlateauCentre) {
  Frame<uint8_t> frame(80, 1);
  std::mt19937 rng(2);
  /* peak 600 DN clips at 255 over several pixels around 40.3 */
  frame.render_line(Axis::Rows, 0, {{40.3, 2.0, 600}}, 0, 1, &rng);
  int first = -1, last = -1;
  for (int x = 0; x < 80; ++x)
    if (frame.pixels[size_t(x)] == 255) {
      if (first < 0) first = x;
      last = x;
    }
  ASSERT_GT(last - first, 2) << "the rendering saturates";
  for (Method method : {Method::WindowCentroid, Method::Gaussian, Method::Parabolic,
                        Method::BlaisRioux, Method::WeightedAverage}) {
    DetectorSettings s;
    s.axis = Axis::Rows;
    s.method = method;
    PeakDetector d;
    ProfileSample out;
    d.detect(frame.view(), s, nullptr, &out);
    EXPECT_DOUBLE_EQ(out.position, 0.5 * (first + last)) << to_string(method);
    EXPECT_TRUE(out.flags & laser3d::kFlagSaturated);
    EXPECT_NEAR(std::fabs(out.position - 40.3), 0.0, 0.51);
  }
  /* A 10-bit camera in GRAY16: saturation=1023. */
  Frame<uint16_t> frame16(80, 1);
  frame16.render_line(Axis::Rows, 0, {{40.3, 2.0, 600}}, 0, 4.0, &rng); /* 0..2400 */
  for (auto &v : frame16.pixels) v = std::min<uint16_t>(v, 1023);
  DetectorSettings s;
  s.axis = Axis::Rows;
  s.saturation = 1023;
  PeakDetector d;
  ProfileSample out;
  d.detect(frame16.view(), s, nullptr, &out);
  EXPECT_TRUE(out.flags & laser3d::kFlagSaturated);
  EXPECT_NEAR(out.position, 40.3, 0.51);
}

TEST(Robustness, DarkAndWhiteFramesGiveNaN) {
  for (uint8_t value : {uint8_t(0), uint8_t(255)}) {
    for (double threshold : {-1.0, 0.0, 100.0}) {
      for (Axis axis : {Axis::Rows, Axis::Columns}) {
        for (Method method : {Method::WeightedAverage, Method::WindowCentroid, Method::Gaussian,
                              Method::Parabolic, Method::BlaisRioux}) {
          Frame<uint8_t> frame(40, 30);
          std::fill(frame.pixels.begin(), frame.pixels.end(), value);
          DetectorSettings s;
          s.axis = axis;
          s.method = method;
          s.threshold = threshold;
          PeakDetector d;
          std::vector<ProfileSample> out(40);
          d.detect(frame.view(), s, nullptr, out.data());
          const int lines = axis == Axis::Rows ? 30 : 40;
          for (int l = 0; l < lines; ++l) {
            EXPECT_TRUE(std::isnan(out[size_t(l)].position))
                << int(value) << " " << threshold << " " << to_string(method);
            EXPECT_EQ(out[size_t(l)].strength, 0.0f);
          }
        }
      }
    }
  }
}

TEST(Robustness, StripeAtTheBorderIsClampedAndFlagged) {
  for (Method method : {Method::WindowCentroid, Method::Gaussian, Method::Parabolic,
                        Method::BlaisRioux, Method::WeightedAverage}) {
    for (double centre : {0.0, 0.4, 1.3, 62.8, 63.0}) {
      Frame<uint8_t> frame(64, 1);
      std::mt19937 rng(3);
      frame.render_line(Axis::Rows, 0, {{centre, 1.0, 200}}, 0, 1, &rng);
      DetectorSettings s;
      s.axis = Axis::Rows;
      s.method = method;
      PeakDetector d;
      ProfileSample out;
      d.detect(frame.view(), s, nullptr, &out);
      SCOPED_TRACE(std::string(to_string(method)) + " centre " + std::to_string(centre));
      ASSERT_TRUE(std::isfinite(out.position));
      /* the estimator's support: +-half-window (centroids), +-1 (3-point fits), +-3 (BR4) */
      const int m = int(std::lround(centre));
      const bool clamped = method == Method::WindowCentroid ||
                           method == Method::WeightedAverage ||
                           (method == Method::BlaisRioux && (m < 3 || m > 60)) || m == 0 ||
                           m == 63;
      EXPECT_EQ(bool(out.flags & laser3d::kFlagBorder), clamped);
      EXPECT_GE(out.position, 0.0f);
      EXPECT_LE(out.position, 63.0f);
      EXPECT_NEAR(out.position, centre, 0.6); /* half the stripe is cut off */
    }
  }
}

/* ---- competing stripes, gating --------------------------------------------------------------- */

TEST(Policy, CompetingStripesEachPolicy) {
  /* weak stripe at 20, strong at 60, medium at 100 (e.g. a reflection and 002's spot) */
  Frame<uint8_t> frame(128, 8);
  std::mt19937 rng(4);
  for (int y = 0; y < 8; ++y)
    frame.render_line(Axis::Rows, y, {{20.25, 1.5, 80}, {60.5, 1.5, 220}, {100.75, 1.5, 150}}, 2, 1, &rng);
  const std::pair<PeakPolicy, double> expected[] = {
      {PeakPolicy::Strongest, 60.5}, {PeakPolicy::First, 20.25}, {PeakPolicy::Last, 100.75}};
  for (const auto &[policy, centre] : expected) {
    for (Implementation impl : {Implementation::Vectorised, Implementation::Reference}) {
      DetectorSettings s;
      s.axis = Axis::Rows;
      s.method = Method::Gaussian;
      s.policy = policy;
      PeakDetector d;
      std::vector<ProfileSample> out(8);
      d.detect(frame.view(), s, nullptr, out.data(), impl);
      for (const auto &p : out) {
        EXPECT_NEAR(p.position, centre, 0.1) << to_string(policy);
        EXPECT_TRUE(p.flags & laser3d::kFlagAmbiguous);
      }
    }
  }
  /* a single stripe is not ambiguous */
  Frame<uint8_t> single(128, 1);
  single.render_line(Axis::Rows, 0, {{60.5, 1.5, 220}}, 2, 1, &rng);
  DetectorSettings s;
  s.axis = Axis::Rows;
  PeakDetector d;
  ProfileSample out;
  d.detect(single.view(), s, nullptr, &out);
  EXPECT_EQ(out.flags & laser3d::kFlagAmbiguous, 0u);
}

TEST(Policy, WidthGatingSkipsHotPixelsAndGlare) {
  Frame<uint8_t> frame(160, 1);
  std::mt19937 rng(5);
  /* a broad glare (brightest), the stripe, and a hot pixel */
  frame.render_line(Axis::Rows, 0, {{30.0, 8.0, 220}, {90.4, 1.5, 150}}, 0, 1, &rng);
  frame.pixels[130] = 250;
  DetectorSettings s;
  s.axis = Axis::Rows;
  s.method = Method::WindowCentroid;
  PeakDetector d;
  ProfileSample out;
  d.detect(frame.view(), s, nullptr, &out);
  EXPECT_NEAR(out.position, 130.0, 0.01) << "ungated: the hot pixel is the brightest";
  s.min_width = 1.5;
  d.detect(frame.view(), s, nullptr, &out);
  EXPECT_NEAR(out.position, 30.0, 0.05) << "min-width: the glare is next";
  s.max_width = 8.0;
  d.detect(frame.view(), s, nullptr, &out);
  EXPECT_NEAR(out.position, 90.4, 0.05) << "min-width + max-width: the stripe";
  EXPECT_TRUE(out.flags & laser3d::kFlagAmbiguous);
  s.max_width = 2.0;
  d.detect(frame.view(), s, nullptr, &out);
  EXPECT_TRUE(std::isnan(out.position)) << "nothing passes";
}

/* ---- polar valid ranges ---------------------------------------------------------------------- */

TEST(Polar, ValidRangesRestrictTheSearchAndFlagOutside) {
  const int angles = 48, radii = 100;
  Frame<uint8_t> frame(angles, radii);
  std::mt19937 rng(6);
  std::vector<laser3d::ColumnRange> ranges(angles);
  std::vector<double> truth(angles);
  for (int a = 0; a < angles; ++a) {
    truth[size_t(a)] = 50.0 + 20.0 * std::sin(a * 2 * M_PI / angles);
    frame.render_line(Axis::Columns, a, {{truth[size_t(a)], 1.5, 180}}, 2, 1, &rng);
    ranges[size_t(a)] = {10, 89};
    for (int r = 0; r < radii; ++r)
      if (r < 10 || r > 89) frame.pixels[size_t(r) * angles + a] = 255; /* outside-value=255 */
  }
  ranges[5] = {10, int(truth[5]) + 2}; /* the stripe sits at the end of this column's range */
  for (int r = int(truth[5]) + 3; r < radii; ++r) frame.pixels[size_t(r) * angles + 5] = 255;
  DetectorSettings s;
  s.axis = Axis::Columns;
  s.method = Method::Gaussian;
  PeakDetector d;
  std::vector<ProfileSample> out(angles);
  d.detect(frame.view(), s, ranges.data(), out.data());
  for (int a = 0; a < angles; ++a) {
    EXPECT_NEAR(out[size_t(a)].position, truth[size_t(a)], 0.15) << a;
    EXPECT_EQ(out[size_t(a)].flags & laser3d::kFlagSaturated, 0u) << "the 255 outside is ignored";
  }
  /* window-centroid's +-10 window reaches past the end of column 5's range */
  s.method = Method::WindowCentroid;
  d.detect(frame.view(), s, ranges.data(), out.data());
  EXPECT_TRUE(out[5].flags & laser3d::kFlagOutside);
  EXPECT_FALSE(out[5].flags & laser3d::kFlagBorder);
  EXPECT_NEAR(out[5].position, truth[5], 0.2);
  EXPECT_FALSE(out[20].flags & laser3d::kFlagOutside);
  /* without the ranges the outside 255 would win */
  d.detect(frame.view(), s, nullptr, out.data());
  EXPECT_TRUE(out[20].flags & laser3d::kFlagSaturated);
}

/* ---- threshold, background, blur --------------------------------------------------------------- */

TEST(Threshold, AutomaticFollowsTheNoise) {
  for (double noise : {1.0, 3.0, 8.0}) {
    Frame<uint8_t> frame(320, 240);
    std::mt19937 rng(7);
    for (int y = 0; y < 240; ++y) frame.render_line(Axis::Rows, y, {}, noise, 1, &rng, 40.0);
    std::vector<uint8_t> scratch;
    const uint32_t t = automatic_threshold(frame.view(), nullptr, 5.0, &scratch);
    EXPECT_NEAR(double(t), 40.0 + 5.0 * noise, 0.2 * 5.0 * noise + 1.0) << noise;
  }
}

TEST(Background, SubtractionRecoversAStripeUnderAnAmbientGradient) {
  /* Ambient light rising from 5 to 235 DN across each row plus a 60 DN stripe; the plain
   * threshold either misses the stripe or locks onto the bright ambient end. */
  const int width = 320, height = 40;
  Frame<uint8_t> lit(width, height), dark(width, height);
  std::mt19937 rng(8);
  std::vector<double> truth(height);
  for (int y = 0; y < height; ++y) {
    truth[size_t(y)] = 100.0 + 1.37 * y;
    std::vector<double> ambient(width), with_laser(width);
    for (int x = 0; x < width; ++x) ambient[size_t(x)] = 5.0 + 230.0 * x / (width - 1);
    with_laser = ambient;
    synthetic::add_stripe(&with_laser, truth[size_t(y)], 1.5, 60);
    synthetic::quantise<uint8_t>(ambient, 1.5, 1, &rng, dark.pixels.data() + size_t(y) * width, 1);
    synthetic::quantise<uint8_t>(with_laser, 1.5, 1, &rng, lit.pixels.data() + size_t(y) * width, 1);
  }
  DetectorSettings s;
  s.axis = Axis::Rows;
  s.method = Method::WindowCentroid;
  PeakDetector d;
  std::vector<ProfileSample> plain(height), subtracted(height);
  d.detect(lit.view(), s, nullptr, plain.data());
  int plain_hits = 0;
  for (int y = 0; y < height; ++y)
    plain_hits += std::isfinite(plain[size_t(y)].position) &&
                  std::fabs(plain[size_t(y)].position - truth[size_t(y)]) < 0.5;
  EXPECT_LT(plain_hits, height / 10) << "the plain threshold is defeated";

  std::vector<uint8_t> difference(size_t(width) * height);
  subtract_background(lit.view(), dark.view(), difference.data());
  ImageView<uint8_t> view{difference.data(), width, height, size_t(width)};
  d.detect(view, s, nullptr, subtracted.data());
  double worst = 0;
  for (int y = 0; y < height; ++y) {
    ASSERT_TRUE(std::isfinite(subtracted[size_t(y)].position)) << y;
    worst = std::max(worst, std::fabs(subtracted[size_t(y)].position - truth[size_t(y)]));
  }
  EXPECT_LT(worst, 0.2);
}

TEST(Blur, UnitGainAndWidening) {
  GaussianKernel k(1.5);
  uint32_t total = 0;
  for (uint32_t w : k.weights) total += w;
  EXPECT_EQ(total, 16384u);
  EXPECT_EQ(k.radius, 5);
  for (Axis axis : {Axis::Rows, Axis::Columns}) {
    Frame<uint16_t> frame(90, 90);
    std::mt19937 rng(9);
    for (int l = 0; l < 90; ++l) frame.render_line(axis, l, {{45.3, 1.0, 200}}, 0, 256, &rng);
    std::vector<uint16_t> blurred(frame.pixels.size());
    std::vector<uint16_t> scratch;
    blur_along_axis(frame.view(), axis, k, blurred.data(), &scratch);
    ImageView<uint16_t> view{blurred.data(), 90, 90, 90};
    DetectorSettings s;
    s.axis = axis;
    PeakDetector d;
    std::vector<ProfileSample> before(90), after(90);
    d.detect(frame.view(), s, nullptr, before.data());
    d.detect(view, s, nullptr, after.data());
    for (int l = 0; l < 90; ++l) {
      EXPECT_NEAR(after[size_t(l)].position, 45.3, 0.02);
      /* FWHM grows as 2.3548 sqrt(sigma^2 + 1/12 + sigma_blur^2) */
      EXPECT_NEAR(after[size_t(l)].width, 2.3548 * std::sqrt(1.0 + 1.0 / 12 + 2.25), 0.2);
      EXPECT_LT(before[size_t(l)].width, after[size_t(l)].width);
    }
    /* a constant image stays constant (unit gain, replicated edges) */
    std::fill(frame.pixels.begin(), frame.pixels.end(), uint16_t(777));
    blur_along_axis(frame.view(), axis, k, blurred.data(), &scratch);
    for (uint16_t v : blurred) ASSERT_EQ(v, 777);
  }
}

TEST(FrameSum, MatchesAPlainLoop) {
  Frame<uint16_t> frame(33, 17);
  std::mt19937 rng(10);
  uint64_t expected = 0;
  for (auto &v : frame.pixels) expected += (v = uint16_t(rng()));
  EXPECT_EQ(frame_sum(frame.view()), expected);
}

}  // namespace

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/* ---- the stripe-end locator on synthetic profiles (issue 14) ---- */

static double normal_cdf(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

/* A lit segment [.., e] (or [e, ..]) blurred along the profile: strength P Phi((e - i) / sigma),
 * constant width and position; the end at the half-plateau crossing of the linear interpolation
 * between the last sample at or above P / 2 and the next, computed here independently. */
TEST(StripeEnds, HalfPlateauCrossingOfABlurredEnd) {
  const double plateau = 120, width = 4, sigma = 1.2;
  for (double e : {30.0, 30.3, 30.5, 30.85}) {
    std::vector<ProfileSample> profile(64, ProfileSample{kNaN, 0, 0, 0});
    std::vector<double> light(64, 0.0);
    for (int i = 0; i < 64; ++i) {
      const double high = normal_cdf((e - i) / sigma), low = normal_cdf((i - 8.4) / sigma);
      const double strength = plateau * std::min(high, low);
      if (strength < 3) continue;
      profile[size_t(i)] = ProfileSample{20.0f + 0.1f * float(i), float(strength), float(width), 0u};
      light[size_t(i)] = double(float(strength)) * width;
    }
    DetectorSettings s;
    s.min_relative_strength = 0.5;
    std::vector<float> scratch;
    locate_stripe_ends(profile.data(), 64, s, nullptr, &scratch);
    /* the analytic crossing of the sampled light: last sample >= half */
    const double half = 0.5 * plateau * width;
    int hi = int(std::floor(e + 0.5));
    while (light[size_t(hi)] < half) --hi;
    const double expected = hi + (light[size_t(hi)] - half) / (light[size_t(hi)] - light[size_t(hi) + 1]);
    ASSERT_TRUE(profile[size_t(hi)].flags & laser3d::kFlagEdgeHigh) << "e = " << e;
    const double located = hi + laser3d::edge_offset_high(profile[size_t(hi)].flags);
    EXPECT_NEAR(located, expected, 1.0 / 256 + 1e-6) << "e = " << e;
    EXPECT_NEAR(located, e, 0.03) << "e = " << e; /* Phi is nearly linear across its half */
    for (int i = hi + 1; i < 64; ++i) EXPECT_TRUE(std::isnan(profile[size_t(i)].position)) << i;
    /* the low end, at 8.4 */
    int lo = 8;
    while (light[size_t(lo)] < half) ++lo;
    ASSERT_TRUE(profile[size_t(lo)].flags & laser3d::kFlagEdgeLow);
    EXPECT_NEAR(lo - laser3d::edge_offset_low(profile[size_t(lo)].flags), 8.4, 0.03);
  }
}

/* The top's end, then the dim belt continuing the same positions: two segments, split at the
 * dip, the top ending at its own half plateau. */
TEST(StripeEnds, ALightDipInsideOneRowOfPositionsSplitsTheSegment) {
  const double sigma = 1.0, e = 40.4;
  std::vector<ProfileSample> profile(80);
  for (int i = 0; i < 80; ++i) {
    const double top = 150 * normal_cdf((e - i) / sigma), belt = 40 * normal_cdf((i - 44.0) / sigma);
    profile[size_t(i)] = ProfileSample{30.0f + 0.05f * float(i), float(top + belt), 4.0f, 0u};
  }
  DetectorSettings s;
  s.min_relative_strength = 0.5;
  s.part_edges = true;
  std::vector<float> scratch;
  locate_stripe_ends(profile.data(), 80, s, nullptr, &scratch);
  int high = -1, low = -1;
  for (int i = 0; i < 80; ++i) {
    if (profile[size_t(i)].flags & laser3d::kFlagEdgeHigh) high = i;
    if (i > 0 && (profile[size_t(i)].flags & laser3d::kFlagEdgeLow)) low = i;
  }
  ASSERT_GE(high, 0) << "the top's end was not found inside the segment";
  EXPECT_NEAR(high + laser3d::edge_offset_high(profile[size_t(high)].flags), e, 0.1);
  ASSERT_GT(low, high);
  EXPECT_NEAR(low - laser3d::edge_offset_low(profile[size_t(low)].flags), 44.0, 0.25);
}

/* A merged window: a top, a lit face steep in the image (12 rows over 0.7 column) and the belt,
 * rendered as blurred line segments; the columns beside the face hold one wide stripe whose
 * centroid lies between the surfaces. They must be NaN + merged, the top and the belt must end
 * at their corners, and no sample may lie off both surfaces. */
TEST(StripeEnds, MergedStripeAtALitFaceEndsEachSurfaceAtItsCorner) {
  struct P { double x, y; };
  const P top0{-5, 30}, corner_top{60.3, 40}, corner_belt{61.0, 52}, belt1{125, 62};
  const double sigma = 1.4;
  Frame<uint8_t> frame(120, 90);
  std::vector<double> image(size_t(120 * 90), kBackground);
  auto draw = [&](P a, P b, double peak) {
    const double length = std::hypot(b.x - a.x, b.y - a.y), step = 0.05;
    for (double t = 0; t < length; t += step) {
      const double x = a.x + (b.x - a.x) * t / length, y = a.y + (b.y - a.y) * t / length;
      for (int r = std::max(0, int(y) - 8); r < std::min(90, int(y) + 9); ++r)
        for (int c = std::max(0, int(x) - 8); c < std::min(120, int(x) + 9); ++c)
          image[size_t(r * 120 + c)] += peak * step / (std::sqrt(2 * M_PI) * sigma) *
                                        std::exp(-((c - x) * (c - x) + (r - y) * (r - y)) / (2 * sigma * sigma));
    }
  };
  draw(top0, corner_top, 150);
  draw(corner_top, corner_belt, 150);
  draw(corner_belt, belt1, 90);
  for (size_t i = 0; i < image.size(); ++i) frame.pixels[i] = uint8_t(std::lround(std::min(255.0, image[i])));
  DetectorSettings s;
  s.min_relative_strength = 0.5;
  s.part_edges = true;
  PeakDetector detector;
  std::vector<ProfileSample> out(120);
  detector.detect(frame.view(), s, nullptr, out.data());
  auto top_at = [&](double c) { return top0.y + (corner_top.y - top0.y) * (c - top0.x) / (corner_top.x - top0.x); };
  auto belt_at = [&](double c) { return corner_belt.y + (belt1.y - corner_belt.y) * (c - corner_belt.x) / (belt1.x - corner_belt.x); };
  int merged = 0, no_point = 0, high = -1, low = -1;
  for (int c = 5; c < 115; ++c) {
    const ProfileSample &p = out[size_t(c)];
    merged += (p.flags & laser3d::kFlagMerged) != 0;
    no_point += (p.flags & laser3d::kFlagMerged) && std::isnan(p.position);
    if (p.flags & laser3d::kFlagEdgeHigh) high = c;
    if ((p.flags & laser3d::kFlagEdgeLow) && low < 0 && c > 50) low = c;
    if (std::isfinite(p.position)) {
      EXPECT_LT(std::min(std::fabs(p.position - top_at(c)), std::fabs(p.position - belt_at(c))), 0.5)
          << "column " << c << " lies between the surfaces: " << p.position;
    }
  }
  EXPECT_GE(merged, 3) << "the wide stripe beside the face is not flagged";
  EXPECT_GE(no_point, 1) << "a merged column kept a point";
  ASSERT_GE(high, 0);
  ASSERT_GE(low, 0);
  EXPECT_NEAR(high + laser3d::edge_offset_high(out[size_t(high)].flags), corner_top.x, 0.25);
  EXPECT_NEAR(low - laser3d::edge_offset_low(out[size_t(low)].flags), corner_belt.x, 0.25);
  /* without the rule the same frame gives points between the surfaces */
  s.min_relative_strength = 0;
  detector.detect(frame.view(), s, nullptr, out.data());
  int between = 0;
  for (int c = 5; c < 115; ++c)
    between += std::isfinite(out[size_t(c)].position) &&
               std::min(std::fabs(out[size_t(c)].position - top_at(c)), std::fabs(out[size_t(c)].position - belt_at(c))) > 1;
  EXPECT_GE(between, 2);
}
