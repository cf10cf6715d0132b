// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* rigscenesrc: free-running frames are RigScene's camera N at the buffer's PTS (bit-identical),
 * the truth moves with the subject as origin(t) = (0, 0, distance) + v t (rig_scene.h), the
 * depth in the truth is every pixel's, trigger mode renders exactly the commanded running time
 * and delivers it no earlier than that time on the clock, triggers are refused when not in
 * trigger mode, and the five cameras see different views. */
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/meta.h>
#include <laser3d/simulation/rig_scene.h>

#include <gst/app/gstappsink.h>
#include <gst/check/gstharness.h>
#include <gst/video/video.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "test_util.h"

using namespace laser3d;

namespace {

constexpr int kW = 64, kH = 48;

struct Pulled {
  std::vector<uint8_t> bytes;
  GstClockTime pts = GST_CLOCK_TIME_NONE, duration = GST_CLOCK_TIME_NONE;
  double subject_x = NAN, subject_z = NAN, depth_centre = NAN;
  size_t depth_bytes = 0;
  std::vector<float> depth;
  int camera = -1;
};

Pulled read_buffer(GstBuffer *buffer) {
  Pulled p;
  GstMapInfo map;
  EXPECT_TRUE(gst_buffer_map(buffer, &map, GST_MAP_READ));
  p.bytes.assign(map.data, map.data + map.size);
  gst_buffer_unmap(buffer, &map);
  p.pts = GST_BUFFER_PTS(buffer);
  p.duration = GST_BUFFER_DURATION(buffer);
  const GstStructure *meta = find_structure_meta(buffer, kSceneTruthMeta);
  EXPECT_NE(meta, nullptr);
  if (!meta) return p;
  gst_structure_get_double(meta, "subject-x", &p.subject_x);
  gst_structure_get_double(meta, "subject-z", &p.subject_z);
  gst_structure_get_double(meta, "depth-centre-mm", &p.depth_centre);
  gst_structure_get_int(meta, "camera", &p.camera);
  GBytes *depth = nullptr;
  gst_structure_get(meta, "depth", G_TYPE_BYTES, &depth, nullptr);
  if (depth) {
    gsize n = 0;
    const float *d = static_cast<const float *>(g_bytes_get_data(depth, &n));
    p.depth_bytes = n;
    p.depth.assign(d, d + n / sizeof(float));
    g_bytes_unref(depth);
  }
  return p;
}

std::string caps(int w = kW, int h = kH) {
  return "video/x-raw,format=GRAY8,width=" + std::to_string(w) + ",height=" +
         std::to_string(h) + ",framerate=10/1";
}

RigSceneParams params_like_element(int w, int h, double vx) {
  RigSceneParams p = RigSceneParams::defaults();
  p.width = w;
  p.height = h;
  p.velocity_mm_s = Eigen::Vector3d(vx, 0, 0);
  p.samples = 1;
  p.edge_samples = 1;
  p.threads = 1;
  return p;
}

}  // namespace

TEST(RigSceneSrc, FreeRunningFramesAreTheRigCameraAtTheirPts) {
  test::HarnessPtr h = gst_harness_new_parse(
      "rigscenesrc rig-camera=2 velocity-x=100 samples=1 edge-samples=1");
  gst_harness_set_sink_caps_str(h.get(), caps().c_str());
  gst_harness_play(h.get());
  const RigScene scene(params_like_element(kW, kH, 100));
  for (int i = 0; i < 3; ++i) {
    GstBuffer *buffer = gst_harness_pull(h.get());
    ASSERT_NE(buffer, nullptr);
    const Pulled p = read_buffer(buffer);
    gst_buffer_unref(buffer);
    EXPECT_EQ(p.pts, GstClockTime(i) * 100 * GST_MSECOND);
    EXPECT_EQ(p.duration, 100 * GST_MSECOND);
    EXPECT_EQ(p.camera, 2);
    const RigView view = scene.render(2, gint64(p.pts));
    EXPECT_EQ(p.bytes, view.gray8()) << "frame " << i;
    /* rig_scene.h: origin(t) = (offset_x, offset_y, distance) + v t, offset 0, v = 100 mm/s */
    EXPECT_NEAR(p.subject_x, 100.0 * double(p.pts) / 1e9, 1e-9);
    EXPECT_NEAR(p.subject_z, 405.0, 1e-9);
    ASSERT_EQ(p.depth_bytes, size_t(kW) * kH * sizeof(float));
    for (size_t k = 0; k < p.depth.size(); ++k) {
      const bool both_nan = std::isnan(p.depth[k]) && std::isnan(view.depth_mm[k]);
      ASSERT_TRUE(both_nan || p.depth[k] == view.depth_mm[k]) << "pixel " << k;
    }
    /* the right camera looks at the face (nose ~384 mm, edge ~455 mm) at its centre */
    EXPECT_GT(p.depth_centre, 370.0);
    EXPECT_LT(p.depth_centre, 470.0);
  }
}

TEST(RigSceneSrc, CamerasSeeDifferentViewsAndTheSubjectMoves) {
  std::vector<std::vector<uint8_t>> images;
  for (int camera = 0; camera < 5; ++camera) {
    test::HarnessPtr h = gst_harness_new_parse(
        ("rigscenesrc samples=1 edge-samples=1 rig-camera=" + std::to_string(camera)).c_str());
    gst_harness_set_sink_caps_str(h.get(), caps().c_str());
    gst_harness_play(h.get());
    GstBuffer *buffer = gst_harness_pull(h.get());
    ASSERT_NE(buffer, nullptr);
    images.push_back(read_buffer(buffer).bytes);
    gst_buffer_unref(buffer);
  }
  for (int a = 0; a < 5; ++a)
    for (int b = a + 1; b < 5; ++b) EXPECT_NE(images[size_t(a)], images[size_t(b)]) << a << " " << b;
}

namespace {

GstClockTime running_time_now(GstElement *pipeline) {
  GstClock *clock = gst_element_get_clock(pipeline);
  EXPECT_NE(clock, nullptr);
  if (!clock) return 0;
  const GstClockTime now = gst_clock_get_time(clock);
  gst_object_unref(clock);
  return now - gst_element_get_base_time(pipeline);
}

}  // namespace

TEST(RigSceneSrc, TriggerRendersTheCommandedInstant) {
  GError *error = nullptr;
  GstElement *pipeline = gst_parse_launch(
      ("rigscenesrc name=src trigger-mode=true velocity-x=50 samples=1 edge-samples=1 ! " +
       caps() + " ! appsink name=sink sync=false")
          .c_str(),
      &error);
  ASSERT_NE(pipeline, nullptr) << (error ? error->message : "");
  struct Stop { /* the pipeline stops however the test ends */
    GstElement *p;
    ~Stop() {
      gst_element_set_state(p, GST_STATE_NULL);
      gst_object_unref(p);
    }
  } stop{pipeline};
  ObjectPtr<GstElement> src_ref(gst_bin_get_by_name(GST_BIN(pipeline), "src"));
  ObjectPtr<GstElement> sink_ref(gst_bin_get_by_name(GST_BIN(pipeline), "sink"));
  GstElement *src = src_ref.get(), *sink = sink_ref.get();
  /* as a rig board does: a fixed base time, never redistributed (start time NONE) */
  ObjectPtr<GstClock> clock(gst_system_clock_obtain());
  gst_pipeline_use_clock(GST_PIPELINE(pipeline), clock.get());
  gst_element_set_start_time(pipeline, GST_CLOCK_TIME_NONE);
  gst_element_set_base_time(pipeline, gst_clock_get_time(clock.get()));
  ASSERT_NE(gst_element_set_state(pipeline, GST_STATE_PLAYING), GST_STATE_CHANGE_FAILURE);
  /* nothing comes without a trigger */
  EXPECT_EQ(gst_app_sink_try_pull_sample(GST_APP_SINK(sink), 150 * GST_MSECOND), nullptr);

  const GstClockTime t1 = running_time_now(pipeline) + 40 * GST_MSECOND;
  const GstClockTime t2 = t1 + 7 * GST_MSECOND + 123457; /* not on any frame grid */
  gboolean accepted = FALSE;
  g_signal_emit_by_name(src, "trigger", guint64(t1), &accepted);
  EXPECT_TRUE(accepted);
  g_signal_emit_by_name(src, "trigger", guint64(t2), &accepted);
  EXPECT_TRUE(accepted);
  const RigScene scene(params_like_element(kW, kH, 50));
  for (GstClockTime t : {t1, t2}) {
    GstSample *sample = gst_app_sink_try_pull_sample(GST_APP_SINK(sink), 5 * GST_SECOND);
    ASSERT_NE(sample, nullptr);
    const GstClockTime arrived = running_time_now(pipeline);
    const Pulled p = read_buffer(gst_sample_get_buffer(sample));
    gst_sample_unref(sample);
    EXPECT_EQ(p.pts, t);
    EXPECT_GE(arrived, t) << "delivered before its exposure";
    EXPECT_NEAR(p.subject_x, 50.0 * double(t) / 1e9, 1e-9);
    EXPECT_EQ(p.bytes, scene.render(0, gint64(t)).gray8());
  }
}

TEST(RigSceneSrc, TriggerIsRefusedWhenFreeRunning) {
  GstElement *src = gst_element_factory_make("rigscenesrc", nullptr);
  ASSERT_NE(src, nullptr);
  gboolean accepted = TRUE;
  g_signal_emit_by_name(src, "trigger", guint64(GST_SECOND), &accepted);
  EXPECT_FALSE(accepted);
  g_object_set(src, "trigger-mode", TRUE, nullptr);
  g_signal_emit_by_name(src, "trigger", guint64(GST_CLOCK_TIME_NONE), &accepted);
  EXPECT_FALSE(accepted) << "an invalid time is refused";
  for (int i = 0; i < 64; ++i) {
    g_signal_emit_by_name(src, "trigger", guint64(i) * GST_MSECOND, &accepted);
    EXPECT_TRUE(accepted);
  }
  g_signal_emit_by_name(src, "trigger", guint64(GST_SECOND), &accepted);
  EXPECT_FALSE(accepted) << "at most 64 pending triggers";
  gst_object_unref(src);
}
