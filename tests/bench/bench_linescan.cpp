// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* The line-laser scanner chain of 000, one core: camera frame -> laserpeak axis=columns ->
 * linetriangulate -> cloud, at 480x360 (000's webcam) and 640x480, against 000's own method
 * written with OpenCV calls in the same run (the "0.5 s per image" of its shortage 1):
 *
 *   000 (OpenCV): cv::cvtColor BGR -> gray (000 captures colour), 5x5 cv::GaussianBlur, per
 *                 line cv::minMaxLoc (the brightest pixel), the +-10 px weighted centre of
 *                 000's centreIndex formula, then eq. 1-3 (quadratic polynomials) per sample;
 *   000 from gray: the same without the colour conversion;
 *   ours:         the elements themselves (laserpeak window-centroid, automatic threshold, and
 *                 linetriangulate with the plane or the polynomial model), pushed buffer by
 *                 buffer from this thread through real pads, so GStreamer's per-buffer cost is
 *                 included; and linetriangulate alone on laserpeak's profiles.
 * Frames: laserscenesrc's conveyor (blocks at 50 mm/s, default noise), rendered once with
 * laser3d::Scene, 16 frames cycled. OpenCV's thread pool is off (cv::setNumThreads(0)); each
 * figure is the best of 5 rounds of 48 frames (the machine is shared and noisy).
 *
 * Usage:
 *   bench-linescan                      the table (us/frame, frames/s, ratios)
 *   bench-linescan --variant NAME --size WxH [--frames N]
 *        runs N frames (default 100) of one variant inside linescan_bench_frames(), for
 *        valgrind --tool=callgrind --toggle-collect=linescan_bench_frames (Ir / N = per frame)
 *   bench-linescan --list
 * GST_PLUGIN_PATH must hold the laserpeak and linescan plugins (meson devenv, tests/bench/run.sh).
 */
#include "callgrind_region.h"

#include <laser3d/calibration/model_files.h>
#include <laser3d/geometry/camera_model.h>
#include <laser3d/geometry/line_models.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>
#include <laser3d/simulation/scene.h>

#include <gst/gst.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <vector>

using namespace laser3d;

namespace {

constexpr int kFrames = 16;
volatile float g_sink = 0; /* keeps results alive */

struct Size {
  int width, height;
};

/* ---- frames and calibration files ------------------------------------------------------ */

struct Setup {
  Size size{};
  std::vector<cv::Mat> gray, bgr;
  std::string dir, plane_file, poly_file, camera_file;
  LinePolynomialModel poly; /* for the 000 baseline too */
};

Setup make_setup(Size size) {
  Setup s;
  s.size = size;
  SceneParams params = SceneParams::defaults(SceneKind::Conveyor);
  params.conveyor.objects = ConveyorParams::preset(ConveyorPreset::Blocks);
  const Scene scene(params, size.width, size.height);
  std::vector<float> luma(size_t(size.width) * size_t(size.height));
  for (int k = 0; k < kFrames; ++k) {
    /* frames 20..35 at 30 fps: the blocks are under the line */
    scene.render(uint64_t(20 + k), (20 + k) / 30.0, luma.data(), size_t(size.width));
    cv::Mat gray(size.height, size.width, CV_8UC1);
    quantize_luma(luma.data(), size_t(size.width), size.width, size.height, SceneFormat::Gray8,
                  gray.data, gray.step);
    cv::Mat bgr;
    cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
    s.gray.push_back(gray);
    s.bgr.push_back(bgr);
  }
  char tmpl[] = "/tmp/bench-linescan-XXXXXX";
  s.dir = mkdtemp(tmpl);
  s.camera_file = s.dir + "/camera.yaml";
  s.plane_file = s.dir + "/plane.yaml";
  s.poly_file = s.dir + "/poly.yaml";
  save_model_file(conveyor_camera(), s.camera_file);
  /* the true sheet and pose (speed matters here, not calibration) */
  const Eigen::Isometry3d c2w = params.conveyor.camera.camera_to_world();
  const Eigen::Vector3d n_w = params.conveyor.laser.normal();
  LaserPlaneModel plane;
  plane.normal = c2w.linear().transpose() * n_w;
  plane.distance_mm = n_w.dot(params.conveyor.laser.origin_mm - c2w.translation());
  plane.set_camera_to_world(c2w);
  save_model_file(plane, s.plane_file);
  /* a quadratic of the size of the calibrated one (000 eq. 1-3) */
  s.poly.image_width = size.width;
  s.poly.image_height = size.height;
  s.poly.geometry = ProfileGeometry::Columns;
  s.poly.undistorted = true;
  const double k = size.width / 640.0;
  s.poly.reference_across_px = 273.6 * k;
  s.poly.reference_along_px = 318.6 * k;
  s.poly.height_mm = {0.024, -1.372 / k, -0.00312 / (k * k)};
  s.poly.ratio_mm_per_px = {0.7386 / k, 0.00214 / (k * k), 6.8e-6 / (k * k * k)};
  s.poly.x_offset_range_px = std::make_pair(-60.0 * k, 2.0 * k);
  save_model_file(s.poly, s.poly_file);
  return s;
}

void remove_setup(const Setup &s) {
  for (const std::string &f : {s.camera_file, s.plane_file, s.poly_file}) ::unlink(f.c_str());
  ::rmdir(s.dir.c_str());
}

/* ---- 000's method with OpenCV ---------------------------------------------------------- */

/* One frame as 000 processes it: grey image, Gaussian blur, for each image line (a column of
 * our image, where the line runs across) the brightest pixel and the weighted centre of
 * +-10 px around it, then Z, ratio and Y by the quadratic polynomials. */
float method_000(const cv::Mat &input, bool colour, const LinePolynomialModel &m,
                 std::vector<cv::Point3f> &out) {
  cv::Mat gray, blurred, lines;
  if (colour)
    cv::cvtColor(input, gray, cv::COLOR_BGR2GRAY);
  else
    gray = input;
  cv::GaussianBlur(gray, blurred, cv::Size(5, 5), 0);
  cv::transpose(blurred, lines); /* one image column per row: contiguous for minMaxLoc */
  out.resize(size_t(lines.rows));
  float checksum = 0;
  for (int i = 0; i < lines.rows; ++i) {
    const cv::Mat line = lines.row(i);
    double max_value = 0;
    cv::Point max_at;
    cv::minMaxLoc(line, nullptr, &max_value, nullptr, &max_at);
    const int from = std::max(0, max_at.x - 10), to = std::min(lines.cols - 1, max_at.x + 10);
    double sum = 0, weighted = 0;
    for (int j = from; j <= to; ++j) {
      const double g = line.at<uint8_t>(j);
      sum += g;
      weighted += j * g;
    }
    if (!(sum > 0)) {
      out[size_t(i)] = cv::Point3f(NAN, NAN, NAN);
      continue;
    }
    const double centre = weighted / sum; /* 000's centreIndex */
    const double y_offset = i - m.reference_along_px;
    const double x_offset = centre - m.reference_across_px;
    const double z = m.height_mm[0] + x_offset * (m.height_mm[1] + x_offset * m.height_mm[2]);
    const double ratio =
        m.ratio_mm_per_px[0] + x_offset * (m.ratio_mm_per_px[1] + x_offset * m.ratio_mm_per_px[2]);
    out[size_t(i)] = cv::Point3f(float(ratio * y_offset), 0.0f, float(z));
    checksum += out[size_t(i)].z;
  }
  return checksum;
}

/* ---- our chain through real pads ------------------------------------------------------- */

GstFlowReturn count_chain(GstPad *, GstObject *, GstBuffer *buffer) {
  {
    CloudView v(buffer, GST_MAP_READ);
    if (v.size()) g_sink = g_sink + v[v.size() / 2].z;
  }
  gst_buffer_unref(buffer);
  return GST_FLOW_OK;
}

/* A bin of elements between a source pad and a sink pad of ours: gst_pad_push runs the whole
 * chain in the calling thread, like GstHarness. */
class Chain {
 public:
  Chain(const std::string &description, GstCaps *input_caps) {
    GError *error = nullptr;
    bin_.reset(gst_parse_bin_from_description(description.c_str(), TRUE, &error));
    if (error) {
      std::fprintf(stderr, "bench-linescan: %s: %s\n", description.c_str(), error->message);
      std::exit(1);
    }
    gst_object_ref_sink(bin_.get());
    src_ = gst_pad_new("benchsrc", GST_PAD_SRC);
    sink_ = gst_pad_new("benchsink", GST_PAD_SINK);
    gst_pad_set_chain_function(sink_, count_chain);
    GstPad *bin_sink = gst_element_get_static_pad(bin_.get(), "sink");
    GstPad *bin_src = gst_element_get_static_pad(bin_.get(), "src");
    gst_pad_link(src_, bin_sink);
    gst_pad_link(bin_src, sink_);
    gst_object_unref(bin_sink);
    gst_object_unref(bin_src);
    gst_pad_set_active(src_, TRUE);
    gst_pad_set_active(sink_, TRUE);
    if (gst_element_set_state(bin_.get(), GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) {
      std::fprintf(stderr, "bench-linescan: %s does not start (GST_PLUGIN_PATH?)\n",
                   description.c_str());
      std::exit(1);
    }
    gst_pad_push_event(src_, gst_event_new_stream_start("bench"));
    gst_pad_push_event(src_, gst_event_new_caps(input_caps));
    GstSegment segment;
    gst_segment_init(&segment, GST_FORMAT_TIME);
    gst_pad_push_event(src_, gst_event_new_segment(&segment));
  }
  ~Chain() {
    gst_element_set_state(bin_.get(), GST_STATE_NULL);
    gst_pad_set_active(src_, FALSE);
    gst_pad_set_active(sink_, FALSE);
    gst_object_unref(src_);
    gst_object_unref(sink_);
  }
  void push(GstBuffer *buffer) {
    if (gst_pad_push(src_, gst_buffer_ref(buffer)) != GST_FLOW_OK) {
      std::fprintf(stderr, "bench-linescan: the chain refused a buffer\n");
      std::exit(1);
    }
  }

 private:
  ObjectPtr<GstElement> bin_;
  GstPad *src_ = nullptr, *sink_ = nullptr;
};

GstBuffer *wrap_gray(const cv::Mat &gray, int k) {
  const size_t stride = (size_t(gray.cols) + 3) & ~size_t(3);
  GstBuffer *b = gst_buffer_new_allocate(nullptr, stride * size_t(gray.rows), nullptr);
  GstMapInfo map;
  gst_buffer_map(b, &map, GST_MAP_WRITE);
  for (int r = 0; r < gray.rows; ++r) std::memcpy(map.data + size_t(r) * stride, gray.ptr(r), size_t(gray.cols));
  gst_buffer_unmap(b, &map);
  GST_BUFFER_PTS(b) = gst_util_uint64_scale(uint64_t(k), GST_SECOND, 30);
  GST_BUFFER_DURATION(b) = GST_SECOND / 30;
  return b;
}

/* ---- variants -------------------------------------------------------------------------- */

struct Variant {
  std::string name, what;
  std::function<void(int frame)> run;
};

struct Prepared {
  Setup setup;
  std::vector<BufferPtr> frames, profiles;
  std::unique_ptr<Chain> plane, poly, peak_only, triangulate_only, plane_raw, plane_nearest;
  std::vector<cv::Point3f> points;
};

std::vector<Variant> variants(Prepared &p) {
  const Setup &s = p.setup;
  return {
      {"000-opencv", "000's method with OpenCV: cvtColor + 5x5 GaussianBlur + max + +-10 centre + eq. 1-3",
       [&](int k) { g_sink = g_sink + method_000(s.bgr[size_t(k)], true, s.poly, p.points); }},
      {"000-gray", "the same from a gray frame (no cvtColor)",
       [&](int k) { g_sink = g_sink + method_000(s.gray[size_t(k)], false, s.poly, p.points); }},
      {"chain-plane", "laserpeak ! linetriangulate model=plane (the elements, through pads)",
       [&](int k) { p.plane->push(p.frames[size_t(k)].get()); }},
      {"chain-plane-raw", "the same without the stripe-end rules (min-relative-strength=0 strength-floor=0)",
       [&](int k) { p.plane_raw->push(p.frames[size_t(k)].get()); }},
      {"chain-plane-nearest", "chain-plane with peak=nearest",
       [&](int k) { p.plane_nearest->push(p.frames[size_t(k)].get()); }},
      {"chain-poly", "laserpeak ! linetriangulate model=polynomial",
       [&](int k) { p.poly->push(p.frames[size_t(k)].get()); }},
      {"laserpeak", "laserpeak alone (window-centroid, automatic threshold)",
       [&](int k) { p.peak_only->push(p.frames[size_t(k)].get()); }},
      {"linetriangulate", "linetriangulate alone (plane model) on laserpeak's profiles",
       [&](int k) { p.triangulate_only->push(p.profiles[size_t(k)].get()); }},
  };
}

GstFlowReturn keep_profile(GstPad *, GstObject *parent, GstBuffer *buffer);

void prepare(Prepared &p, Size size) {
  p.setup = make_setup(size);
  const Setup &s = p.setup;
  CapsPtr video(gst_caps_new_simple("video/x-raw", "format", G_TYPE_STRING, "GRAY8", "width", G_TYPE_INT,
                                    size.width, "height", G_TYPE_INT, size.height, "framerate",
                                    GST_TYPE_FRACTION, 30, 1, nullptr));
  for (int k = 0; k < kFrames; ++k) p.frames.emplace_back(wrap_gray(s.gray[size_t(k)], k));
  const std::string cal = " camera-file=" + s.camera_file + " speed=50";
  p.plane = std::make_unique<Chain>("laserpeak axis=columns ! linetriangulate calibration-file=" + s.plane_file + cal,
                                    video.get());
  p.plane_raw = std::make_unique<Chain>("laserpeak axis=columns min-relative-strength=0 strength-floor=0 ! "
                                        "linetriangulate calibration-file=" + s.plane_file + cal, video.get());
  p.plane_nearest = std::make_unique<Chain>("laserpeak axis=columns peak=nearest ! linetriangulate "
                                            "calibration-file=" + s.plane_file + cal, video.get());
  p.poly = std::make_unique<Chain>("laserpeak axis=columns ! linetriangulate calibration-file=" + s.poly_file + cal,
                                   video.get());
  p.peak_only = std::make_unique<Chain>("laserpeak axis=columns ! identity", video.get());
  /* laserpeak's profiles of the frames, for linetriangulate alone */
  {
    GError *error = nullptr;
    ObjectPtr<GstElement> peak(gst_parse_launch("laserpeak axis=columns", &error));
    if (error) std::exit(1);
    GstPad *src = gst_pad_new("s", GST_PAD_SRC), *sink = gst_pad_new("k", GST_PAD_SINK);
    g_object_set_data(G_OBJECT(sink), "profiles", &p.profiles);
    gst_pad_set_chain_function(sink, keep_profile);
    GstPad *ps = gst_element_get_static_pad(peak.get(), "sink"), *pp = gst_element_get_static_pad(peak.get(), "src");
    gst_pad_link(src, ps);
    gst_pad_link(pp, sink);
    gst_pad_set_active(src, TRUE);
    gst_pad_set_active(sink, TRUE);
    gst_element_set_state(peak.get(), GST_STATE_PLAYING);
    gst_pad_push_event(src, gst_event_new_stream_start("p"));
    gst_pad_push_event(src, gst_event_new_caps(video.get()));
    GstSegment segment;
    gst_segment_init(&segment, GST_FORMAT_TIME);
    gst_pad_push_event(src, gst_event_new_segment(&segment));
    for (auto &f : p.frames) gst_pad_push(src, gst_buffer_ref(f.get()));
    CapsPtr profile_caps(gst_pad_get_current_caps(sink));
    gst_element_set_state(peak.get(), GST_STATE_NULL);
    gst_pad_set_active(src, FALSE);
    gst_pad_set_active(sink, FALSE);
    gst_object_unref(ps);
    gst_object_unref(pp);
    gst_object_unref(src);
    gst_object_unref(sink);
    p.triangulate_only = std::make_unique<Chain>("linetriangulate calibration-file=" + s.plane_file + cal,
                                                 profile_caps.get());
  }
}

GstFlowReturn keep_profile(GstPad *pad, GstObject *, GstBuffer *buffer) {
  auto *out = static_cast<std::vector<BufferPtr> *>(g_object_get_data(G_OBJECT(pad), "profiles"));
  out->emplace_back(buffer);
  return GST_FLOW_OK;
}

}  // namespace

/* The loop callgrind measures (--toggle-collect=linescan_bench_frames). */
extern "C" __attribute__((noinline)) void linescan_bench_frames(const Variant *variant, int n) {
  for (int i = 0; i < n; ++i) variant->run(i % kFrames);
}

namespace {

double time_us(const Variant &v) {
  linescan_bench_frames(&v, kFrames); /* warm-up */
  double best = HUGE_VAL;
  for (int round = 0; round < 5; ++round) {
    const auto t0 = std::chrono::steady_clock::now();
    linescan_bench_frames(&v, 48);
    const auto t1 = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double, std::micro>(t1 - t0).count() / 48);
  }
  return best; /* the least disturbed of 5 rounds: this machine is shared and noisy */
}

}  // namespace

int main(int argc, char **argv) {
  gst_init(&argc, &argv);
  cv::setNumThreads(0); /* one core: OpenCV's own thread pool off */
  std::string variant;
  Size only{0, 0};
  int frames = 100;
  bool list = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--list") list = true;
    else if (a == "--variant" && i + 1 < argc) variant = argv[++i];
    else if (a == "--frames" && i + 1 < argc) frames = std::atoi(argv[++i]);
    else if (a == "--size" && i + 1 < argc) std::sscanf(argv[++i], "%dx%d", &only.width, &only.height);
    else {
      std::fprintf(stderr, "usage: bench-linescan [--list | --variant NAME --size WxH [--frames N]]\n");
      return 2;
    }
  }
  std::vector<Size> sizes{{480, 360}, {640, 480}};
  if (only.width > 0) sizes = {only};
  for (const Size size : sizes) {
    Prepared p;
    prepare(p, size);
    const auto vs = variants(p);
    if (list) {
      for (const Variant &v : vs) std::printf("%-16s %s\n", v.name.c_str(), v.what.c_str());
      remove_setup(p.setup);
      return 0;
    }
    if (!variant.empty()) {
      /* NAME[,NAME...]: one counted call per variant, in this order (callgrind --dump-after) */
      for (const std::string &name : bench_split_list(variant)) {
        const Variant *found = nullptr;
        for (const Variant &v : vs)
          if (v.name == name) found = &v;
        if (!found) {
          std::fprintf(stderr, "bench-linescan: no variant %s (--list)\n", name.c_str());
          remove_setup(p.setup);
          return 2;
        }
        bench_start_counting();
        linescan_bench_frames(found, frames);
      }
      remove_setup(p.setup);
      return 0;
    }
    std::printf("\n%dx%d GRAY8, conveyor blocks, one core\n", size.width, size.height);
    std::printf("| variant | us/frame | frames/s | 000 (OpenCV) / this | 000's 0.5 s / this |\n");
    std::printf("|---|---|---|---|---|\n");
    double baseline = 0;
    for (const Variant &v : vs) {
      const double us = time_us(v);
      if (v.name == "000-opencv") baseline = us;
      std::printf("| %s | %.1f | %.0f | %.2f | %.0f |\n", v.name.c_str(), us, 1e6 / us, baseline / us,
                  0.5e6 / us);
    }
    remove_setup(p.setup);
  }
  return 0;
}
