/* polarmap element: caps and polar-* fields, timestamps, valid-range meta, every input format
 * bit-identical (odd sizes, padded strides through GstVideoMeta), GRAY16, camera files, the
 * errors (missing/malformed file, radius-max beyond the image, unsupported caps, zero
 * angles), and property changes while buffers flow (no torn frame). */
#include <laser3d/calibration/model_files.h>
#include <laser3d/geometry/camera_model.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>
#include <laser3d/gst/meta.h>

#include <gst/check/gstharness.h>
#include <gst/video/video.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <random>
#include <thread>

#include "test_util.h"

using namespace laser3d;
using laser3d::test::TempDir;

namespace {

/* A deterministic luma image. */
std::vector<uint8_t> make_luma(int w, int h, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> v(0, 255);
  std::vector<uint8_t> luma(size_t(w) * size_t(h));
  for (auto &x : luma) x = uint8_t(v(rng));
  return luma;
}

/* A buffer of `format` whose luma is `luma` (chroma random), laid out by GstVideoInfo with
 * extra row padding `pad` bytes on the luma plane (described by a GstVideoMeta). */
GstBuffer *make_frame(GstVideoFormat format, int w, int h, const std::vector<uint8_t> &luma, int pad) {
  GstVideoInfo info;
  gst_video_info_set_format(&info, format, guint(w), guint(h));
  gsize offsets[GST_VIDEO_MAX_PLANES];
  gint strides[GST_VIDEO_MAX_PLANES];
  gsize size = 0;
  for (guint p = 0; p < GST_VIDEO_INFO_N_PLANES(&info); ++p) {
    strides[p] = GST_VIDEO_INFO_PLANE_STRIDE(&info, p) + (p == 0 ? pad : 0);
    offsets[p] = size;
    const int rows = p == 0 ? h : GST_VIDEO_FORMAT_INFO_SCALE_HEIGHT(info.finfo, p, h);
    size += gsize(strides[p]) * gsize(rows);
  }
  GstBuffer *b = gst_buffer_new_allocate(nullptr, size, nullptr);
  GstMapInfo map;
  gst_buffer_map(b, &map, GST_MAP_WRITE);
  std::mt19937 rng(99);
  for (gsize i = 0; i < size; ++i) map.data[i] = uint8_t(rng());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const uint8_t v = luma[size_t(y) * size_t(w) + size_t(x)];
      uint8_t *row = map.data + offsets[0] + gsize(y) * gsize(strides[0]);
      switch (format) {
        case GST_VIDEO_FORMAT_YUY2: row[2 * x] = v; break;
        case GST_VIDEO_FORMAT_UYVY: row[2 * x + 1] = v; break;
        case GST_VIDEO_FORMAT_GRAY16_LE: {
          const uint16_t v16 = uint16_t(v * 257);
          std::memcpy(row + 2 * x, &v16, 2);
          break;
        }
        default: row[x] = v; break;
      }
    }
  gst_buffer_unmap(b, &map);
  gst_buffer_add_video_meta_full(b, GST_VIDEO_FRAME_FLAG_NONE, format, guint(w), guint(h),
                                 GST_VIDEO_INFO_N_PLANES(&info), offsets, strides);
  return b;
}

std::string caps_string(const char *format, int w, int h) {
  return std::string("video/x-raw,format=") + format + ",width=" + std::to_string(w) +
         ",height=" + std::to_string(h) + ",framerate=30/1";
}

/* Pushes one frame through `polarmap <props>` and returns the output bytes (tight rows). */
struct Output {
  std::vector<uint8_t> data;
  int width = 0, height = 0;
  std::optional<PolarImageInfo> polar;
  std::string format;
};

Output run_once(const std::string &props, const char *format, GstVideoFormat vformat, int w, int h,
                const std::vector<uint8_t> &luma, int pad) {
  GstHarness *hh = gst_harness_new_parse(("polarmap " + props).c_str());
  gst_harness_set_src_caps_str(hh, caps_string(format, w, h).c_str());
  Output o;
  GstBuffer *in = make_frame(vformat, w, h, luma, pad);
  EXPECT_EQ(gst_harness_push(hh, in), GST_FLOW_OK);
  GstBuffer *out = gst_harness_pull(hh);
  EXPECT_TRUE(out);
  CapsPtr caps(gst_pad_get_current_caps(hh->sinkpad));
  if (out && caps) {
    GstVideoInfo info;
    gst_video_info_from_caps(&info, caps.get());
    o.width = GST_VIDEO_INFO_WIDTH(&info);
    o.height = GST_VIDEO_INFO_HEIGHT(&info);
    o.format = gst_video_format_to_string(GST_VIDEO_INFO_FORMAT(&info));
    o.polar = get_polar_fields(gst_caps_get_structure(caps.get(), 0));
    GstVideoFrame frame;
    EXPECT_TRUE(gst_video_frame_map(&frame, &info, out, GST_MAP_READ));
    const int bpp = GST_VIDEO_INFO_COMP_PSTRIDE(&info, 0);
    for (int y = 0; y < o.height; ++y) {
      const uint8_t *row = static_cast<const uint8_t *>(GST_VIDEO_FRAME_PLANE_DATA(&frame, 0)) +
                           y * GST_VIDEO_FRAME_PLANE_STRIDE(&frame, 0);
      o.data.insert(o.data.end(), row, row + o.width * bpp);
    }
    gst_video_frame_unmap(&frame);
  }
  if (out) gst_buffer_unref(out);
  gst_harness_teardown(hh);
  return o;
}

void write_camera(const std::string &path, bool fisheye = false) {
  CameraModel c = CameraModel::ideal(1280, 960, 751.0, 641.3, 478.9);
  if (fisheye) {
    c.lens = LensModel::Fisheye;
    c.dist = {0.05, -0.01, 0.002, -0.0004, 0, 0, 0, 0};
  } else {
    c.dist = {-0.28, 0.09, 0.0008, -0.0005, -0.012, 0, 0, 0};
  }
  save_model_file(c, path);
}

/* Runs a pipeline expected to fail; returns the error text. */
std::string pipeline_error(const std::string &launch) {
  const auto r = laser3d::test::run_pipeline(launch, 20);
  EXPECT_TRUE(r.error) << launch;
  return r.error_text;
}

}  // namespace

TEST(PolarMap, DefaultCapsTimestampsAndValidRanges) {
  GstHarness *h = gst_harness_new("polarmap");
  gst_harness_set_src_caps_str(h, caps_string("GRAY8", 640, 480).c_str());
  GstBuffer *in = make_frame(GST_VIDEO_FORMAT_GRAY8, 640, 480, make_luma(640, 480, 1), 0);
  GST_BUFFER_PTS(in) = 123 * GST_MSECOND;
  GST_BUFFER_DTS(in) = 120 * GST_MSECOND;
  GST_BUFFER_DURATION(in) = GST_SECOND / 30;
  GST_BUFFER_FLAG_SET(in, GST_BUFFER_FLAG_DISCONT);
  ASSERT_EQ(gst_harness_push(h, in), GST_FLOW_OK);
  GstBuffer *out = gst_harness_pull(h);
  ASSERT_TRUE(out);
  EXPECT_EQ(GST_BUFFER_PTS(out), 123 * GST_MSECOND);
  EXPECT_EQ(GST_BUFFER_DTS(out), 120 * GST_MSECOND);
  EXPECT_EQ(GST_BUFFER_DURATION(out), GST_SECOND / 30);
  EXPECT_TRUE(GST_BUFFER_FLAG_IS_SET(out, GST_BUFFER_FLAG_DISCONT));
  CapsPtr caps(gst_pad_get_current_caps(h->sinkpad));
  const GstStructure *s = gst_caps_get_structure(caps.get(), 0);
  int w = 0, hh = 0;
  gst_structure_get_int(s, "width", &w);
  gst_structure_get_int(s, "height", &hh);
  EXPECT_EQ(w, 720);
  EXPECT_EQ(hh, 256);
  EXPECT_STREQ(gst_structure_get_string(s, "format"), "GRAY8");
  std::string why;
  const auto polar = get_polar_fields(s, &why);
  ASSERT_TRUE(polar) << why;
  EXPECT_DOUBLE_EQ(polar->grid.center_x, 319.5);
  EXPECT_DOUBLE_EQ(polar->grid.center_y, 239.5);
  EXPECT_DOUBLE_EQ(polar->grid.radius_step, 1.0);
  EXPECT_DOUBLE_EQ(polar->grid.angle_step_deg, 0.5);
  EXPECT_FALSE(polar->undistorted);
  EXPECT_FALSE(polar->intrinsics);
  /* Valid rows: column 0 (angle 0, to the right) reaches the right edge at r = 319.5 > 255:
   * all rows; columns 180 (90 deg, down) and 540 (up) leave the image after r = 239. */
  GBytes *ranges = find_polar_valid_ranges(out);
  ASSERT_TRUE(ranges);
  gsize n = 0;
  const auto *r = static_cast<const ColumnRange *>(g_bytes_get_data(ranges, &n));
  ASSERT_EQ(n, 720 * sizeof(ColumnRange));
  EXPECT_EQ(r[0].first, 0);
  EXPECT_EQ(r[0].last, 255);
  EXPECT_EQ(r[180].first, 0);
  EXPECT_EQ(r[180].last, 239); /* down: y = 239.5 + 239 = 478.5, footprint rows 478-479 */
  EXPECT_EQ(r[540].last, 239); /* up: y = 0.5 */
  /* The meta's GBytes is shared by every buffer of one table. */
  ASSERT_EQ(gst_harness_push(h, make_frame(GST_VIDEO_FORMAT_GRAY8, 640, 480, make_luma(640, 480, 2), 0)), GST_FLOW_OK);
  GstBuffer *out2 = gst_harness_pull(h);
  EXPECT_EQ(find_polar_valid_ranges(out2), ranges);
  /* Outside samples hold outside-value. */
  GstMapInfo map;
  gst_buffer_map(out2, &map, GST_MAP_READ);
  EXPECT_EQ(map.data[size_t(250) * 720 + 180], 0);
  gst_buffer_unmap(out2, &map);
  gst_buffer_unref(out);
  gst_buffer_unref(out2);
  gst_harness_teardown(h);
}

TEST(PolarMap, EveryFormatBitIdenticalOddSizesAndStrides) {
  const int w = 161, h = 121;
  const auto luma = make_luma(w, h, 5);
  const std::string props = "angles=501 center-x=80.3 outside-value=9";
  const Output ref = run_once(props, "GRAY8", GST_VIDEO_FORMAT_GRAY8, w, h, luma, 0);
  ASSERT_EQ(ref.width, 501);
  ASSERT_EQ(ref.height, 256);
  EXPECT_EQ(ref.format, "GRAY8");
  struct Case { const char *name; GstVideoFormat f; int pad; };
  for (const Case c : {Case{"GRAY8", GST_VIDEO_FORMAT_GRAY8, 37}, Case{"YUY2", GST_VIDEO_FORMAT_YUY2, 0},
                       Case{"YUY2", GST_VIDEO_FORMAT_YUY2, 12}, Case{"UYVY", GST_VIDEO_FORMAT_UYVY, 20},
                       Case{"I420", GST_VIDEO_FORMAT_I420, 0}, Case{"I420", GST_VIDEO_FORMAT_I420, 3},
                       Case{"NV12", GST_VIDEO_FORMAT_NV12, 64}}) {
    const Output o = run_once(props, c.name, c.f, w, h, luma, c.pad);
    EXPECT_EQ(o.format, "GRAY8") << c.name;
    EXPECT_EQ(o.data, ref.data) << c.name << " pad " << c.pad;
  }
  for (const char *interp : {"bilinear", "nearest"}) {
    /* outside-value 0: the same in 8 and 16 bits */
    const std::string p = std::string("angles=501 center-x=80.3 interpolation=") + interp;
    const Output r8 = run_once(p, "GRAY8", GST_VIDEO_FORMAT_GRAY8, w, h, luma, 0);
    const Output r16 = run_once(p, "GRAY16_LE", GST_VIDEO_FORMAT_GRAY16_LE, w, h, luma, 6);
    ASSERT_EQ(r16.format, "GRAY16_LE");
    ASSERT_EQ(r16.data.size(), 2 * r8.data.size());
    int worst = 0;
    for (size_t i = 0; i < r8.data.size(); ++i) {
      uint16_t v16;
      std::memcpy(&v16, &r16.data[2 * i], 2);
      worst = std::max(worst, std::abs(int(v16) - 257 * int(r8.data[i])));
      if (std::string(interp) == "nearest") {
        ASSERT_EQ(v16, 257 * r8.data[i]);
      }
    }
    /* GRAY16 keeps what 8 bits round away: at most half an 8-bit step (128.5 of 257). */
    EXPECT_LE(worst, 129) << interp;
  }
}

TEST(PolarMap, CameraFileGivesUndistortedCapsAndScaledK) {
  TempDir dir;
  const std::string cam = dir.file("camera.yaml");
  write_camera(cam);
  const auto luma = make_luma(640, 480, 3);
  const Output o = run_once("camera-file=" + cam + " rectify-phi=1.0 rectify-omega=0.1", "YUY2",
                            GST_VIDEO_FORMAT_YUY2, 640, 480, luma, 0);
  ASSERT_TRUE(o.polar);
  EXPECT_TRUE(o.polar->undistorted);
  ASSERT_TRUE(o.polar->intrinsics);
  /* 1280x960 -> 640x480: f / 2, c = (c + 0.5) / 2 - 0.5. */
  EXPECT_DOUBLE_EQ(o.polar->intrinsics->fx, 375.5);
  EXPECT_DOUBLE_EQ(o.polar->intrinsics->cx, (641.3 + 0.5) / 2 - 0.5);
  EXPECT_DOUBLE_EQ(o.polar->intrinsics->cy, (478.9 + 0.5) / 2 - 0.5);
  EXPECT_DOUBLE_EQ(o.polar->grid.center_x, o.polar->intrinsics->cx);
  EXPECT_DOUBLE_EQ(o.polar->rectify_phi_deg, 1.0);
  EXPECT_DOUBLE_EQ(o.polar->rectify_omega_deg, 0.1);
  /* Fisheye files work too. */
  write_camera(cam, true);
  const Output f = run_once("camera-file=" + cam, "GRAY8", GST_VIDEO_FORMAT_GRAY8, 640, 480, luma, 0);
  ASSERT_TRUE(f.polar);
  EXPECT_TRUE(f.polar->undistorted);
}

TEST(PolarMap, ErrorsNameTheFileTheKeyAndTheLimit) {
  TempDir dir;
  const std::string src = "videotestsrc num-buffers=1 ! video/x-raw,format=GRAY8,width=640,height=480 ! ";
  std::string e = pipeline_error(src + "polarmap camera-file=" + dir.file("nope.yaml") + " ! fakesink");
  EXPECT_NE(e.find("nope.yaml"), std::string::npos) << e;
  {
    std::ofstream bad(dir.file("bad.yaml"));
    bad << "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\ncamera_matrix: [1, 2, 3]\n";
  }
  e = pipeline_error(src + "polarmap camera-file=" + dir.file("bad.yaml") + " ! fakesink");
  EXPECT_NE(e.find("bad.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("camera_matrix"), std::string::npos) << e;
  e = pipeline_error(src + "polarmap radius-max=500 ! fakesink");
  EXPECT_NE(e.find("radius-max 500.00 px is beyond the image by 100.70 px"), std::string::npos) << e;
  EXPECT_NE(e.find("maximum is 399.30 px"), std::string::npos) << e;
  e = pipeline_error("videotestsrc num-buffers=1 ! video/x-raw,format=RGB,width=64,height=48 ! polarmap ! fakesink");
  EXPECT_NE(e.find("unsupported input"), std::string::npos) << e;
  EXPECT_NE(e.find("RGB"), std::string::npos) << e;
  EXPECT_NE(e.find("{ GRAY8, GRAY16_LE, YUY2, UYVY, I420, NV12 }"),
            std::string::npos) << e;
  e = pipeline_error(src + "polarmap rectify-phi=2 ! fakesink");
  EXPECT_NE(e.find("need a camera-file"), std::string::npos) << e;
}

TEST(PolarMap, ZeroAnglesIsRefusedByTheRange) {
  GstElement *e = gst_element_factory_make("polarmap", nullptr);
  GParamSpec *p = g_object_class_find_property(G_OBJECT_GET_CLASS(e), "angles");
  ASSERT_TRUE(p);
  EXPECT_EQ(G_PARAM_SPEC_INT(p)->minimum, 1);
  GValue v = G_VALUE_INIT;
  g_value_init(&v, G_TYPE_INT);
  g_value_set_int(&v, 0);
  EXPECT_TRUE(g_param_value_validate(p, &v)) << "0 is out of range and gets clamped";
  EXPECT_EQ(g_value_get_int(&v), 1);
  for (const char *name : {"camera-file", "center-x", "radius-max", "angles", "interpolation",
                           "rectify-phi", "outside-value", "n-threads"}) {
    GParamSpec *q = g_object_class_find_property(G_OBJECT_GET_CLASS(e), name);
    ASSERT_TRUE(q) << name;
    EXPECT_TRUE(q->flags & GST_PARAM_MUTABLE_PLAYING) << name;
  }
  gst_object_unref(e);
}

/* Properties change from another thread while frames flow: every output frame equals the
 * output of the old settings or of the new ones, bit for bit (never a mix), the caps follow a
 * change of the grid, and the new geometry arrives. */
TEST(PolarMap, ChangesWhilePlayingNeverTearAFrame) {
  const int w = 320, h = 240;
  const auto luma = make_luma(w, h, 11);
  const Output a = run_once("angle-start=0", "YUY2", GST_VIDEO_FORMAT_YUY2, w, h, luma, 0);
  const Output b = run_once("angle-start=45", "YUY2", GST_VIDEO_FORMAT_YUY2, w, h, luma, 0);
  const Output c = run_once("angle-start=45 angles=360", "YUY2", GST_VIDEO_FORMAT_YUY2, w, h, luma, 0);
  ASSERT_NE(a.data, b.data);
  ASSERT_EQ(c.width, 360);

  GstHarness *hh = gst_harness_new_parse("polarmap angle-start=0 n-threads=2");
  gst_harness_set_src_caps_str(hh, caps_string("YUY2", w, h).c_str());
  GstElement *pm = laser3d::test::harness_element(hh, "polarmap");
  std::atomic<bool> stop{false};
  std::atomic<int> pushed{0};
  std::thread pusher([&] {
    while (!stop) {
      if (gst_harness_push(hh, make_frame(GST_VIDEO_FORMAT_YUY2, w, h, luma, 0)) != GST_FLOW_OK) break;
      ++pushed;
    }
  });
  auto wait_frames = [&](int n) {
    const int target = pushed + n;
    while (pushed < target) g_usleep(1000);
  };
  /* The table is rebuilt off the streaming thread (tens of ms): keep pushing until the caps
   * downstream show the new grid (at most 10 s), then a few frames more. */
  auto wait_for_caps = [&](const std::function<bool(const GstStructure *)> &done) {
    const gint64 deadline = g_get_monotonic_time() + 10 * G_USEC_PER_SEC;
    while (g_get_monotonic_time() < deadline) {
      wait_frames(2);
      CapsPtr now(gst_pad_get_current_caps(hh->sinkpad));
      if (now && done(gst_caps_get_structure(now.get(), 0))) break;
    }
    wait_frames(5);
  };
  wait_frames(5);
  g_object_set(pm, "angle-start", 45.0, nullptr);
  wait_for_caps([](const GstStructure *st) {
    double start = 0;
    return gst_structure_get_double(st, "polar-angle-start", &start) && start == 45.0;
  });
  g_object_set(pm, "angles", 360, nullptr);
  wait_for_caps([](const GstStructure *st) {
    int width = 0;
    return gst_structure_get_int(st, "width", &width) && width == 360;
  });
  stop = true;
  pusher.join();

  int seen_a = 0, seen_b = 0, seen_c = 0, other = 0;
  int phase = 0; /* frames must go a -> b -> c, never back */
  while (GstBuffer *out = gst_harness_try_pull(hh)) {
    GstMapInfo map;
    gst_buffer_map(out, &map, GST_MAP_READ);
    const std::vector<uint8_t> bytes(map.data, map.data + map.size);
    gst_buffer_unmap(out, &map);
    gst_buffer_unref(out);
    if (bytes == a.data) {
      ++seen_a;
      EXPECT_EQ(phase, 0);
    } else if (bytes == b.data) {
      ++seen_b;
      EXPECT_LE(phase, 1);
      phase = 1;
    } else if (bytes == c.data) {
      ++seen_c;
      phase = 2;
    } else {
      ++other;
      size_t diff = 0;
      for (size_t i = 0; i < std::min(bytes.size(), b.data.size()); ++i) diff += bytes[i] != b.data[i];
      ADD_FAILURE() << "frame of " << bytes.size() << " bytes matches none; " << diff << " bytes differ from the angle-start=45 frame";
    }
  }
  EXPECT_EQ(other, 0) << "torn or unexpected frames";
  EXPECT_GT(seen_a, 0);
  EXPECT_GT(seen_b, 0);
  EXPECT_GT(seen_c, 0);
  CapsPtr caps(gst_pad_get_current_caps(hh->sinkpad));
  int width = 0;
  gst_structure_get_int(gst_caps_get_structure(caps.get(), 0), "width", &width);
  EXPECT_EQ(width, 360);
  gst_harness_teardown(hh);
}

TEST(PolarMap, LaunchLineFromTheDocs) {
  TempDir dir;
  const auto r = laser3d::test::run_pipeline(
      "videotestsrc num-buffers=3 pattern=circular ! video/x-raw,format=YUY2,width=640,height=480 ! "
      "polarmap ! video/x-raw,format=GRAY8,width=720,height=256 ! fakesink",
      30);
  EXPECT_TRUE(r.eos) << r.error_text;
}
