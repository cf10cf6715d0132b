// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* polarmap benchmark: the same 640x480 -> 720 x 256 geometry (a barrel-distorted camera,
 * principal-point centre, 1 px radial step), one thread, every variant in one run:
 *
 *   polarmap bilinear GRAY8 / YUY2 (the dispatched kernel: AVX2 gathers where available),
 *   the same with the portable kernel, polarmap nearest, row order vs. angle tiles, n-threads 2,
 *   cv::remap with cv::convertMaps fixed-point maps (INTER_LINEAR, INTER_NEAREST),
 *   002's shape (undistort map then polar map, both nearest, cv::remap twice),
 *   videoconvert YUY2 -> GRAY8 (appsrc ! videoconvert ! appsink in this process) + cv::remap.
 *
 * Usage:
 *   bench-polarmap                      table of us/frame and ratios
 *   bench-polarmap --variant NAME [--frames N]
 *        runs N frames (default 100) of one variant inside polarmap_bench_frames(), for
 *        valgrind --tool=callgrind --toggle-collect=polarmap_bench_frames (docs/benchmarks.md)
 *   bench-polarmap --list
 */
#include "band_pool.h"
#include "callgrind_region.h"
#include "polar_kernels.h"
#include "polar_lut.h"

#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>
#include <gst/gst.h>
#include <gst/video/video.h>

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

using namespace polarmap;

namespace {

constexpr int kW = 640, kH = 480;

laser3d::CameraModel bench_camera() {
  laser3d::CameraModel c = laser3d::CameraModel::ideal(1280, 960, 751.0, 641.3, 478.9);
  c.dist = {-0.28, 0.09, 0.0008, -0.0005, -0.012, 0, 0, 0};
  return c;
}

/* videoconvert YUY2 -> GRAY8 in a pipeline of this process, one frame pushed and pulled at a
 * time (the streaming thread does the conversion; the hand-over is part of the cost a real
 * pipeline pays too). */
class VideoConvert {
 public:
  VideoConvert() {
    GError *error = nullptr;
    pipeline_ = gst_parse_launch(
        "appsrc name=src format=time caps=video/x-raw,format=YUY2,width=640,height=480,"
        "framerate=30/1 ! videoconvert ! video/x-raw,format=GRAY8 ! appsink name=sink sync=false",
        &error);
    if (!pipeline_) {
      std::fprintf(stderr, "videoconvert pipeline: %s\n", error ? error->message : "?");
      std::exit(1);
    }
    src_ = gst_bin_get_by_name(GST_BIN(pipeline_), "src");
    sink_ = gst_bin_get_by_name(GST_BIN(pipeline_), "sink");
    gst_element_set_state(pipeline_, GST_STATE_PLAYING);
  }
  ~VideoConvert() {
    gst_app_src_end_of_stream(GST_APP_SRC(src_));
    gst_element_set_state(pipeline_, GST_STATE_NULL);
    gst_object_unref(src_);
    gst_object_unref(sink_);
    gst_object_unref(pipeline_);
  }
  /* Converts one frame; `gray` gets the GRAY8 rows (stride 640). */
  void convert(const std::vector<uint8_t> &yuy2, cv::Mat &gray) {
    GstBuffer *b = gst_buffer_new_memdup(yuy2.data(), yuy2.size());
    GST_BUFFER_PTS(b) = pts_;
    pts_ += GST_SECOND / 30;
    gst_app_src_push_buffer(GST_APP_SRC(src_), b);
    GstSample *sample = gst_app_sink_pull_sample(GST_APP_SINK(sink_));
    GstBuffer *out = gst_sample_get_buffer(sample);
    GstMapInfo map;
    gst_buffer_map(out, &map, GST_MAP_READ);
    std::memcpy(gray.data, map.data, std::min(map.size, size_t(kW * kH)));
    gst_buffer_unmap(out, &map);
    gst_sample_unref(sample);
  }

 private:
  GstElement *pipeline_ = nullptr, *src_ = nullptr, *sink_ = nullptr;
  GstClockTime pts_ = 0;
};

struct Setup {
  PolarSettings settings;
  PolarGeometry geometry;
  std::shared_ptr<const PolarLut> gray_lut, yuy2_lut, nearest_lut, tile32_lut, tile64_lut;
  cv::Mat map1, map2;               /* convertMaps of the same exact positions */
  cv::Mat undist1, undist2;         /* 002: undistortion map (nearest) */
  cv::Mat polar1, polar2;           /* 002: polar map into the undistorted image (nearest) */
  std::vector<uint8_t> gray, yuy2;  /* input frames */
  cv::Mat gray_mat, out_mat, tmp_mat, converted;
  std::vector<uint8_t> out;
  std::unique_ptr<VideoConvert> videoconvert;
  std::unique_ptr<GstVideoConverter, void (*)(GstVideoConverter *)> converter{nullptr, gst_video_converter_free};
  GstVideoInfo yuy2_info, gray_info;
  BandPool pool;
};

void make_setup(Setup &s) {
  s.settings.camera = bench_camera();
  std::string why;
  s.geometry = *resolve_geometry(s.settings, kW, kH, &why);
  s.gray_lut = build_lut(s.geometry, s.settings, LumaLayout::Gray8, kW);
  s.yuy2_lut = build_lut(s.geometry, s.settings, LumaLayout::Yuy2, 2 * kW);
  PolarSettings nearest = s.settings;
  nearest.interpolation = Interpolation::Nearest;
  s.nearest_lut = build_lut(s.geometry, nearest, LumaLayout::Gray8, kW);
  PolarSettings tiles = s.settings;
  tiles.tile_angles = 32;
  s.tile32_lut = build_lut(s.geometry, tiles, LumaLayout::Gray8, kW);
  tiles.tile_angles = 64;
  s.tile64_lut = build_lut(s.geometry, tiles, LumaLayout::Gray8, kW);

  const int ow = s.geometry.out_width, oh = s.geometry.out_height;
  cv::Mat mapx(oh, ow, CV_32F), mapy(oh, ow, CV_32F);
  for (int i = 0; i < oh; ++i)
    for (int j = 0; j < ow; ++j) {
      const auto p = source_position(s.geometry, j, i);
      mapx.at<float>(i, j) = p ? float(p->x()) : -10.f;
      mapy.at<float>(i, j) = p ? float(p->y()) : -10.f;
    }
  cv::convertMaps(mapx, mapy, s.map1, s.map2, CV_16SC2, false);

  /* 002: map 1 = undistortion (640x480 -> 640x480), map 2 = polar map of the undistorted
   * image, both quantised to the nearest pixel. */
  const laser3d::CameraModel cam = bench_camera().scaled_to(kW, kH);
  cv::Mat ux(kH, kW, CV_32F), uy(kH, kW, CV_32F);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const Eigen::Vector2d p = cam.normalized_to_pixel(cam.distort({(x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy}));
      ux.at<float>(y, x) = float(p.x());
      uy.at<float>(y, x) = float(p.y());
    }
  cv::convertMaps(ux, uy, s.undist1, s.undist2, CV_16SC2, true);
  cv::Mat px(oh, ow, CV_32F), py(oh, ow, CV_32F);
  const auto &grid = s.geometry.info.grid;
  for (int i = 0; i < oh; ++i)
    for (int j = 0; j < ow; ++j) {
      const double th = grid.angle_deg_at(j) * M_PI / 180, r = grid.radius_at(i);
      px.at<float>(i, j) = float(grid.center_x + r * std::cos(th));
      py.at<float>(i, j) = float(grid.center_y + r * std::sin(th));
    }
  cv::convertMaps(px, py, s.polar1, s.polar2, CV_16SC2, true);

  std::mt19937 rng(1);
  std::uniform_int_distribution<int> v(0, 255);
  s.gray.resize(size_t(kW) * kH);
  for (auto &x : s.gray) x = uint8_t(v(rng));
  s.yuy2.resize(size_t(2 * kW) * kH);
  for (size_t i = 0; i < s.gray.size(); ++i) {
    s.yuy2[2 * i] = s.gray[i];
    s.yuy2[2 * i + 1] = 128;
  }
  s.gray_mat = cv::Mat(kH, kW, CV_8U, s.gray.data());
  s.out.resize(size_t(ow) * size_t(oh));
  s.out_mat = cv::Mat(oh, ow, CV_8U);
  s.tmp_mat = cv::Mat(kH, kW, CV_8U);
  s.converted = cv::Mat(kH, kW, CV_8U);
  gst_video_info_set_format(&s.yuy2_info, GST_VIDEO_FORMAT_YUY2, kW, kH);
  gst_video_info_set_format(&s.gray_info, GST_VIDEO_FORMAT_GRAY8, kW, kH);
}

struct Variant {
  const char *name;
  const char *what;
  std::function<void(Setup &)> frame;
};

std::vector<Variant> variants() {
  return {
      {"polarmap-bilinear-gray8", "polarmap bilinear GRAY8 (dispatched kernel)",
       [](Setup &s) { remap(s.gray_lut->table, s.gray.data(), s.out.data(), 720, 0); }},
      {"polarmap-bilinear-gray8-portable", "polarmap bilinear GRAY8, portable kernel",
       [](Setup &s) {
         select_kernels(KernelChoice::Portable);
         remap(s.gray_lut->table, s.gray.data(), s.out.data(), 720, 0);
         select_kernels(KernelChoice::Auto);
       }},
      {"polarmap-bilinear-gray8-gather", "polarmap bilinear GRAY8, AVX2 gather kernel",
       [](Setup &s) {
         select_kernels(KernelChoice::Avx2Gather);
         remap(s.gray_lut->table, s.gray.data(), s.out.data(), 720, 0);
         select_kernels(KernelChoice::Auto);
       }},
      {"polarmap-bilinear-yuy2-gather", "polarmap bilinear YUY2, AVX2 gather kernel",
       [](Setup &s) {
         select_kernels(KernelChoice::Avx2Gather);
         remap(s.yuy2_lut->table, s.yuy2.data(), s.out.data(), 720, 0);
         select_kernels(KernelChoice::Auto);
       }},
      {"polarmap-bilinear-yuy2", "polarmap bilinear YUY2 in place",
       [](Setup &s) { remap(s.yuy2_lut->table, s.yuy2.data(), s.out.data(), 720, 0); }},
      {"polarmap-bilinear-yuy2-portable", "polarmap bilinear YUY2, portable kernel",
       [](Setup &s) {
         select_kernels(KernelChoice::Portable);
         remap(s.yuy2_lut->table, s.yuy2.data(), s.out.data(), 720, 0);
         select_kernels(KernelChoice::Auto);
       }},
      {"polarmap-nearest-gray8", "polarmap nearest GRAY8",
       [](Setup &s) { remap(s.nearest_lut->table, s.gray.data(), s.out.data(), 720, 0); }},
      {"polarmap-bilinear-tile32", "polarmap bilinear GRAY8, 32-angle tiles",
       [](Setup &s) { remap(s.tile32_lut->table, s.gray.data(), s.out.data(), 720, 0); }},
      {"polarmap-bilinear-tile64", "polarmap bilinear GRAY8, 64-angle tiles",
       [](Setup &s) { remap(s.tile64_lut->table, s.gray.data(), s.out.data(), 720, 0); }},
      {"polarmap-bilinear-2threads", "polarmap bilinear GRAY8, n-threads=2",
       [](Setup &s) {
         static const std::vector<size_t> bounds = s.gray_lut->table.split(2);
         if (s.pool.size() != 2) s.pool.resize(2);
         s.pool.run([&](int k) {
           remap(s.gray_lut->table, s.gray.data(), s.out.data(), 720, 0, bounds[size_t(k)], bounds[size_t(k) + 1]);
         });
       }},
      {"cv-remap-linear", "cv::remap INTER_LINEAR, convertMaps fixed point",
       [](Setup &s) { cv::remap(s.gray_mat, s.out_mat, s.map1, s.map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT); }},
      {"cv-remap-nearest", "cv::remap INTER_NEAREST, fixed-point map",
       [](Setup &s) { cv::remap(s.gray_mat, s.out_mat, s.map1, cv::Mat(), cv::INTER_NEAREST, cv::BORDER_CONSTANT); }},
      {"002-two-nearest", "002: cv::remap undistort + cv::remap polar, both nearest",
       [](Setup &s) {
         cv::remap(s.gray_mat, s.tmp_mat, s.undist1, cv::Mat(), cv::INTER_NEAREST, cv::BORDER_CONSTANT);
         cv::remap(s.tmp_mat, s.out_mat, s.polar1, cv::Mat(), cv::INTER_NEAREST, cv::BORDER_CONSTANT);
       }},
      {"videoconvert+cv-remap", "videoconvert YUY2->GRAY8 (pipeline) + cv::remap INTER_LINEAR",
       [](Setup &s) {
         if (!s.videoconvert) s.videoconvert = std::make_unique<VideoConvert>();
         s.videoconvert->convert(s.yuy2, s.converted);
         cv::remap(s.converted, s.out_mat, s.map1, s.map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
       }},
      {"videoconvert-only", "videoconvert YUY2->GRAY8 (pipeline) alone",
       [](Setup &s) {
         if (!s.videoconvert) s.videoconvert = std::make_unique<VideoConvert>();
         s.videoconvert->convert(s.yuy2, s.converted);
       }},
      {"gstvideoconverter+cv-remap",
       "GstVideoConverter YUY2->GRAY8 (videoconvert's engine, this thread) + cv::remap",
       [](Setup &s) {
         if (!s.converter)
           s.converter.reset(gst_video_converter_new(&s.yuy2_info, &s.gray_info, nullptr));
         GstVideoFrame in{}, out{};
         GstBuffer *inb = gst_buffer_new_wrapped_full(GstMemoryFlags(0), s.yuy2.data(), s.yuy2.size(), 0, s.yuy2.size(), nullptr, nullptr);
         GstBuffer *outb = gst_buffer_new_wrapped_full(GstMemoryFlags(0), s.converted.data, size_t(kW * kH), 0, size_t(kW * kH), nullptr, nullptr);
         gst_video_frame_map(&in, &s.yuy2_info, inb, GST_MAP_READ);
         gst_video_frame_map(&out, &s.gray_info, outb, GST_MAP_WRITE);
         gst_video_converter_frame(s.converter.get(), &in, &out);
         gst_video_frame_unmap(&in);
         gst_video_frame_unmap(&out);
         gst_buffer_unref(inb);
         gst_buffer_unref(outb);
         cv::remap(s.converted, s.out_mat, s.map1, s.map2, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
       }},
  };
}

}  // namespace

/* The region callgrind counts (--toggle-collect=polarmap_bench_frames). */
extern "C" __attribute__((noinline)) void polarmap_bench_frames(const Variant *v, Setup *s, int frames) {
  for (int f = 0; f < frames; ++f) v->frame(*s);
}

static double us_per_frame(const Variant &v, Setup &s, int frames) {
  const auto t0 = std::chrono::steady_clock::now();
  polarmap_bench_frames(&v, &s, frames);
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::micro>(t1 - t0).count() / frames;
}

int main(int argc, char **argv) {
  gst_init(&argc, &argv);
  cv::setNumThreads(1);
  std::string only;
  int frames = 100;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--variant" && i + 1 < argc) only = argv[++i];
    else if (a == "--frames" && i + 1 < argc) frames = std::max(1, std::atoi(argv[++i]));
    else if (a == "--list") {
      for (const Variant &v : variants()) std::printf("%-34s %s\n", v.name, v.what);
      return 0;
    } else {
      std::fprintf(stderr, "usage: %s [--list] [--variant NAME [--frames N]]\n", argv[0]);
      return 2;
    }
  }
  Setup s;
  make_setup(s);
  const std::vector<Variant> all = variants();
  if (!only.empty()) {
    /* NAME[,NAME...]: one counted call per variant, in this order (callgrind --dump-after) */
    for (const std::string &name : bench_split_list(only)) {
      const Variant *found = nullptr;
      for (const Variant &v : all)
        if (name == v.name) found = &v;
      if (!found) {
        std::fprintf(stderr, "unknown variant %s (--list)\n", name.c_str());
        return 2;
      }
      found->frame(s); /* warm-up outside the counted region (lazy set-up, page faults) */
      bench_start_counting();
      polarmap_bench_frames(found, &s, frames);
      std::printf("%s: %d frames\n", found->name, frames);
    }
    return 0;
  }

  std::printf("polarmap benchmark: 640x480 -> %dx%d, barrel-distorted camera, one thread, kernel "
              "path %s\n",
              s.geometry.out_width, s.geometry.out_height, kernel_path());
  std::printf("table: %zu bytes bilinear (%zu inside samples, %zu runs), %zu bytes nearest\n",
              s.gray_lut->table.bytes(), s.gray_lut->table.inside_samples(),
              s.gray_lut->table.runs.size(), s.nearest_lut->table.bytes());
  /* Median of 9 repeats of `frames` frames each, variants interleaved so that machine noise
   * hits all of them alike. */
  std::map<std::string, std::vector<double>> times;
  for (const Variant &v : all) v.frame(s); /* warm-up */
  for (int repeat = 0; repeat < 9; ++repeat)
    for (const Variant &v : all) times[v.name].push_back(us_per_frame(v, s, frames / 2 + 1));
  auto median = [&](const char *name) {
    std::vector<double> t = times[name];
    std::sort(t.begin(), t.end());
    return t[t.size() / 2];
  };
  std::printf("\n%-34s %10s\n", "variant", "us/frame");
  for (const Variant &v : all) std::printf("%-34s %10.1f   %s\n", v.name, median(v.name), v.what);
  const double bilinear = median("polarmap-bilinear-gray8");
  const double yuy2 = median("polarmap-bilinear-yuy2");
  std::printf("\nratios (baseline / polarmap; > 1 = polarmap faster)\n");
  std::printf("  cv::remap linear     / polarmap bilinear GRAY8 : %5.2fx (target >= 2)\n",
              median("cv-remap-linear") / bilinear);
  std::printf("  videoconvert+remap   / polarmap bilinear YUY2  : %5.2fx (target >= 5)\n",
              median("videoconvert+cv-remap") / yuy2);
  std::printf("  GstVideoConverter+remap / polarmap YUY2        : %5.2fx\n",
              median("gstvideoconverter+cv-remap") / yuy2);
  std::printf("  002 two nearest      / polarmap bilinear GRAY8 : %5.2fx\n",
              median("002-two-nearest") / bilinear);
  std::printf("  cv::remap nearest    / polarmap nearest        : %5.2fx\n",
              median("cv-remap-nearest") / median("polarmap-nearest-gray8"));
  std::printf("  portable / dispatched kernel (GRAY8)           : %5.2fx\n",
              median("polarmap-bilinear-gray8-portable") / bilinear);
  std::printf("  AVX2 gather / dispatched kernel (GRAY8, YUY2)  : %5.2fx %5.2fx\n",
              median("polarmap-bilinear-gray8-gather") / bilinear,
              median("polarmap-bilinear-yuy2-gather") / yuy2);
  std::printf("  row order / 32-angle tiles                     : %5.2fx\n",
              bilinear / median("polarmap-bilinear-tile32"));
  std::printf("  1 thread / 2 threads                           : %5.2fx\n",
              bilinear / median("polarmap-bilinear-2threads"));
  return 0;
}
