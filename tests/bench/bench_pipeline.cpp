// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* bench-pipeline: the whole pipe-profiler chain of 002 at 640x480, one core.
 *
 *   ours:     YUY2 ! polarmap ! laserpeak ! conetriangulate (fit on) ! (pulled)
 *   baseline: 002's chain with OpenCV calls: videoconvert YUY2 -> Y42B, two nearest-neighbour
 *             cv::remap (undistortion map, then polar map, each quantised to whole pixels as the
 *             document's implementation did), cv::threshold, 3x3 cv::dilate, weighted average
 *             per polar column, eq. 10 per column.
 *
 * Frames: a cached sequence rendered once by the scene model laserscenesrc uses (scene=pipe,
 * 118 mm pipe, default noise; the source costs nothing in the loop: laserscenesrc cache-frames).
 * Every element runs in the calling thread (GstHarness, no queues), so the time is one core's;
 * the stages are timed cumulatively (polarmap; + laserpeak; + conetriangulate fit=false; + fit)
 * to split the cost. Prints us/frame, frames/s and the baseline/ours ratio.
 *
 *   bench-pipeline [--frames N]                  the table
 *   bench-pipeline --only polarmap|laserpeak|triangulate|ours|baseline --frames N
 *       runs one variant (ours = the full chain with the fit; laserpeak and triangulate = the chain up
 *       to that element, fit=false) inside measured_run(), for
 *       valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*measured_run*' \
 *           bench-pipeline --only ours --frames 50
 *       (instructions per frame = Ir / N); docs/benchmarks.md has the figures.
 */
#include "callgrind_region.h"

#include <laser3d/calibration/model_files.h>
#include <laser3d/geometry/camera_model.h>
#include <laser3d/geometry/cone_model.h>
#include <laser3d/gst/media.h>
#include <laser3d/simulation/scene.h>

#include <gst/check/gstharness.h>
#include <gst/gst.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

using namespace laser3d;

namespace {

constexpr int kWidth = 640, kHeight = 480, kAngles = 720, kRadii = 256;
constexpr int kCached = 16;

std::string calib_dir() {
  const char *root = g_getenv("LASER3D_SOURCE_ROOT");
  return std::string(root ? root : ".") + "/pipelines/calib/";
}

/* Frames as laserscenesrc renders them (same library, same parameters as its scene=pipe). */
std::vector<GstBuffer *> render_frames() {
  SceneParams p = SceneParams::defaults(SceneKind::Pipe);
  p.pipe.offset_x_mm = 2;
  p.pipe.tilt_y_deg = 1;
  p.image.seed = 1;
  const Scene scene(p, kWidth, kHeight);
  std::vector<float> luma(size_t(kWidth) * kHeight);
  std::vector<GstBuffer *> frames;
  for (int f = 0; f < kCached; ++f) {
    scene.render(uint64_t(f), f / 30.0, luma.data(), kWidth);
    GstBuffer *b = gst_buffer_new_allocate(nullptr, size_t(kWidth) * 2 * kHeight, nullptr);
    GstMapInfo map;
    gst_buffer_map(b, &map, GST_MAP_WRITE);
    quantize_luma(luma.data(), kWidth, kWidth, kHeight, SceneFormat::Yuy2, map.data, size_t(kWidth) * 2);
    gst_buffer_unmap(b, &map);
    frames.push_back(b);
  }
  return frames;
}

GstHarness *make_chain(const std::string &description) {
  GstHarness *h = gst_harness_new_parse(description.c_str());
  gst_harness_set_src_caps_str(h, "video/x-raw,format=YUY2,width=640,height=480,framerate=30/1");
  return h;
}

/* Pushes `n` frames (cycling the cache) and pulls every output. */
void push_frames(GstHarness *h, const std::vector<GstBuffer *> &frames, int n) {
  for (int i = 0; i < n; ++i) {
    GstBuffer *in = gst_buffer_ref(frames[size_t(i) % frames.size()]);
    in = gst_buffer_make_writable(in); /* fresh timestamps, as laserscenesrc's cache does */
    GST_BUFFER_PTS(in) = GstClockTime(i) * GST_SECOND / 30;
    GST_BUFFER_DURATION(in) = GST_SECOND / 30;
    GstBuffer *out = gst_harness_push_and_pull(h, in);
    if (!out) {
      std::fprintf(stderr, "bench-pipeline: the chain produced no output at frame %d\n", i);
      std::exit(1);
    }
    gst_buffer_unref(out);
    /* drain the pipe-fit messages nobody reads */
  }
}

/* 002's chain (III.B): the maps are built once, double precision, then quantised to whole
 * pixels (nearest), as the document's implementation combined two nearest-neighbour maps. */
struct Baseline {
  GstHarness *convert = nullptr;
  cv::Mat undistort_x, undistort_y; /* CV_16SC2 + empty: integer maps */
  cv::Mat polar_map;                /* CV_16SC2 */
  cv::Mat undistorted, polar, mask, dilated;
  std::vector<float> radius_px;
  double f = 375.5, tan_alpha = std::tan(17.4 * M_PI / 180), tz = 76.3;
  std::vector<float> z_out, r_out;

  Baseline() {
    convert = gst_harness_new_parse("videoconvert ! capsfilter caps=video/x-raw,format=Y42B");
    gst_harness_set_src_caps_str(convert, "video/x-raw,format=YUY2,width=640,height=480,framerate=30/1");
    const CameraModel camera = load_camera_model(calib_dir() + "pirate-camera-640x480.yaml");
    const cv::Mat k = (cv::Mat_<double>(3, 3) << camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
    cv::Mat d(1, 5, CV_64F);
    for (int i = 0; i < 5; ++i) d.at<double>(i) = camera.dist[size_t(i)];
    cv::Mat mx, my;
    cv::initUndistortRectifyMap(k, d, cv::Mat(), k, cv::Size(kWidth, kHeight), CV_32FC1, mx, my);
    cv::convertMaps(mx, my, undistort_x, undistort_y, CV_16SC2, true); /* nearest only */
    cv::Mat px(kRadii, kAngles, CV_32FC1), py(kRadii, kAngles, CV_32FC1);
    for (int i = 0; i < kRadii; ++i)
      for (int j = 0; j < kAngles; ++j) {
        const double a = j * 0.5 * M_PI / 180;
        px.at<float>(i, j) = float(camera.cx + i * std::cos(a));
        py.at<float>(i, j) = float(camera.cy + i * std::sin(a));
      }
    cv::Mat unused;
    cv::convertMaps(px, py, polar_map, unused, CV_16SC2, true);
    f = camera.fx;
    z_out.resize(kAngles);
    r_out.resize(kAngles);
  }
  ~Baseline() { gst_harness_teardown(convert); }

  void frame(GstBuffer *yuy2) {
    GstBuffer *planar = gst_harness_push_and_pull(convert, yuy2);
    GstMapInfo map;
    gst_buffer_map(planar, &map, GST_MAP_READ);
    const cv::Mat y(kHeight, kWidth, CV_8UC1, map.data); /* Y42B: the Y plane first */
    cv::remap(y, undistorted, undistort_x, cv::Mat(), cv::INTER_NEAREST);
    cv::remap(undistorted, polar, polar_map, cv::Mat(), cv::INTER_NEAREST);
    gst_buffer_unmap(planar, &map);
    gst_buffer_unref(planar);
    cv::threshold(polar, mask, 40, 255, cv::THRESH_TOZERO);
    cv::dilate(mask, dilated, cv::Mat::ones(3, 3, CV_8U));
    /* weighted average per column: sum(i w) / sum(w) */
    for (int j = 0; j < kAngles; ++j) {
      double sw = 0, swi = 0;
      for (int i = 0; i < kRadii; ++i) {
        const double w = dilated.at<uint8_t>(i, j);
        sw += w;
        swi += w * i;
      }
      const double r_c = sw > 0 ? swi / sw : NAN;
      const double rho = r_c / f; /* eq. 10 */
      const double z = aligned_depth_normalized(rho, tan_alpha, tz);
      z_out[size_t(j)] = float(z);
      r_out[size_t(j)] = float(z * rho);
    }
  }
};

double now_us() {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

const char *kOurs[] = {
    "polarmap camera-file=%s",
    "polarmap camera-file=%s ! laserpeak",
    "polarmap camera-file=%s ! laserpeak ! conetriangulate fit=false",
    "polarmap camera-file=%s ! laserpeak ! conetriangulate",
};
const char *kOursLabel[] = {"polarmap", "+ laserpeak", "+ conetriangulate (fit=false)", "+ pipe fit (full chain)"};

std::string chain(int stage) {
  char text[512];
  std::snprintf(text, sizeof text, kOurs[stage], (calib_dir() + "pirate-camera-640x480.yaml").c_str());
  return text;
}

}  // namespace

/* The section callgrind counts (--toggle-collect='*measured_run*'). */
extern "C" __attribute__((noinline)) void measured_run(GstHarness *h, Baseline *baseline,
                                                      const std::vector<GstBuffer *> *frames, int n) {
  if (h) {
    push_frames(h, *frames, n);
  } else {
    for (int i = 0; i < n; ++i) baseline->frame(gst_buffer_ref((*frames)[size_t(i) % frames->size()]));
  }
}

int main(int argc, char **argv) {
  gst_init(&argc, &argv);
  int n = 300;
  std::string only;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--frames") && i + 1 < argc) n = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--only") && i + 1 < argc) only = argv[++i];
    else {
      std::fprintf(stderr, "usage: bench-pipeline [--frames N] [--only polarmap|laserpeak|triangulate|ours|baseline]\n");
      return 2;
    }
  }
  const std::vector<GstBuffer *> frames = render_frames();

  if (!only.empty()) {
    /* NAME[,NAME...]: one counted call per variant, in this order (callgrind --dump-after) */
    for (const std::string &name : bench_split_list(only)) {
      const char *stages[] = {"polarmap", "laserpeak", "triangulate", "ours"};
      int stage = -1;
      for (int i = 0; i < 4; ++i)
        if (name == stages[i]) stage = i;
      if (stage >= 0) {
        GstHarness *h = make_chain(chain(stage));
        push_frames(h, frames, 5); /* warm-up outside the counted section */
        bench_start_counting();
        measured_run(h, nullptr, &frames, n);
        gst_harness_teardown(h);
      } else if (name == "baseline") {
        Baseline b;
        for (int i = 0; i < 5; ++i) b.frame(gst_buffer_ref(frames[size_t(i)]));
        bench_start_counting();
        measured_run(nullptr, &b, &frames, n);
      } else {
        std::fprintf(stderr, "bench-pipeline: --only polarmap, laserpeak, triangulate, ours or baseline\n");
        return 2;
      }
      std::printf("ran %d frames of %s\n", n, name.c_str());
    }
    for (GstBuffer *f : frames) gst_buffer_unref(f);
    return 0;
  }

  std::printf("bench-pipeline: 640x480 YUY2 -> 720 x 256 polar -> 720 points + pipe fit, one core, %d frames\n", n);
  double ours_us = 0;
  double previous = 0;
  for (int stage = 0; stage < 4; ++stage) {
    GstHarness *h = make_chain(chain(stage));
    push_frames(h, frames, 10);
    const double t0 = now_us();
    measured_run(h, nullptr, &frames, n);
    const double us = (now_us() - t0) / n;
    gst_harness_teardown(h);
    std::printf("  %-34s %8.1f us/frame  (stage %+7.1f us)\n", kOursLabel[stage], us, us - previous);
    previous = us;
    ours_us = us;
  }
  Baseline baseline;
  for (int i = 0; i < 10; ++i) baseline.frame(gst_buffer_ref(frames[size_t(i)]));
  double t0 = now_us();
  measured_run(nullptr, &baseline, &frames, n);
  const double base_us = (now_us() - t0) / n;
  /* the conversion alone, for the split */
  t0 = now_us();
  for (int i = 0; i < n; ++i) gst_buffer_unref(gst_harness_push_and_pull(baseline.convert, gst_buffer_ref(frames[size_t(i) % frames.size()])));
  const double convert_us = (now_us() - t0) / n;
  std::printf("  %-34s %8.1f us/frame  (videoconvert YUY2->Y42B %.1f us of it)\n",
              "baseline: 002 chain, OpenCV calls", base_us, convert_us);
  std::printf("ours: %.0f frames/s on one core; baseline: %.0f frames/s; baseline / ours = %.2f\n", 1e6 / ours_us,
              1e6 / base_us, base_us / ours_us);
  for (GstBuffer *f : frames) gst_buffer_unref(f);
  return 0;
}
