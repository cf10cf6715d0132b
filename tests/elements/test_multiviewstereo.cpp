// SPDX-License-Identifier: LGPL-2.1-or-later
/* multiviewstereo in pipelines of appsrc views of the synthetic rig (320x240, its true rig
 * file): the depth map and the cloud against the exact truth, the caps fields, the pairing by
 * timestamp (skew posted; frames that never pair dropped, counted, warned), luma read in place
 * from GRAY16 and YUY2, and every bad input a one-line error: a rig file without the camera of
 * a pad, a missing rig file, a size that does not match the calibration, a depth range behind
 * the cameras. */
#include <laser3d/calibration/rig_file.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>
#include <laser3d/simulation/rig_scene.h>

#include <gst/video/video.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>

#include "test_util.h"

using namespace laser3d;

namespace {

constexpr int kW = 320, kH = 240;

struct Views {
  std::unique_ptr<RigScene> scene;
  std::vector<std::vector<uint8_t>> gray8; /* per camera */
  RigTruth truth;                          /* reference, undistorted grid */
};

const Views &views() {
  static const Views v = [] {
    Views out;
    RigSceneParams p = RigSceneParams::defaults();
    p.width = kW;
    p.height = kH;
    p.texture_scale_mm = 6; /* the same ~5 px wavelength as the default 3 mm at 640x480 */
    out.scene = std::make_unique<RigScene>(p);
    for (int c = 0; c < 5; ++c) out.gray8.push_back(out.scene->render(c, 0).gray8());
    const CameraModel &ref = out.scene->rig().cameras[0].camera;
    CameraModel grid = CameraModel::ideal(ref.width, ref.height, ref.fx, ref.cx, ref.cy);
    grid.fy = ref.fy;
    out.truth = out.scene->truth(0, 0, grid);
    return out;
  }();
  return v;
}

using Collected = laser3d::test::CollectedSamples;

void connect(GstElement *pipeline, const char *name, Collected *c) { laser3d::test::collect_samples(pipeline, name, c); }

/* A frame of camera c in `format` (GRAY8, GRAY16_LE, YUY2) at pts. */
GstBuffer *frame(int c, const char *format, GstClockTime pts) {
  const std::vector<uint8_t> &g = views().gray8[size_t(c)];
  GstVideoInfo info;
  gst_video_info_set_format(&info, gst_video_format_from_string(format), kW, kH);
  GstBuffer *b = gst_buffer_new_allocate(nullptr, GST_VIDEO_INFO_SIZE(&info), nullptr);
  GstMapInfo map;
  gst_buffer_map(b, &map, GST_MAP_WRITE);
  const size_t stride = size_t(GST_VIDEO_INFO_PLANE_STRIDE(&info, 0));
  for (int y = 0; y < kH; ++y) {
    uint8_t *row = map.data + size_t(y) * stride;
    for (int x = 0; x < kW; ++x) {
      const uint8_t v = g[size_t(y) * kW + size_t(x)];
      if (std::strcmp(format, "GRAY16_LE") == 0) {
        const uint16_t w = uint16_t(v * 257);
        std::memcpy(row + 2 * x, &w, 2);
      } else if (std::strcmp(format, "YUY2") == 0) {
        row[2 * x] = v;
        row[2 * x + 1] = 128;
      } else {
        row[x] = v;
      }
    }
  }
  gst_buffer_unmap(b, &map);
  GST_BUFFER_PTS(b) = pts;
  GST_BUFFER_DURATION(b) = GST_SECOND / 10;
  return b;
}

std::string rig_file(const test::TempDir &dir, int cameras = 5) {
  Rig rig = views().scene->rig();
  rig.cameras.resize(size_t(cameras));
  const std::string path = dir.file("rig.yaml");
  save_model_file(rig, path);
  return path;
}

struct RunSetup {
  std::string properties;             /* extra multiviewstereo properties */
  std::vector<int> cameras{0, 1, 2, 3, 4};
  std::vector<std::string> formats;   /* per pad; default GRAY8 */
  std::vector<std::string> sizes;     /* per pad "WxH"; default the scene's */
  std::vector<GstClockTime> offsets;  /* per pad, added to every PTS */
  int frames = 1;
};

struct Run {
  test::RunResult result;
  Collected depth, cloud;
};

std::unique_ptr<Run> run(const std::string &rig, const RunSetup &s) {
  std::string line = "multiviewstereo name=s rig-file=" + rig + " min-depth=330 max-depth=520 " + s.properties +
                     " ! queue ! appsink name=depth emit-signals=true sync=false "
                     "s.cloud ! queue ! appsink name=cloud emit-signals=true sync=false ";
  for (size_t i = 0; i < s.cameras.size(); ++i) {
    const std::string format = i < s.formats.size() ? s.formats[i] : "GRAY8";
    std::string size = i < s.sizes.size() ? s.sizes[i] : std::to_string(kW) + "x" + std::to_string(kH);
    const std::string w = size.substr(0, size.find('x')), h = size.substr(size.find('x') + 1);
    line += "appsrc name=a" + std::to_string(i) + " format=time caps=video/x-raw,format=" + format + ",width=" + w +
            ",height=" + h + ",framerate=10/1 ! s.sink_" + std::to_string(s.cameras[i]) + " ";
  }
  auto r = std::make_unique<Run>();
  r->result = test::run_pipeline(line, 120, [&](GstElement *p) {
    connect(p, "depth", &r->depth);
    connect(p, "cloud", &r->cloud);
    gst_element_set_state(p, GST_STATE_PAUSED);
    for (int f = 0; f < s.frames; ++f)
      for (size_t i = 0; i < s.cameras.size(); ++i) {
        const std::string format = i < s.formats.size() ? s.formats[i] : "GRAY8";
        const GstClockTime pts = GstClockTime(f) * GST_SECOND / 10 + (i < s.offsets.size() ? s.offsets[i] : 0);
        test::appsrc_push(p, ("a" + std::to_string(i)).c_str(), frame(s.cameras[i], format.c_str(), pts));
      }
    for (size_t i = 0; i < s.cameras.size(); ++i) test::appsrc_eos(p, ("a" + std::to_string(i)).c_str());
  });
  return r;
}

double caps_double(const std::string &caps, const char *field) {
  GstCaps *c = gst_caps_from_string(caps.c_str());
  double v = NAN;
  if (c) gst_structure_get_double(gst_caps_get_structure(c, 0), field, &v);
  if (c) gst_caps_unref(c);
  return v;
}

/* The depth map of a GRAY16_LE buffer, mm (NaN = level 0). */
std::vector<float> depth_of(GstBuffer *b, double scale, double offset) {
  std::vector<float> d(size_t(kW) * kH, NAN);
  GstMapInfo map;
  gst_buffer_map(b, &map, GST_MAP_READ);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      uint16_t v;
      std::memcpy(&v, map.data + size_t(y) * (2 * kW) + 2 * size_t(x), 2);
      if (v) d[size_t(y) * kW + size_t(x)] = float(offset + scale * v);
    }
  gst_buffer_unmap(b, &map);
  return d;
}

}  // namespace

TEST(MultiviewStereo, DepthMapAndCloudAgainstTheTruth) {
  test::TempDir dir;
  RunSetup s;
  s.offsets = {0, 100000, 0, 300000, 0}; /* 0.3 ms of spread, within the default 1 ms */
  const auto r = run(rig_file(dir), s);
  ASSERT_TRUE(r->result.eos) << r->result.error_text;
  ASSERT_EQ(r->depth.buffers.size(), 1u);
  ASSERT_EQ(r->cloud.buffers.size(), 1u);
  /* caps: the depth map's scale, offset and camera */
  const std::string &caps = r->depth.caps;
  EXPECT_NE(caps.find("format=(string)GRAY16_LE"), std::string::npos) << caps;
  const double scale = caps_double(caps, "depth-scale"), offset = caps_double(caps, "depth-offset");
  EXPECT_DOUBLE_EQ(scale, 0.02);
  EXPECT_DOUBLE_EQ(offset, 0);
  const CameraModel &ref = views().scene->rig().cameras[0].camera;
  const double fx = caps_double(caps, "fx"), cx = caps_double(caps, "cx"), fy = caps_double(caps, "fy"),
               cy = caps_double(caps, "cy");
  /* the virtual reference camera keeps the reference's pinhole matrix (rig_stereo.cpp) */
  EXPECT_DOUBLE_EQ(fx, ref.fx);
  EXPECT_DOUBLE_EQ(fy, ref.fy);
  EXPECT_DOUBLE_EQ(cx, ref.cx);
  EXPECT_DOUBLE_EQ(cy, ref.cy);
  EXPECT_EQ(GST_BUFFER_PTS(r->depth.buffers[0]), 0u);
  /* the depth against the exact depth of the same rays (320x240: a pixel is 1.1 mm at 0.4 m) */
  const std::vector<float> depth = depth_of(r->depth.buffers[0], scale, offset);
  const DepthScore score = score_depth_map(depth.data(), views().truth, 5);
  std::printf("320x240: coverage %.1f%%, <= 1 mm %.1f%%, <= 3 mm %.1f%%, gross %.2f%%, RMS %.3f mm\n",
              100 * score.coverage(), 100 * score.share(score.within_1), 100 * score.share(score.within_3),
              100 * score.share(score.gross), score.rms_rest_mm);
  EXPECT_GT(score.coverage(), 0.85);
  EXPECT_GT(score.share(score.within_1), 0.9);
  EXPECT_GT(score.share(score.within_3), 0.99);
  EXPECT_LT(score.share(score.gross), 0.005);
  /* the cloud: organized, one point per pixel, the same depth, in the reference camera frame */
  EXPECT_NE(r->cloud.caps.find("points=(int)76800"), std::string::npos) << r->cloud.caps;
  EXPECT_NE(r->cloud.caps.find("frame=(string)camera"), std::string::npos) << r->cloud.caps;
  CloudView cloud(r->cloud.buffers[0], GST_MAP_READ);
  ASSERT_EQ(cloud.size(), size_t(kW) * kH);
  size_t points = 0, close = 0;
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const size_t i = size_t(v) * kW + size_t(u);
      const CloudPoint &p = cloud[i];
      ASSERT_EQ(std::isfinite(p.z), std::isfinite(depth[i])) << u << "," << v;
      if (!std::isfinite(p.z)) continue;
      ++points;
      EXPECT_NEAR(p.z, depth[i], 0.5 * scale + 1e-3);
      EXPECT_NEAR(p.x, p.z * (u - cx) / fx, 1e-3);
      EXPECT_NEAR(p.y, p.z * (v - cy) / fy, 1e-3);
      EXPECT_GT(p.strength, 0.f);
      EXPECT_LE(p.strength, 1.f);
      /* against the surface point the truth ray meets (the true camera, not the caps) */
      const float t = views().truth.depth_mm[i];
      const Eigen::Vector3d truth(t * (u - ref.cx) / ref.fx, t * (v - ref.cy) / ref.fy, t);
      if ((Eigen::Vector3d(p.x, p.y, p.z) - truth).norm() < 3) ++close;
    }
  EXPECT_GT(double(close), 0.98 * double(points));
  /* the set's message: the skew and the views */
  const auto sets = r->result.structures("multiviewstereo-set");
  ASSERT_EQ(sets.size(), 1u);
  guint64 skew = 0;
  int n_views = 0;
  gst_structure_get_uint64(sets[0], "skew", &skew);
  gst_structure_get_int(sets[0], "views", &n_views);
  EXPECT_EQ(skew, 300000u);
  EXPECT_EQ(n_views, 5);
}

TEST(MultiviewStereo, FramesThatNeverPairAreDroppedCountedAndWarned) {
  test::TempDir dir;
  RunSetup s;
  s.cameras = {0, 1};
  s.offsets = {0, 10 * GST_MSECOND}; /* 10 ms apart, max-skew 1 ms */
  s.frames = 3;
  const auto r = run(rig_file(dir), s);
  ASSERT_TRUE(r->result.eos) << r->result.error_text;
  EXPECT_TRUE(r->depth.buffers.empty());
  EXPECT_TRUE(r->result.structures("multiviewstereo-set").empty());
  /* every frame is dropped: 0 ms vs 10 ms, 100 vs 10, 100 vs 110, ... and the last one when
   * its partner's stream ends; one warning each */
  int warnings = 0;
  for (GstMessage *m : r->result.warnings) {
    GError *err = nullptr;
    gst_message_parse_warning(m, &err, nullptr);
    const std::string text = err ? err->message : "";
    if (err) g_error_free(err);
    if (text.find("dropped") != std::string::npos) ++warnings;
    if (warnings == 1) {
      EXPECT_NE(text.find("max-skew 1.000 ms"), std::string::npos) << text;
    }
  }
  EXPECT_EQ(warnings, 6);
}

TEST(MultiviewStereo, EveryTimestampedSetIsReconstructed) {
  test::TempDir dir;
  RunSetup s;
  s.cameras = {0, 1, 2};
  s.frames = 2;
  s.offsets = {0, 0, 0};
  s.properties = "max-skew=500000";
  const auto ok = run(rig_file(dir), s);
  ASSERT_TRUE(ok->result.eos) << ok->result.error_text;
  EXPECT_EQ(ok->depth.buffers.size(), 2u);
  EXPECT_EQ(ok->result.structures("multiviewstereo-set").size(), 2u);
}

TEST(MultiviewStereo, RigWithoutTheCameraOfAPadIsAnError) {
  test::TempDir dir;
  RunSetup s;
  s.cameras = {0, 1, 4};
  const std::string rig = rig_file(dir, 3);
  const auto r = run(rig, s);
  ASSERT_TRUE(r->result.error);
  EXPECT_NE(r->result.error_text.find("sink_4"), std::string::npos) << r->result.error_text;
  EXPECT_NE(r->result.error_text.find("camera_4_camera_matrix"), std::string::npos) << r->result.error_text;
  EXPECT_NE(r->result.error_text.find(rig), std::string::npos) << r->result.error_text;
}

TEST(MultiviewStereo, NoReferencePadIsAnError) {
  test::TempDir dir;
  RunSetup s;
  s.cameras = {1, 2};
  const auto r = run(rig_file(dir), s);
  ASSERT_TRUE(r->result.error);
  EXPECT_NE(r->result.error_text.find("no sink_0"), std::string::npos) << r->result.error_text;
}

TEST(MultiviewStereo, MissingRigFileIsAnError) {
  test::TempDir dir;
  RunSetup s;
  s.cameras = {0, 1};
  const auto r = run(dir.file("no-such-rig.yaml"), s);
  ASSERT_TRUE(r->result.error);
  EXPECT_NE(r->result.error_text.find("no-such-rig.yaml"), std::string::npos) << r->result.error_text;
}

TEST(MultiviewStereo, SizeThatDoesNotMatchTheCalibrationIsAnError) {
  test::TempDir dir;
  RunSetup s;
  s.cameras = {0, 2};
  s.sizes = {"320x240", "320x180"};
  const auto r = run(rig_file(dir), s);
  ASSERT_TRUE(r->result.error);
  EXPECT_NE(r->result.error_text.find("sink_2: 320x180 does not match camera 2"), std::string::npos)
      << r->result.error_text;
}

TEST(MultiviewStereo, DepthRangeBehindTheCamerasIsAnError) {
  test::TempDir dir;
  RunSetup s;
  s.cameras = {0, 1};
  s.properties = "min-depth=-10";
  /* run() sets min-depth=330 first; the later setting wins */
  const auto r = run(rig_file(dir), s);
  ASSERT_TRUE(r->result.error);
  EXPECT_NE(r->result.error_text.find("behind or at the cameras"), std::string::npos) << r->result.error_text;
}

TEST(MultiviewStereo, LumaIsReadInPlaceFromYuy2AndGray16) {
  test::TempDir dir;
  const std::string rig = rig_file(dir);
  const auto gray8 = run(rig, RunSetup{});
  RunSetup yuy2;
  yuy2.formats = {"YUY2", "YUY2", "GRAY8", "YUY2", "YUY2"};
  const auto packed = run(rig, yuy2);
  RunSetup gray16;
  gray16.formats = std::vector<std::string>(5, "GRAY16_LE");
  const auto wide = run(rig, gray16);
  for (const auto *r : {gray8.get(), packed.get(), wide.get()}) {
    ASSERT_TRUE(r->result.eos) << r->result.error_text;
    ASSERT_EQ(r->depth.buffers.size(), 1u);
  }
  const std::vector<float> a = depth_of(gray8->depth.buffers[0], 0.02, 0);
  const std::vector<float> b = depth_of(packed->depth.buffers[0], 0.02, 0);
  const std::vector<float> c = depth_of(wide->depth.buffers[0], 0.02, 0);
  /* YUY2's luma is the same 8-bit samples: the same depth map, bit for bit */
  for (size_t i = 0; i < a.size(); ++i) ASSERT_TRUE((a[i] == b[i]) || (std::isnan(a[i]) && std::isnan(b[i]))) << i;
  /* GRAY16 (257 x the same levels) is resampled without the 8-bit rounding of GRAY8: the same
   * surface within a few hundredths of a mm, the same coverage */
  size_t both = 0, close = 0, only_one = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const bool va = std::isfinite(a[i]), vc = std::isfinite(c[i]);
    if (va && vc) {
      ++both;
      if (std::abs(a[i] - c[i]) < 0.1f) ++close;
    } else if (va != vc) {
      ++only_one;
    }
  }
  EXPECT_GT(double(close), 0.98 * double(both));
  EXPECT_LT(double(only_one), 0.03 * double(both));
  const DepthScore s16 = score_depth_map(c.data(), views().truth, 5);
  EXPECT_GT(s16.share(s16.within_1), 0.9);
}

TEST(MultiviewStereo, EvenWindowIsRefused) {
  GstElement *e = gst_element_factory_make("multiviewstereo", nullptr);
  ASSERT_TRUE(e);
  g_object_set(e, "window", 9, nullptr);
  g_object_set(e, "window", 8, nullptr); /* refused: the previous value stays */
  int window = 0;
  g_object_get(e, "window", &window, nullptr);
  EXPECT_EQ(window, 9);
  gst_object_unref(e);
}
