// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laserpeak benchmark and accuracy table.
 *
 * Speed (one thread, every variant in one run, same frames):
 *   640x480 GRAY8, one stripe per row (axis=rows) and 720x256 GRAY8 polar (axis=columns),
 *   stripe sigma 1.5 px, peak 200 DN on 10 DN, noise 3 DN;
 *   - read once: a plain sum over the frame (the memory-bandwidth floor);
 *   - Horus-style OpenCV detector: cv::threshold (to zero), 5x5 cv::GaussianBlur, argmax per
 *     line (cv::minMaxLoc), centre of mass +-8 (columns: cv::transpose first, then rows);
 *   - laserpeak window-centroid (automatic and absolute threshold), the other methods, the
 *     per-line reference scan, blur-sigma, background subtraction.
 *
 * Accuracy (--accuracy): bias and RMS error in px of every method over rendered stripes with
 * known random sub-pixel centres (sigma x peak x noise, 8 and 16 bit), as the markdown table of
 * docs/peak-methods.md.
 *
 * Usage:
 *   bench-laserpeak                        speed table (us/frame, ratios)
 *   bench-laserpeak --accuracy             accuracy table (markdown)
 *   bench-laserpeak --variant NAME [--frames N]
 *        runs N frames (default 100) of one variant inside laserpeak_bench_frames(), for
 *        valgrind --tool=callgrind --toggle-collect=laserpeak_bench_frames
 *   bench-laserpeak --list
 */
#include "callgrind_region.h"
#include "peak_detect.h"
#include "stripe_render.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <vector>

using laser3d::ProfileSample;
using namespace laserpeak;

namespace {

volatile uint64_t g_sum_sink = 0; /* keeps the read-once loop from being optimised away */
constexpr double kSigma = 1.5, kPeak = 200, kBackground = 10, kNoise = 3;

struct TestFrame {
  int width, height;
  Axis axis;
  std::vector<uint8_t> pixels, dark;
  std::vector<double> truth;
  ImageView<uint8_t> view() const { return {pixels.data(), width, height, size_t(width)}; }
  ImageView<uint8_t> dark_view() const { return {dark.data(), width, height, size_t(width)}; }
};

TestFrame make_frame(Axis axis) {
  TestFrame f;
  f.axis = axis;
  f.width = axis == Axis::Rows ? 640 : 720;
  f.height = axis == Axis::Rows ? 480 : 256;
  f.pixels.resize(size_t(f.width) * size_t(f.height));
  f.dark.resize(f.pixels.size());
  const int lines = axis == Axis::Rows ? f.height : f.width;
  const int length = axis == Axis::Rows ? f.width : f.height;
  std::mt19937 rng(2024);
  for (int l = 0; l < lines; ++l) {
    const double centre = axis == Axis::Rows ? 320 + 150 * std::sin(l / 70.0) + 0.37 * l / lines
                                             : 128 + 60 * std::sin(l * M_PI / 360 * 2) + 0.1;
    f.truth.push_back(centre);
    std::vector<double> line(size_t(length), kBackground), ambient = line;
    synthetic::add_stripe(&line, centre, kSigma, kPeak);
    uint8_t *start = axis == Axis::Rows ? f.pixels.data() + size_t(l) * size_t(f.width) : f.pixels.data() + l;
    uint8_t *dark = axis == Axis::Rows ? f.dark.data() + size_t(l) * size_t(f.width) : f.dark.data() + l;
    const ptrdiff_t step = axis == Axis::Rows ? 1 : f.width;
    synthetic::quantise<uint8_t>(line, kNoise, 1, &rng, start, step);
    synthetic::quantise<uint8_t>(ambient, kNoise, 1, &rng, dark, step);
  }
  return f;
}

/* The Horus-style detector: OpenCV calls as an OpenCV user writes them. */
class HorusDetector {
 public:
  void detect(const TestFrame &f, std::vector<float> *out) {
    cv::Mat image(f.height, f.width, CV_8UC1, const_cast<uint8_t *>(f.pixels.data()));
    cv::threshold(image, thresholded_, 25, 0, cv::THRESH_TOZERO);
    cv::GaussianBlur(thresholded_, blurred_, cv::Size(5, 5), 0);
    const cv::Mat *lines = &blurred_;
    if (f.axis == Axis::Columns) {
      cv::transpose(blurred_, transposed_);
      lines = &transposed_;
    }
    out->resize(size_t(lines->rows));
    for (int r = 0; r < lines->rows; ++r) {
      const cv::Mat row = lines->row(r);
      double max_value = 0;
      cv::Point max_at;
      cv::minMaxLoc(row, nullptr, &max_value, nullptr, &max_at);
      if (max_value <= 0) {
        (*out)[size_t(r)] = std::nanf("");
        continue;
      }
      const uint8_t *p = lines->ptr<uint8_t>(r);
      const int from = std::max(0, max_at.x - 8), to = std::min(lines->cols - 1, max_at.x + 8);
      double s0 = 0, s1 = 0;
      for (int i = from; i <= to; ++i) {
        s0 += p[i];
        s1 += double(i) * p[i];
      }
      (*out)[size_t(r)] = float(s1 / s0);
    }
  }

 private:
  cv::Mat thresholded_, blurred_, transposed_;
};

struct Variant {
  std::string name;
  std::string description;
  Axis axis;
  std::function<void(const TestFrame &)> run; /* one frame */
};

std::vector<Variant> variants(std::map<Axis, TestFrame> &frames) {
  static PeakDetector detector;
  static HorusDetector horus;
  static std::vector<ProfileSample> out(1024);
  static std::vector<float> horus_out;
  static std::vector<uint8_t> work, work2;
  static std::vector<uint8_t> scratch;
  (void)frames;
  std::vector<Variant> v;
  for (Axis axis : {Axis::Rows, Axis::Columns}) {
    const std::string tag = axis == Axis::Rows ? "rows" : "polar";
    auto ours = [axis](Method method, double threshold, Implementation impl) {
      return [axis, method, threshold, impl](const TestFrame &f) {
        DetectorSettings s;
        s.axis = axis;
        s.method = method;
        s.threshold = threshold;
        detector.detect(f.view(), s, nullptr, out.data(), impl);
      };
    };
    v.push_back({"read-" + tag, "read once (sum of all pixels)", axis,
                 [](const TestFrame &f) { g_sum_sink = frame_sum(f.view()); }});
    v.push_back({"horus-" + tag, "Horus-style OpenCV (threshold, 5x5 blur, argmax, CoM +-8)", axis,
                 [](const TestFrame &f) { horus.detect(f, &horus_out); }});
    v.push_back({"wc-" + tag, "window-centroid, automatic threshold", axis,
                 ours(Method::WindowCentroid, -1, Implementation::Vectorised)});
    v.push_back({"wc-abs-" + tag, "window-centroid, threshold=25", axis,
                 ours(Method::WindowCentroid, 25, Implementation::Vectorised)});
    v.push_back({"wc-ref-" + tag, "window-centroid, per-line reference scan", axis,
                 ours(Method::WindowCentroid, -1, Implementation::Reference)});
    v.push_back({"gaussian-" + tag, "gaussian", axis, ours(Method::Gaussian, -1, Implementation::Vectorised)});
    v.push_back({"parabolic-" + tag, "parabolic", axis, ours(Method::Parabolic, -1, Implementation::Vectorised)});
    v.push_back({"br-" + tag, "blais-rioux", axis, ours(Method::BlaisRioux, -1, Implementation::Vectorised)});
    v.push_back({"wa-" + tag, "weighted-average", axis,
                 ours(Method::WeightedAverage, -1, Implementation::Vectorised)});
    v.push_back({"blur-" + tag, "window-centroid + blur-sigma=1", axis, [axis](const TestFrame &f) {
                   static GaussianKernel kernel(1.0);
                   work.resize(f.pixels.size());
                   blur_along_axis(f.view(), axis, kernel, work.data(), &scratch);
                   DetectorSettings s;
                   s.axis = axis;
                   detector.detect(ImageView<uint8_t>{work.data(), f.width, f.height, size_t(f.width)}, s,
                                   nullptr, out.data());
                 }});
    v.push_back({"bg-" + tag, "window-centroid + background subtraction", axis, [axis](const TestFrame &f) {
                   work2.resize(f.pixels.size());
                   subtract_background(f.view(), f.dark_view(), work2.data());
                   DetectorSettings s;
                   s.axis = axis;
                   detector.detect(ImageView<uint8_t>{work2.data(), f.width, f.height, size_t(f.width)}, s,
                                   nullptr, out.data());
                 }});
  }
  return v;
}

}  // namespace

/* The loop callgrind measures (--toggle-collect=laserpeak_bench_frames). */
extern "C" __attribute__((noinline)) void laserpeak_bench_frames(const Variant *variant,
                                                                 const TestFrame *frame, int n) {
  for (int i = 0; i < n; ++i) variant->run(*frame);
}

namespace {

double time_us(const Variant &variant, const TestFrame &frame) {
  /* median over 9 batches of 40 frames: robust against the noisy shared machine */
  std::vector<double> batches;
  laserpeak_bench_frames(&variant, &frame, 5); /* warm-up */
  for (int b = 0; b < 9; ++b) {
    const auto t0 = std::chrono::steady_clock::now();
    laserpeak_bench_frames(&variant, &frame, 40);
    const auto t1 = std::chrono::steady_clock::now();
    batches.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count() / 40);
  }
  std::nth_element(batches.begin(), batches.begin() + 4, batches.end());
  return batches[4];
}

double rms_error(const TestFrame &f) {
  static PeakDetector detector;
  DetectorSettings s;
  s.axis = f.axis;
  std::vector<ProfileSample> out(f.truth.size());
  detector.detect(f.view(), s, nullptr, out.data());
  double sum2 = 0;
  for (size_t i = 0; i < out.size(); ++i) sum2 += std::pow(out[i].position - f.truth[i], 2);
  return std::sqrt(sum2 / double(out.size()));
}

int speed_table() {
  cv::setNumThreads(1);
  std::map<Axis, TestFrame> frames;
  frames[Axis::Rows] = make_frame(Axis::Rows);
  frames[Axis::Columns] = make_frame(Axis::Columns);
  const auto all = variants(frames);
  for (Axis axis : {Axis::Rows, Axis::Columns}) {
    const TestFrame &f = frames[axis];
    const std::string tag = axis == Axis::Rows ? "rows" : "polar";
    std::printf("\n%s: %dx%d GRAY8, axis=%s, one stripe per line (sigma %.1f px, peak %.0f DN, "
                "noise %.0f DN); window-centroid RMS error %.3f px\n",
                tag.c_str(), f.width, f.height, axis == Axis::Rows ? "rows" : "columns", kSigma,
                kPeak, kNoise, rms_error(f));
    std::map<std::string, double> us;
    for (const Variant &v : all)
      if (v.axis == axis) us[v.name] = time_us(v, f);
    const double read = us["read-" + tag], horus = us["horus-" + tag];
    std::printf("| variant | us/frame | vs Horus-style OpenCV | vs read once |\n|---|---:|---:|---:|\n");
    for (const Variant &v : all) {
      if (v.axis != axis) continue;
      const double t = us[v.name];
      std::printf("| %s (`%s`) | %.1f | %.2fx faster | %.2fx the read |\n", v.description.c_str(),
                  v.name.c_str(), t, horus / t, t / read);
    }
  }
  return 0;
}

template <class Pixel>
std::pair<double, double> accuracy_cell(Method method, double sigma, double peak, double noise,
                                        double threshold, int *detected) {
  const int lines = 2000, length = 64;
  const double scale = sizeof(Pixel) == 2 ? 256.0 : 1.0;
  std::vector<Pixel> pixels(size_t(lines) * length);
  std::vector<double> truth(static_cast<size_t>(lines));
  std::mt19937 rng(uint32_t(1000 * sigma + peak + 10 * noise));
  std::uniform_real_distribution<double> centre(24.0, 40.0);
  for (int l = 0; l < lines; ++l) {
    truth[size_t(l)] = centre(rng);
    std::vector<double> line(length, kBackground);
    synthetic::add_stripe(&line, truth[size_t(l)], sigma, peak);
    synthetic::quantise<Pixel>(line, noise, scale, &rng, pixels.data() + size_t(l) * length, 1);
  }
  DetectorSettings s;
  s.axis = Axis::Rows;
  s.method = method;
  s.threshold = threshold < 0 ? -1 : threshold * scale;
  PeakDetector detector;
  std::vector<ProfileSample> out(static_cast<size_t>(lines));
  detector.detect(ImageView<Pixel>{pixels.data(), length, lines, size_t(length)}, s, nullptr,
                  out.data());
  double sum = 0, sum2 = 0;
  int n = 0;
  for (int l = 0; l < lines; ++l) {
    if (!std::isfinite(out[size_t(l)].position)) continue;
    const double e = out[size_t(l)].position - truth[size_t(l)];
    sum += e;
    sum2 += e * e;
    ++n;
  }
  *detected = n;
  return n ? std::make_pair(sum / n, std::sqrt(sum2 / n)) : std::make_pair(double(NAN), double(NAN));
}

int accuracy_table() {
  std::printf("| method | sigma px | peak DN | noise DN | 8-bit bias px | 8-bit RMS px | "
              "16-bit bias px | 16-bit RMS px | detected |\n"
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  struct Row {
    Method method;
    double threshold;
    const char *label;
  };
  const Row rows[] = {{Method::WindowCentroid, -1, "window-centroid"},
                      {Method::Gaussian, -1, "gaussian"},
                      {Method::Parabolic, -1, "parabolic"},
                      {Method::BlaisRioux, -1, "blais-rioux"},
                      {Method::WeightedAverage, -1, "weighted-average"},
                      {Method::WindowCentroid, 0, "000 eq. 4 verbatim (window-centroid threshold=0)"}};
  for (const Row &r : rows) {
    for (double sigma : {0.8, 1.5, 3.0}) {
      for (double peak : {50.0, 200.0}) {
        for (double noise : {0.0, 1.0, 3.0, 8.0}) {
          if (r.threshold == 0 && sigma != 1.5) continue;
          int d8 = 0, d16 = 0;
          const auto a = accuracy_cell<uint8_t>(r.method, sigma, peak, noise, r.threshold, &d8);
          const auto b = accuracy_cell<uint16_t>(r.method, sigma, peak, noise, r.threshold, &d16);
          std::printf("| %s | %.1f | %.0f | %.0f | %+.4f | %.4f | %+.4f | %.4f | %.1f%% / %.1f%% |\n",
                      r.label, sigma, peak, noise, a.first, a.second, b.first, b.second,
                      100.0 * d8 / 2000, 100.0 * d16 / 2000);
        }
      }
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char **argv) {
  std::string variant;
  int frames = 100;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--accuracy") return accuracy_table();
    if (arg == "--variant" && i + 1 < argc) variant = argv[++i];
    else if (arg == "--frames" && i + 1 < argc) frames = std::atoi(argv[++i]);
    else if (arg == "--list") variant = "?";
    else {
      std::fprintf(stderr, "usage: %s [--accuracy | --variant NAME [--frames N] | --list]\n", argv[0]);
      return 2;
    }
  }
  if (variant.empty()) return speed_table();
  cv::setNumThreads(1);
  std::map<Axis, TestFrame> f;
  f[Axis::Rows] = make_frame(Axis::Rows);
  f[Axis::Columns] = make_frame(Axis::Columns);
  const std::vector<Variant> all = variants(f);
  if (variant == "?") {
    for (const Variant &v : all) std::printf("%s\t%s\n", v.name.c_str(), v.description.c_str());
    return 0;
  }
  /* NAME[,NAME...]: one counted call per variant, in this order (callgrind --dump-after) */
  for (const std::string &name : bench_split_list(variant)) {
    const Variant *found = nullptr;
    for (const Variant &v : all)
      if (v.name == name) found = &v;
    if (!found) {
      std::fprintf(stderr, "unknown variant %s (--list)\n", name.c_str());
      return 2;
    }
    bench_start_counting();
    laserpeak_bench_frames(found, &f[found->axis], frames);
    std::printf("%s: %d frames\n", found->name.c_str(), frames);
  }
  return 0;
}
