// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* Same answers as x86-64: this program runs in the native build and, under qemu-user, in the
 * arm64 and armhf cross builds (cross/run.sh), and compares what it computes with
 * tests/cross/x86-golden.txt, which the x86-64 build wrote:
 *
 *   LASER3D_WRITE_GOLDEN=1 meson test -C build x86_golden     (x86-64 only; then commit the file)
 *
 * Inputs are made with integer arithmetic only (a splitmix64 generator, integer stripe and ring
 * renderers, no libm), so every architecture sees the same bytes.
 *
 * Bit-identical, where the code promises it (64-bit FNV-1a hashes of the output bytes):
 *  - polarmap's remap kernels (every luma layout, nearest and bilinear, odd sizes and strides),
 *    with every kernel path this CPU has (x86-64: AVX2, AVX2 gather, SSE2; ARM: the NEON
 *    intrinsics kernel and the auto-vectorised portable one);
 *  - laserpeak's detector, vectorised and reference implementations (every method, both axes,
 *    8 and 16 bit, polar valid ranges, automatic threshold, gap filling);
 *  - multiviewstereo's box sum and best-K combination with the best-plane tracking (adds,
 *    compares and selects in a fixed order), with every kernel build this CPU has (x86-64: SSE2
 *    and AVX2 + FMA; ARM: NEON / VFP).
 * Within a tolerance, where floating point in libm / Eigen / OpenCV may round differently
 * (FMA contraction on ARM, glibc's FMA variants on x86-64):
 *  - the pipe chain polarmap ! laserpeak ! conetriangulate on an integer-rendered YUY2 ring
 *    (the polar LUT is built in double precision from the 002 camera file): profile positions
 *    within 1e-3 px, cloud points within 1e-3 mm, the pipe fit's diameter within 1e-4 mm;
 *  - the line chain laserpeak axis=rows ! linetriangulate (plane model) on an integer-rendered
 *    line: points within 1e-3 mm;
 *  - multiviewstereo's bilinear warp terms (a multiply-add that GCC contracts into FMA on
 *    AArch64 and in the AVX2 build) within 1e-4 DN^2, and the rig chain (view LUTs, polarmap's
 *    remap, the plane sweep of five integer-rendered views of a stepped scene) within 0.01 mm of
 *    depth (1/20 of the kernel's 0.2 mm RMS error on the face), the same pixels valid.
 * 1e-3 mm is 1/350 of 002's resolution (0.35 mm at r = 172 px): a difference that large would be
 * a bug, not rounding. Each comparison prints how many values were bit-identical and the largest
 * difference, the evidence quoted in docs/benchmarks.md (the x86-64 build itself must reproduce
 * every value exactly: that shows the file is current). */
#include "peak_detect.h"
#include "polar_kernels.h"
#if LASER3D_GOLDEN_MULTIVIEWSTEREO
#include "plane_sweep.h"
#include "rig_stereo.h"
#include "sweep_cases.h"
#include "sweep_kernels.h"

#include <laser3d/geometry/rig_model.h>
#endif

#include <laser3d/geometry/camera_model.h>
#include <laser3d/geometry/line_models.h>
#include <laser3d/gst/media.h>
#include <laser3d/gst/meta.h>
#include <laser3d/geometry/pipe_fit.h>
#include <laser3d/gst/pipe_fit_structure.h>
#include <laser3d/core/records.h>
#include <laser3d/calibration/model_files.h>

#include <gst/check/gstharness.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "test_util.h"

namespace {

using laser3d::CloudPoint;
using laser3d::ColumnRange;
using laser3d::ProfileSample;

/* ---- the golden file -------------------------------------------------------------------- */

struct Golden {
  std::map<std::string, std::string> hashes;                 /* key -> 16 hex digits */
  std::map<std::string, std::vector<double>> values;         /* key -> numbers */
  std::vector<std::string> order;                            /* keys in the order computed */
};

std::string golden_path() { return laser3d::test::source_root() + "/tests/cross/x86-golden.txt"; }
bool writing() { return std::getenv("LASER3D_WRITE_GOLDEN") != nullptr; }

Golden &computed() {
  static Golden g;
  return g;
}

const Golden &expected() {
  static const Golden g = [] {
    Golden out;
    std::ifstream in(golden_path());
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream words(line);
      std::string kind, key;
      words >> kind >> key;
      if (kind == "hash") {
        words >> out.hashes[key];
      } else if (kind == "values") {
        size_t n = 0;
        words >> n;
        std::vector<double> &v = out.values[key];
        std::string w;
        while (words >> w) v.push_back(w == "nan" ? NAN : std::strtod(w.c_str(), nullptr));
        if (v.size() != n) v.clear(); /* a truncated line fails the comparison */
      }
    }
    return out;
  }();
  return g;
}

uint64_t fnv1a(const void *data, size_t bytes, uint64_t h = 1469598103934665603ull) {
  const auto *p = static_cast<const uint8_t *>(data);
  for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

std::string hex(uint64_t h) {
  char s[17];
  std::snprintf(s, sizeof s, "%016" PRIx64, h);
  return s;
}

/* Records (writing) or checks (comparing) one hash. */
void check_hash(const std::string &key, uint64_t h) {
  Golden &c = computed();
  if (!c.hashes.count(key)) c.order.push_back(key);
  c.hashes[key] = hex(h);
  if (writing()) return;
  const auto it = expected().hashes.find(key);
  ASSERT_NE(it, expected().hashes.end()) << key << " is not in " << golden_path();
  EXPECT_EQ(hex(h), it->second) << key << ": not the x86-64 result";
}

/* Records or checks numbers within `tolerance` (NaN only matches NaN). */
void check_values(const std::string &key, const std::vector<double> &v, double tolerance) {
  Golden &c = computed();
  if (!c.values.count(key)) c.order.push_back(key);
  c.values[key] = v;
  if (writing()) return;
  const auto it = expected().values.find(key);
  ASSERT_NE(it, expected().values.end()) << key << " is not in " << golden_path();
  const std::vector<double> &x86 = it->second;
  ASSERT_EQ(v.size(), x86.size()) << key;
  size_t identical = 0, bad = 0;
  double largest = 0;
  for (size_t i = 0; i < v.size(); ++i) {
    if (std::isnan(v[i]) || std::isnan(x86[i])) {
      if (std::isnan(v[i]) && std::isnan(x86[i])) ++identical;
      else if (bad++ < 5) ADD_FAILURE() << key << "[" << i << "]: " << v[i] << ", x86-64 " << x86[i];
      continue;
    }
    /* the file holds floats (the records' type) with 9 significant digits and doubles with 17:
     * both parse back to the very value written */
    const bool is_float = v[i] == double(float(v[i]));
    const double d = is_float ? std::fabs(double(float(x86[i])) - v[i]) : std::fabs(x86[i] - v[i]);
    if (d == 0) ++identical;
    largest = std::max(largest, d);
    if (d > tolerance && bad++ < 5)
      ADD_FAILURE() << key << "[" << i << "]: " << v[i] << ", x86-64 " << x86[i] << " (tolerance "
                    << tolerance << ")";
  }
  EXPECT_EQ(bad, 0u) << key;
  std::printf("%s: %zu values, %zu identical to x86-64, largest difference %.3g (tolerance %.3g)\n",
              key.c_str(), v.size(), identical, largest, tolerance);
}

class GoldenWriter : public ::testing::Environment {
 public:
  void TearDown() override {
    if (!writing()) return;
#if !defined(__x86_64__)
    ADD_FAILURE() << "the golden results are x86-64's: write them with the native x86-64 build";
    return;
#endif
    const Golden &c = computed();
    const std::string tmp = golden_path() + ".tmp";
    {
      std::ofstream out(tmp);
      out << "# x86-64 results of tests/cross/test_x86_golden.cpp, written by\n"
             "#   LASER3D_WRITE_GOLDEN=1 meson test -C build x86_golden\n"
             "# and compared by the same test on every architecture (cross/run.sh arm64|armhf).\n"
             "# Not edited by hand.\n";
      char num[32];
      for (const std::string &key : c.order) {
        if (c.hashes.count(key)) {
          out << "hash " << key << " " << c.hashes.at(key) << "\n";
        } else {
          const auto &v = c.values.at(key);
          out << "values " << key << " " << v.size();
          for (double x : v) {
            if (std::isnan(x)) out << " nan";
            else {
              std::snprintf(num, sizeof num, x == double(float(x)) ? " %.9g" : " %.17g", x);
              out << num;
            }
          }
          out << "\n";
        }
      }
    }
    ASSERT_EQ(std::rename(tmp.c_str(), golden_path().c_str()), 0) << golden_path();
    std::printf("wrote %s (%zu results)\n", golden_path().c_str(), c.order.size());
  }
};
const auto *const golden_writer = ::testing::AddGlobalTestEnvironment(new GoldenWriter);

/* ---- deterministic inputs (integers only) ----------------------------------------------- */

struct SplitMix {
  uint64_t s;
  explicit SplitMix(uint64_t seed) : s(seed) {}
  uint64_t next() {
    uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  uint32_t below(uint32_t n) { return uint32_t(next() % n); }
};

/* floor(sqrt(v)) for 64-bit integers, exactly. */
uint64_t isqrt(uint64_t v) {
  uint64_t r = 0, bit = uint64_t(1) << 62;
  while (bit > v) bit >>= 2;
  while (bit) {
    if (v >= r + bit) {
      v -= r + bit;
      r = (r >> 1) + bit;
    } else {
      r >>= 1;
    }
    bit >>= 2;
  }
  return r;
}

/* A stripe across a line: `peak` at `centre` (1/256 px), falling off as an integer parabola
 * over about +-`half` px, clipped at 0. */
uint32_t stripe(int i, int64_t centre, int64_t peak, int half) {
  const int64_t d = int64_t(i) * 256 - centre;
  const int64_t fall = d * d * peak / (int64_t(half) * half * 65536);
  return uint32_t(std::max<int64_t>(0, peak - fall));
}

/* ---- polarmap kernels ------------------------------------------------------------------- */

polarmap::RemapTable random_table(polarmap::LumaLayout layout, polarmap::Interpolation interp,
                                  int width, int height, size_t stride, SplitMix &rng) {
  using namespace polarmap;
  RemapTable t;
  t.source = {width, height, layout, stride};
  t.out_width = 719;
  t.out_height = 61;
  t.interpolation = interp;
  const uint32_t max_x = uint32_t(interp == Interpolation::Bilinear ? width - 2 : width - 1);
  const uint32_t max_y = uint32_t(interp == Interpolation::Bilinear ? height - 2 : height - 1);
  for (int row = 0; row < t.out_height; ++row) {
    int column = 0;
    while (column < t.out_width) {
      const int length = std::min(t.out_width - column, 1 + int(rng.below(90)));
      Run run{uint16_t(row), uint16_t(column), uint16_t(length), uint16_t(rng.below(4) != 0),
              uint32_t(t.offset.size())};
      if (run.inside) {
        for (int i = 0; i < length; ++i) {
          const uint32_t x = rng.below(max_x + 1), y = rng.below(max_y + 1);
          t.offset.push_back(uint32_t(y * stride + x * uint32_t(luma_step(layout))));
          if (interp == Interpolation::Bilinear) {
            t.fx.push_back(uint8_t(rng.next()));
            t.fy.push_back(uint8_t(rng.next()));
          }
        }
      }
      t.runs.push_back(run);
      column += length;
    }
  }
  return t;
}

TEST(X86Golden, PolarmapKernelsBitIdentical) {
  using namespace polarmap;
  const struct {
    LumaLayout layout;
    const char *name;
  } layouts[] = {{LumaLayout::Gray8, "gray8"}, {LumaLayout::Gray16, "gray16"},
                 {LumaLayout::Yuy2, "yuy2"}, {LumaLayout::Uyvy, "uyvy"}};
  std::vector<KernelChoice> choices = {KernelChoice::Portable, KernelChoice::Auto};
#if defined(__x86_64__)
  choices.push_back(KernelChoice::Avx2);
  choices.push_back(KernelChoice::Avx2Gather);
#endif
  SplitMix rng(20261216);
  for (const auto &l : layouts) {
    for (Interpolation interp : {Interpolation::Nearest, Interpolation::Bilinear}) {
      const int width = 641, height = 479, step = luma_step(l.layout);
      const size_t stride = size_t(width) * size_t(step) + 24;
      std::vector<uint8_t> plane(stride * size_t(height));
      for (auto &b : plane) b = uint8_t(rng.next() >> 56);
      const RemapTable t = random_table(l.layout, interp, width, height, stride, rng);
      /* padded rows; 16-bit output rows stay 2-byte aligned (uint16_t stores) */
      const size_t out_stride =
          size_t(t.out_width) * size_t(output_bytes(l.layout)) + (output_bytes(l.layout) == 2 ? 4 : 3);
      const std::string key = std::string("polarmap.") + l.name +
                              (interp == Interpolation::Bilinear ? ".bilinear" : ".nearest");
      for (KernelChoice choice : choices) {
        select_kernels(choice);
        std::vector<uint8_t> out(out_stride * size_t(t.out_height), 0xAB);
        remap(t, plane.data(), out.data(), out_stride, l.layout == LumaLayout::Gray16 ? 4321 : 17);
        SCOPED_TRACE(kernel_path());
        check_hash(key, fnv1a(out.data(), out.size()));
      }
      select_kernels(KernelChoice::Auto);
    }
  }
}

/* ---- laserpeak detector ----------------------------------------------------------------- */

template <class Pixel>
std::vector<Pixel> stripe_frame(laserpeak::Axis axis, int width, int height, SplitMix &rng) {
  const int lines = axis == laserpeak::Axis::Rows ? height : width;
  const int length = axis == laserpeak::Axis::Rows ? width : height;
  const int64_t scale = sizeof(Pixel) == 2 ? 256 : 1;
  std::vector<Pixel> f(size_t(width) * size_t(height));
  for (int l = 0; l < lines; ++l) {
    /* 0-2 stripes a line, a wandering main one; 1 line in 16 empty (gaps to fill) */
    const int64_t main_centre = int64_t(length) * 128 + int64_t(l % 97 - 48) * 300 +
                                int64_t(rng.below(512));
    const bool empty = l % 16 == 5;
    const bool second = rng.below(5) == 0;
    const int64_t second_centre = int64_t(rng.below(uint32_t(length))) * 256;
    const int64_t peak = 60 + rng.below(180), half = 2 + int(rng.below(5));
    for (int i = 0; i < length; ++i) {
      int64_t v = 10 + rng.below(7);
      if (!empty) v += stripe(i, main_centre, peak, int(half));
      if (second) v += stripe(i, second_centre, peak / 2, 3);
      v = std::min<int64_t>(v * scale, int64_t(std::numeric_limits<Pixel>::max()));
      const size_t at = axis == laserpeak::Axis::Rows ? size_t(l) * size_t(width) + size_t(i)
                                                       : size_t(i) * size_t(width) + size_t(l);
      f[at] = Pixel(v);
    }
  }
  return f;
}

template <class Pixel>
void check_detector(laserpeak::Axis axis, const char *name) {
  using namespace laserpeak;
  SplitMix rng(axis == Axis::Rows ? 7 : 11);
  const int width = axis == Axis::Rows ? 640 : 720, height = axis == Axis::Rows ? 480 : 256;
  const std::vector<Pixel> frame = stripe_frame<Pixel>(axis, width, height, rng);
  const ImageView<Pixel> view{frame.data(), width, height, size_t(width)};
  std::vector<ColumnRange> ranges(static_cast<size_t>(width));
  for (int c = 0; c < width; ++c) ranges[size_t(c)] = {int(c % 13), height - 1 - int(c % 29)};
  const int lines = axis == Axis::Rows ? height : width;
  for (Method method : {Method::WeightedAverage, Method::WindowCentroid, Method::Gaussian,
                        Method::Parabolic, Method::BlaisRioux}) {
    for (int half_window : {3, 10}) {
      for (bool with_ranges : {false, true}) {
        if (with_ranges && axis == Axis::Rows) continue;
        DetectorSettings s;
        s.axis = axis;
        s.method = method;
        s.half_window = half_window;
        s.max_gap = 4;
        s.wrap = with_ranges;
        const std::string key = std::string("laserpeak.") + name + "." + to_string(method) +
                                ".h" + std::to_string(half_window) + (with_ranges ? ".ranges" : "");
        for (Implementation impl : {Implementation::Vectorised, Implementation::Reference}) {
          SCOPED_TRACE(impl == Implementation::Vectorised ? "vectorised" : "reference");
          PeakDetector detector;
          std::vector<ProfileSample> out(static_cast<size_t>(lines));
          const uint32_t threshold =
              detector.detect(view, s, with_ranges ? ranges.data() : nullptr, out.data(), impl);
          check_hash(key, fnv1a(out.data(), out.size() * sizeof(ProfileSample), threshold));
        }
      }
    }
  }
}

TEST(X86Golden, LaserpeakColumns8BitIdentical) { check_detector<uint8_t>(laserpeak::Axis::Columns, "columns8"); }
TEST(X86Golden, LaserpeakColumns16BitIdentical) { check_detector<uint16_t>(laserpeak::Axis::Columns, "columns16"); }
TEST(X86Golden, LaserpeakRows8BitIdentical) { check_detector<uint8_t>(laserpeak::Axis::Rows, "rows8"); }
TEST(X86Golden, LaserpeakRows16BitIdentical) { check_detector<uint16_t>(laserpeak::Axis::Rows, "rows16"); }

/* ---- the chains, through the elements ---------------------------------------------------- */

std::string calib(const char *name) { return laser3d::test::source_root() + "/pipelines/calib/" + name; }

/* YUY2 640x480: a thin bright ring of radius 172 px around (326, 236.5) (the 002 camera's
 * principal point is near the image centre: an off-axis sensor), on a noisy dark background. */
GstBuffer *ring_frame(int index) {
  const int w = 640, h = 480;
  GstBuffer *b = gst_buffer_new_allocate(nullptr, size_t(w) * size_t(h) * 2, nullptr);
  GstMapInfo map;
  gst_buffer_map(b, &map, GST_MAP_WRITE);
  SplitMix rng(uint64_t(100 + index));
  const int64_t cx = 326 * 256 + index * 40, cy = 236 * 256 + 128, radius = 172 * 256 + index * 64;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int64_t dx = int64_t(x) * 256 + 128 - cx, dy = int64_t(y) * 256 + 128 - cy;
      const int64_t d = int64_t(isqrt(uint64_t(dx * dx + dy * dy)));
      /* the wiring's shadow: no laser in a 12 deg sector at the bottom left */
      const bool shadow = dx < 0 && dy > 0 && -dx * 100 < dy * 21 && dy * 100 < -dx * 477;
      int64_t v = 12 + rng.below(9);
      if (!shadow) v += stripe(0, d - radius, 200, 2);
      uint8_t *p = map.data + (size_t(y) * size_t(w) + size_t(x)) * 2;
      p[0] = uint8_t(std::min<int64_t>(v, 255));
      p[1] = 128;
    }
  }
  gst_buffer_unmap(b, &map);
  GST_BUFFER_PTS(b) = GST_BUFFER_DTS(b) = GstClockTime(index) * GST_SECOND / 15;
  GST_BUFFER_DURATION(b) = GST_SECOND / 15;
  return b;
}

std::vector<double> cloud_values(GstBuffer *out) {
  laser3d::CloudView v(out, GST_MAP_READ);
  std::vector<double> xyz;
  for (const CloudPoint &p : v) {
    xyz.push_back(p.x);
    xyz.push_back(p.y);
    xyz.push_back(p.z);
  }
  return xyz;
}

TEST(X86Golden, PipeChainWithinTolerance) {
  const std::string chain = "polarmap camera-file=" + calib("pirate-camera-640x480.yaml") +
                            " radius-min=120 ! laserpeak";
  const char *caps = "video/x-raw,format=YUY2,width=640,height=480,framerate=15/1";
  GstHarness *profile = gst_harness_new_parse(chain.c_str());
  GstHarness *cloud = gst_harness_new_parse(
      (chain + " ! conetriangulate sensor-file=" + calib("pirate-sensor.yaml")).c_str());
  gst_harness_set_src_caps_str(profile, caps);
  gst_harness_set_src_caps_str(cloud, caps);
  std::vector<double> positions, points, diameters;
  for (int i = 0; i < 4; ++i) {
    ASSERT_EQ(gst_harness_push(profile, ring_frame(i)), GST_FLOW_OK);
    ASSERT_EQ(gst_harness_push(cloud, ring_frame(i)), GST_FLOW_OK);
    GstBuffer *p = gst_harness_pull(profile);
    GstBuffer *c = gst_harness_pull(cloud);
    ASSERT_TRUE(p && c);
    {
      laser3d::ProfileView v(p, GST_MAP_READ);
      ASSERT_EQ(v.size(), 720u);
      for (const ProfileSample &s : v) positions.push_back(s.position);
    }
    const std::vector<double> xyz = cloud_values(c);
    points.insert(points.end(), xyz.begin(), xyz.end());
    const GstStructure *meta = laser3d::find_structure_meta(c, laser3d::kPipeFitMeta);
    ASSERT_TRUE(meta);
    const auto fit = laser3d::pipe_fit_from_structure(meta);
    ASSERT_TRUE(fit && fit->valid) << (fit ? fit->reason : "no fit");
    diameters.push_back(fit->diameter_mm());
    gst_buffer_unref(p);
    gst_buffer_unref(c);
  }
  gst_harness_teardown(profile);
  gst_harness_teardown(cloud);
  check_values("pipe.profile.position", positions, 1e-3);
  check_values("pipe.cloud.xyz", points, 1e-3);
  check_values("pipe.fit.diameter", diameters, 1e-4);
}

/* GRAY8 640x480: a laser line crossing every row near column 300 + row/8, as the conveyor
 * camera sees the sheet over a flat belt with one step. */
GstBuffer *line_frame(int index) {
  const int w = 640, h = 480;
  GstBuffer *b = gst_buffer_new_allocate(nullptr, size_t(w) * size_t(h), nullptr);
  GstMapInfo map;
  gst_buffer_map(b, &map, GST_MAP_WRITE);
  SplitMix rng(uint64_t(200 + index));
  for (int y = 0; y < h; ++y) {
    const int64_t centre = (300 * 256 + int64_t(y) * 32 + (y > 200 && y < 320 ? -40 * 256 : 0)) +
                           index * 100;
    for (int x = 0; x < w; ++x) {
      const int64_t v = 8 + rng.below(7) + stripe(x, centre, 180, 3);
      map.data[size_t(y) * size_t(w) + size_t(x)] = uint8_t(std::min<int64_t>(v, 255));
    }
  }
  gst_buffer_unmap(b, &map);
  GST_BUFFER_PTS(b) = GST_BUFFER_DTS(b) = GstClockTime(index) * GST_SECOND / 30;
  GST_BUFFER_DURATION(b) = GST_SECOND / 30;
  return b;
}

TEST(X86Golden, LineChainWithinTolerance) {
  laser3d::test::TempDir dir;
  /* a sheet 40 deg off the camera axis, 300 mm away (written here: no scene model involved) */
  laser3d::LaserPlaneModel plane;
  plane.normal = Eigen::Vector3d(0.642787609686539, 0, -0.766044443118978);
  plane.distance_mm = -229.813332935693;
  laser3d::save_model_file(plane, dir.file("plane.yaml"));
  GstHarness *h = gst_harness_new_parse(
      ("laserpeak axis=rows ! linetriangulate calibration-file=" + dir.file("plane.yaml") +
       " camera-file=" + calib("conveyor-camera-640x480.yaml") + " speed=50")
          .c_str());
  gst_harness_set_src_caps_str(h, "video/x-raw,format=GRAY8,width=640,height=480,framerate=30/1");
  std::vector<double> points;
  for (int i = 0; i < 4; ++i) {
    ASSERT_EQ(gst_harness_push(h, line_frame(i)), GST_FLOW_OK);
    GstBuffer *c = gst_harness_pull(h);
    ASSERT_TRUE(c);
    const std::vector<double> xyz = cloud_values(c);
    size_t finite = 0;
    for (double v : xyz) finite += std::isfinite(v);
    EXPECT_GT(finite, xyz.size() * 9 / 10) << "the line is seen on (nearly) every row";
    points.insert(points.end(), xyz.begin(), xyz.end());
    gst_buffer_unref(c);
  }
  gst_harness_teardown(h);
  check_values("line.cloud.xyz", points, 1e-3);
}

/* ---- multiviewstereo (001's rig) --------------------------------------------------------- */

#if LASER3D_GOLDEN_MULTIVIEWSTEREO

/* Every sweep-kernel build this CPU runs. */
std::vector<const multiviewstereo::KernelTable *> sweep_tables() {
  std::vector<const multiviewstereo::KernelTable *> tables{&multiviewstereo::portable_kernels()};
#if MULTIVIEWSTEREO_HAVE_AVX2
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))
    tables.push_back(&multiviewstereo::avx2_kernels());
#endif
  return tables;
}

/* Floats in [-4, 4] in steps of 1/512: exact on every architecture. */
void fill(std::vector<float> &v, SplitMix &rng) {
  for (float &x : v) x = float(int(rng.below(4097)) - 2048) / 512.f;
}

TEST(X86Golden, SweepWarpWithinTolerance) {
  using namespace multiviewstereo;
  for (const KernelTable *k : sweep_tables()) {
    SCOPED_TRACE(k->name);
    SplitMix rng(1101);
    /* values in steps of 1/512, weights in steps of 1/256: exact on every architecture */
    laser3d::test::WarpCase w([&] { return float(int(rng.below(4097)) - 2048) / 512.f; },
                              [&] { return float(rng.below(257)) / 256.f; });
    for (bool squared : {false, true}) {
      (squared ? k->warp_sqdiff : k->warp_product)(w.job());
      std::vector<double> values;
      for (int i = 0; i < w.rows; ++i)
        for (int c = 0; c < w.cols; ++c) values.push_back(w.terms[size_t(i) * w.terms_stride() + size_t(c)]);
      check_values(squared ? "sweep.warp.sqdiff" : "sweep.warp.product", values, 1e-4);
    }
  }
}

TEST(X86Golden, SweepBoxSumBitIdentical) {
  using namespace multiviewstereo;
  for (const KernelTable *k : sweep_tables()) {
    SCOPED_TRACE(k->name);
    SplitMix rng(1102);
    for (int r : {1, 3, 4, 7}) {
      const int th = 20, tw = 48, cols = tw + 2 * r, rows = th + 2 * r;
      const size_t stride = size_t(cols + 2 * kPad);
      std::vector<float> terms(size_t(rows) * stride), out(size_t(th) * tw), scratch(3 * size_t(cols + kPad));
      fill(terms, rng);
      k->box_sum(terms.data(), stride, th, tw, r, 1.f / float((2 * r + 1) * (2 * r + 1)), out.data(),
                 scratch.data());
      check_hash("sweep.box_sum.r" + std::to_string(r), fnv1a(out.data(), out.size() * sizeof(float)));
    }
  }
}

TEST(X86Golden, SweepCombineTrackBitIdentical) {
  using namespace multiviewstereo;
  for (const KernelTable *k : sweep_tables()) {
    SCOPED_TRACE(k->name);
    SplitMix rng(1103);
    const int th = 6, tw = 32, m = 4, planes = 9;
    const size_t n = size_t(th) * tw;
    for (int best : {1, 3, 4}) {
      std::vector<float> scores(size_t(m) * n), sort_rows(size_t(m) * tw), combined(tw);
      const TrackBuffers track(n);
      const TrackState &ts = track.state();
      std::vector<float *> views(m), sorted(m);
      for (int j = 0; j < m; ++j) {
        views[size_t(j)] = scores.data() + size_t(j) * n;
        sorted[size_t(j)] = sort_rows.data() + size_t(j) * tw;
      }
      std::vector<int32_t> first(size_t(m) * th), last(size_t(m) * th);
      int from = 0;
      for (int p = 0; p < planes; ++p) {
        fill(scores, rng);
        for (int j = 0; j < m; ++j)
          for (int o = 0; o < th; ++o) {
            first[size_t(j) * th + size_t(o)] = (j * 3 + o + p) % 9;
            last[size_t(j) * th + size_t(o)] = tw - 1 - (j + 2 * o + p) % 7;
          }
        k->combine_track(views.data(), m, best, first.data(), last.data(), th, tw, float(p), ts, from, sorted.data(),
                         combined.data());
        from = 1 - from;
      }
      k->track_end(int(n), ts, from);
      const std::vector<float> &state = track.storage();
      check_hash("sweep.combine_track.k" + std::to_string(best), fnv1a(state.data(), state.size() * sizeof(float)));
    }
  }
}

/* The rig chain on five integer-rendered views of a stepped scene: a textured wall at
 * kFar mm and a textured box face at kNear mm over a rectangle of the reference image, seen by
 * ideal pinhole cameras in 001's '+' (75 mm, no rotation). f = 336 px makes both disparities
 * whole pixels (f B / Z = 60 and 70 px), so every view is the reference's texture shifted by an
 * integer (occlusion exact); each camera has its own integer gain and offset. */
constexpr int kRigWidth = 320, kRigHeight = 240;
constexpr int kRigFocal = 336, kFar = 420, kNear = 360;
constexpr int kBoxX0 = 110, kBoxX1 = 210, kBoxY0 = 80, kBoxY1 = 160; /* reference pixels */
const int kCentres[5][2] = {{0, 0}, {-75, 0}, {75, 0}, {0, -75}, {0, 75}};

/* A band-limited integer texture: 3x3 sums of a hash, 0..2295. */
int texture(int64_t x, int64_t y, uint64_t seed) {
  int sum = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      SplitMix h(seed ^ (uint64_t(x + dx + 100000) * 0x1F123BB5ull) ^ (uint64_t(y + dy + 100000) << 32));
      sum += int(h.next() >> 56);
    }
  return sum;
}

std::vector<uint8_t> rig_view(int camera) {
  std::vector<uint8_t> image(size_t(kRigWidth) * kRigHeight);
  /* pixel (u, v) of camera j shows the reference pixel (u - s, v - t), s = -f C_x / Z */
  const int near_sx = -kRigFocal * kCentres[camera][0] / kNear, near_sy = -kRigFocal * kCentres[camera][1] / kNear;
  const int far_sx = -kRigFocal * kCentres[camera][0] / kFar, far_sy = -kRigFocal * kCentres[camera][1] / kFar;
  for (int v = 0; v < kRigHeight; ++v)
    for (int u = 0; u < kRigWidth; ++u) {
      const int bu = u - near_sx, bv = v - near_sy;
      const bool box = bu >= kBoxX0 && bu < kBoxX1 && bv >= kBoxY0 && bv < kBoxY1;
      const int t = box ? texture(bu, bv, 77) : texture(u - far_sx, v - far_sy, 5);
      const int value = 30 + t * 190 / 2295;
      image[size_t(v) * kRigWidth + size_t(u)] = uint8_t(value * (92 + 4 * camera) / 100 + camera % 3);
    }
  return image;
}

TEST(X86Golden, RigChainWithinTolerance) {
  using namespace multiviewstereo;
  static_assert(kRigFocal * 75 % kFar == 0 && kRigFocal * 75 % kNear == 0, "whole-pixel disparities");
  laser3d::Rig rig;
  for (int c = 0; c < 5; ++c) {
    laser3d::RigCamera rc;
    rc.name = "camera " + std::to_string(c);
    rc.camera = laser3d::CameraModel::ideal(kRigWidth, kRigHeight, kRigFocal, (kRigWidth - 1) / 2.0,
                                            (kRigHeight - 1) / 2.0);
    rc.translation_mm = -Eigen::Vector3d(kCentres[c][0], kCentres[c][1], 0); /* t = -R C */
    rig.cameras.push_back(rc);
  }
  rig.validate();
  std::vector<std::vector<uint8_t>> views;
  std::vector<const uint8_t *> planes;
  for (int c = 0; c < 5; ++c) views.push_back(rig_view(c));
  for (const auto &v : views) planes.push_back(v.data());
  SweepSettings settings;
  settings.min_depth_mm = 330;
  settings.max_depth_mm = 520;
  const std::vector<StreamLayout> layouts(5, StreamLayout{polarmap::LumaLayout::Gray8, size_t(kRigWidth)});
  for (KernelChoice choice : {KernelChoice::Portable, KernelChoice::Auto}) {
    select_kernels(choice);
    SCOPED_TRACE(kernel_path());
    RigStereo stereo(rig, {0, 1, 2, 3, 4}, settings, layouts);
    SweepOutput out;
    stereo.compute(planes, &out);
    ASSERT_EQ(out.depth_mm.size(), size_t(kRigWidth) * kRigHeight);
    /* the truth first (the golden file must hold a right answer, not only a repeatable one).
     * Planes are 7 mm apart at 420 mm here, and on these fronto-parallel surfaces at exactly
     * whole-pixel disparities the parabola's sub-plane estimate leans towards the nearest plane
     * (measured: mean -0.59 mm, 94 % within 1 mm, 99.6 % within 3 mm). */
    size_t valid = 0, within_1 = 0, within_3 = 0;
    for (int v = 0; v < kRigHeight; ++v)
      for (int u = 0; u < kRigWidth; ++u) {
        const float d = out.depth_mm[size_t(v) * kRigWidth + size_t(u)];
        if (!std::isfinite(d)) continue;
        const bool box = u >= kBoxX0 && u < kBoxX1 && v >= kBoxY0 && v < kBoxY1;
        const double error = std::abs(d - (box ? kNear : kFar));
        ++valid;
        within_1 += error < 1.0;
        within_3 += error < 3.0;
      }
    std::printf("rig chain (%s): %zu of %d pixels with a depth, %zu of them within 1 mm of the truth, %zu within "
                "3 mm\n",
                kernel_path(), valid, kRigWidth * kRigHeight, within_1, within_3);
    EXPECT_GT(valid, size_t(kRigWidth * kRigHeight) / 2);
    EXPECT_GT(double(within_1), 0.90 * double(valid));
    EXPECT_GT(double(within_3), 0.99 * double(valid));
    check_values("multiviewstereo.rig.depth", std::vector<double>(out.depth_mm.begin(), out.depth_mm.end()), 0.01);
  }
  select_kernels(KernelChoice::Auto);
}

#endif  // LASER3D_GOLDEN_MULTIVIEWSTEREO

}  // namespace
