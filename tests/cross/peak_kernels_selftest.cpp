/* Cross-architecture self-test of the laserpeak kernels (plain C++17: no GStreamer, OpenCV or
 * gtest). Built natively, for aarch64 and for armhf Cortex-A8 NEON by tests/cross/run.sh and run
 * under qemu-user, so the vector code the compiler generates for each target (SSE2/AVX2 clones,
 * AArch64 NEON, ARMv7 NEON) is proven to give exactly the reference's answers:
 *
 *  - random rendered stripes (0-3 per line, sigma 0.5-4 px, peaks that saturate, noise, stripes
 *    partly outside the line), both axes, 8 and 16 bit, every method, policy, half-window
 *    (2 takes the generic window pass, 4 / 10 / 37 the column fast path), with and without
 *    polar valid ranges, automatic and absolute threshold, width gating: the vectorised and the
 *    reference implementation must return the same threshold and bit-identical profiles;
 *  - blur_along_axis, subtract_background and frame_sum against their formulas, evaluated here;
 *  - known answers: noise-free stripes at known sub-pixel centres (sigma 1.5 px, peak 200 DN)
 *    come out within 0.05 px (window-centroid, gaussian), with the expected FWHM.
 * Exit status 0 when every check passed. */
#include "peak_detect.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

using laser3d::ColumnRange;
using laser3d::ProfileSample;
using namespace laserpeak;

namespace {

int failures = 0;
int checks = 0;

void expect(bool ok, const char *what, const std::string &context) {
  ++checks;
  if (ok) return;
  ++failures;
  if (failures <= 20) std::printf("FAIL: %s (%s)\n", what, context.c_str());
}

/* Mean of peak * exp(-(x - c)^2 / (2 sigma^2)) over pixel i = [i - 0.5, i + 0.5]. */
double pixel_gaussian(int i, double centre, double sigma, double peak) {
  const double s = sigma * std::sqrt(2.0);
  return peak * sigma * std::sqrt(M_PI / 2) *
         (std::erf((i + 0.5 - centre) / s) - std::erf((i - 0.5 - centre) / s));
}

struct Stripe {
  double centre, sigma, peak;
};

template <class Pixel>
struct Frame {
  int width, height;
  std::vector<Pixel> pixels;
  Frame(int w, int h) : width(w), height(h), pixels(size_t(w) * size_t(h)) {}
  ImageView<Pixel> view() const { return {pixels.data(), width, height, size_t(width)}; }
  void render_line(Axis axis, int l, const std::vector<Stripe> &stripes, double background,
                   double noise, double scale, std::mt19937 *rng) {
    const int length = axis == Axis::Rows ? width : height;
    std::normal_distribution<double> gauss(0.0, 1.0);
    for (int i = 0; i < length; ++i) {
      double v = background;
      for (const Stripe &s : stripes) v += pixel_gaussian(i, s.centre, s.sigma, s.peak);
      v = v * scale + (noise > 0 ? gauss(*rng) * noise * scale : 0.0);
      const double top = double(std::numeric_limits<Pixel>::max());
      const Pixel p = Pixel(std::lround(std::min(std::max(v, 0.0), top)));
      if (axis == Axis::Rows)
        pixels[size_t(l) * size_t(width) + size_t(i)] = p;
      else
        pixels[size_t(i) * size_t(width) + size_t(l)] = p;
    }
  }
};

bool same_bits(const std::vector<ProfileSample> &a, const std::vector<ProfileSample> &b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(ProfileSample)) == 0;
}

template <class Pixel>
void check_implementations_agree(Axis axis, uint32_t seed) {
  std::mt19937 rng(seed);
  const double scale = sizeof(Pixel) == 2 ? 256.0 : 1.0;
  /* odd sizes exercise the vector loops' tails and the overlapping last block */
  Frame<Pixel> frame(axis == Axis::Rows ? 203 : 157, axis == Axis::Rows ? 61 : 97);
  const int lines = axis == Axis::Rows ? frame.height : frame.width;
  const int length = axis == Axis::Rows ? frame.width : frame.height;
  std::uniform_real_distribution<double> where(-2.0, length + 2.0), sigma(0.5, 4.0),
      peak(20.0, 300.0), noise(0.0, 6.0);
  std::uniform_int_distribution<int> count(0, 3);
  for (int l = 0; l < lines; ++l) {
    std::vector<Stripe> stripes;
    for (int k = count(rng); k > 0; --k) stripes.push_back({where(rng), sigma(rng), peak(rng)});
    frame.render_line(axis, l, stripes, 10.0, noise(rng), scale, &rng);
  }
  std::vector<ColumnRange> ranges(size_t(frame.width));
  std::uniform_int_distribution<int> edge(-3, frame.height + 3);
  for (auto &r : ranges) r = {edge(rng), edge(rng)}; /* some empty, some out of bounds */

  for (int half_window : {2, 4, 10, 37}) {
    for (Method method : {Method::WeightedAverage, Method::WindowCentroid, Method::Gaussian,
                          Method::Parabolic, Method::BlaisRioux}) {
      for (PeakPolicy policy : {PeakPolicy::Strongest, PeakPolicy::First, PeakPolicy::Last}) {
        for (bool with_ranges : {false, true}) {
          if (with_ranges && axis == Axis::Rows) continue;
          for (double threshold : {-1.0, 40.0 * scale}) {
            char context[160];
            std::snprintf(context, sizeof context, "%s %d-bit h=%d %s %s%s threshold %.0f",
                          axis == Axis::Rows ? "rows" : "columns", int(8 * sizeof(Pixel)),
                          half_window, to_string(method), to_string(policy),
                          with_ranges ? " ranges" : "", threshold);
            DetectorSettings s;
            s.axis = axis;
            s.method = method;
            s.policy = policy;
            s.half_window = half_window;
            s.threshold = threshold;
            s.max_width = policy == PeakPolicy::First ? 6.0 : 0.0; /* the gating path */
            s.min_width = policy == PeakPolicy::Last ? 1.5 : 0.0;
            s.max_gap = 3;
            PeakDetector vectorised, reference;
            std::vector<ProfileSample> a(static_cast<size_t>(lines)), b(static_cast<size_t>(lines));
            const ColumnRange *r = with_ranges ? ranges.data() : nullptr;
            const uint32_t ta = vectorised.detect(frame.view(), s, r, a.data(), Implementation::Vectorised);
            const uint32_t tb = reference.detect(frame.view(), s, r, b.data(), Implementation::Reference);
            expect(ta == tb, "same threshold", context);
            expect(same_bits(a, b), "bit-identical profiles", context);
            int found = 0;
            for (const auto &p : a) found += std::isfinite(p.position);
            expect(found > lines / 8, "the random frame has stripes", context);
          }
        }
      }
    }
  }
}

template <class Pixel>
void check_blur_and_helpers(uint32_t seed) {
  std::mt19937 rng(seed);
  for (Axis axis : {Axis::Rows, Axis::Columns}) {
    for (double sigma : {0.7, 1.0, 2.5}) {
      const int w = 37 + int(rng() % 90), h = 5 + int(rng() % 70);
      std::vector<Pixel> in(size_t(w) * size_t(h)), out(in.size()), scratch;
      for (auto &p : in) p = Pixel(rng());
      const ImageView<Pixel> view{in.data(), w, h, size_t(w)};
      const GaussianKernel kernel(sigma);
      blur_along_axis(view, axis, kernel, out.data(), &scratch);
      const int r = kernel.radius;
      bool ok = true;
      for (int y = 0; y < h && ok; ++y) {
        for (int x = 0; x < w; ++x) {
          uint32_t acc = 0;
          for (int k = -r; k <= r; ++k) {
            const int xx = axis == Axis::Rows ? std::clamp(x + k, 0, w - 1) : x;
            const int yy = axis == Axis::Columns ? std::clamp(y + k, 0, h - 1) : y;
            acc += kernel.weights[size_t(k + r)] * in[size_t(yy) * size_t(w) + size_t(xx)];
          }
          if (out[size_t(y) * size_t(w) + size_t(x)] != Pixel((acc + 8192u) >> 14)) ok = false;
        }
      }
      char context[96];
      std::snprintf(context, sizeof context, "%d-bit %s sigma %.1f %dx%d", int(8 * sizeof(Pixel)),
                    axis == Axis::Rows ? "rows" : "columns", sigma, w, h);
      expect(ok, "blur equals its fixed-point formula", context);
    }
  }
  const int w = 333, h = 17;
  std::vector<Pixel> a(size_t(w) * size_t(h)), b(a.size()), d(a.size());
  for (size_t i = 0; i < a.size(); ++i) {
    a[i] = Pixel(rng());
    b[i] = Pixel(rng());
  }
  subtract_background(ImageView<Pixel>{a.data(), w, h, size_t(w)},
                      ImageView<Pixel>{b.data(), w, h, size_t(w)}, d.data());
  bool ok = true;
  uint64_t total = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    ok = ok && d[i] == (a[i] > b[i] ? Pixel(a[i] - b[i]) : Pixel(0));
    total += a[i];
  }
  expect(ok, "subtract_background = max(a - b, 0)", sizeof(Pixel) == 1 ? "8-bit" : "16-bit");
  expect(frame_sum(ImageView<Pixel>{a.data(), w, h, size_t(w)}) == total, "frame_sum = plain sum",
         sizeof(Pixel) == 1 ? "8-bit" : "16-bit");
}

/* Known answers: noise-free stripes, sigma 1.5 px, peak 200 DN on 10 DN, centres k + 0.37 k'. */
template <class Pixel>
void check_known_answers(Axis axis) {
  const double scale = sizeof(Pixel) == 2 ? 256.0 : 1.0;
  Frame<Pixel> frame(axis == Axis::Rows ? 160 : 96, axis == Axis::Rows ? 64 : 120);
  const int lines = axis == Axis::Rows ? frame.height : frame.width;
  const int length = axis == Axis::Rows ? frame.width : frame.height;
  std::vector<double> truth;
  for (int l = 0; l < lines; ++l) {
    truth.push_back(20.0 + (length - 40.0) * l / lines + 0.137 * (l % 7));
    frame.render_line(axis, l, {{truth.back(), 1.5, 200}}, 10.0, 0.0, scale, nullptr);
  }
  const double fwhm = 2.0 * std::sqrt(2.0 * std::log(2.0)) * std::sqrt(1.5 * 1.5 + 1.0 / 12);
  for (Method method : {Method::WindowCentroid, Method::Gaussian}) {
    DetectorSettings s;
    s.axis = axis;
    s.method = method;
    PeakDetector detector;
    std::vector<ProfileSample> out(static_cast<size_t>(lines));
    detector.detect(frame.view(), s, nullptr, out.data());
    double worst = 0, worst_width = 0;
    for (int l = 0; l < lines; ++l) {
      worst = std::max(worst, std::fabs(out[size_t(l)].position - truth[size_t(l)]));
      worst_width = std::max(worst_width, std::fabs(out[size_t(l)].width - fwhm));
    }
    char context[128];
    std::snprintf(context, sizeof context, "%s %d-bit %s: worst error %.4f px, width error %.3f px",
                  axis == Axis::Rows ? "rows" : "columns", int(8 * sizeof(Pixel)),
                  to_string(method), worst, worst_width);
    expect(worst <= 0.05, "sub-pixel centre within 0.05 px", context);
    /* linear interpolation of the half-maximum crossings between samples of a sigma 1.5 px
     * Gaussian overestimates its FWHM by about 0.2 px (measured here: 0.20-0.21 px) */
    expect(worst_width <= 0.3, "FWHM within 0.3 px", context);
  }
}

}  // namespace

int main() {
  for (Axis axis : {Axis::Columns, Axis::Rows}) {
    check_implementations_agree<uint8_t>(axis, axis == Axis::Columns ? 21 : 23);
    check_implementations_agree<uint16_t>(axis, axis == Axis::Columns ? 22 : 24);
    check_known_answers<uint8_t>(axis);
    check_known_answers<uint16_t>(axis);
  }
  check_blur_and_helpers<uint8_t>(31);
  check_blur_and_helpers<uint16_t>(32);
  std::printf("peak_kernels_selftest: %d checks, %d failures\n", checks, failures);
  return failures == 0 ? 0 : 1;
}
