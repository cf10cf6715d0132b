// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laserscenesrc: camera-like timestamps (non-live and live), every format carries the same luma,
 * seed determinism, the frame cache, the truth message/meta reconstructs the exact frame and
 * curve, files and properties are checked, negotiation failures name what is accepted. */
#include <laser3d/gst/meta.h>
#include <laser3d/gst/scene_structure.h>
#include <laser3d/simulation/scene_parameters.h>
#include <laser3d/simulation/scene.h>

#include <gst/app/gstappsink.h>
#include <gst/check/gstharness.h>
#include <gst/video/video.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <string>
#include <vector>

#include "test_util.h"

using namespace laser3d;
using laser3d::test::RunResult;
using laser3d::test::TempDir;

namespace {

struct Frame {
  std::vector<uint8_t> bytes;
  GstClockTime pts, dts, duration;
  guint64 offset, offset_end;
  const GstStructure *meta = nullptr; /* valid while `buffer` lives */
  GstBuffer *buffer = nullptr;
  Frame() = default;
  Frame(const Frame &) = delete;
  Frame(Frame &&o) noexcept { *this = std::move(o); }
  Frame &operator=(Frame &&o) noexcept {
    std::swap(bytes, o.bytes);
    pts = o.pts;
    dts = o.dts;
    duration = o.duration;
    offset = o.offset;
    offset_end = o.offset_end;
    std::swap(meta, o.meta);
    std::swap(buffer, o.buffer);
    return *this;
  }
  ~Frame() {
    if (buffer) gst_buffer_unref(buffer);
  }
};

/* Pulls `n` buffers of laserscenesrc with `properties` negotiated to `caps`. */
std::vector<Frame> pull_frames(const std::string &properties, const std::string &caps, int n) {
  laser3d::test::HarnessPtr h = gst_harness_new_parse(("laserscenesrc " + properties).c_str());
  gst_harness_set_sink_caps_str(h, caps.c_str());
  gst_harness_play(h);
  std::vector<Frame> frames;
  for (int i = 0; i < n; ++i) {
    GstBuffer *b = gst_harness_pull(h);
    EXPECT_TRUE(b) << "buffer " << i;
    if (!b) break;
    Frame f;
    GstMapInfo map;
    EXPECT_TRUE(gst_buffer_map(b, &map, GST_MAP_READ));
    f.bytes.resize(map.size);
    if (map.size) std::memcpy(f.bytes.data(), map.data, map.size);
    gst_buffer_unmap(b, &map);
    f.pts = GST_BUFFER_PTS(b);
    f.dts = GST_BUFFER_DTS(b);
    f.duration = GST_BUFFER_DURATION(b);
    f.offset = GST_BUFFER_OFFSET(b);
    f.offset_end = GST_BUFFER_OFFSET_END(b);
    f.meta = find_structure_meta(b, kSceneTruthMeta);
    f.buffer = b;
    frames.push_back(std::move(f));
  }
  h.reset();
  return frames;
}

TEST(LaserSceneSrc, TimestampsDurationsAndOffsetsLikeACamera) {
  for (const char *rate : {"15/1", "30000/1001"}) {
    SCOPED_TRACE(rate);
    const auto frames = pull_frames(
        "", std::string("video/x-raw,format=GRAY8,width=320,height=240,framerate=") + rate, 6);
    ASSERT_EQ(frames.size(), 6u);
    int n = 0, d = 1;
    sscanf(rate, "%d/%d", &n, &d);
    for (size_t i = 0; i < frames.size(); ++i) {
      const GstClockTime pts = gst_util_uint64_scale(i, GST_SECOND * guint64(d), guint64(n));
      const GstClockTime next = gst_util_uint64_scale(i + 1, GST_SECOND * guint64(d), guint64(n));
      EXPECT_EQ(frames[i].pts, pts);
      EXPECT_EQ(frames[i].duration, next - pts);
      EXPECT_FALSE(GST_CLOCK_TIME_IS_VALID(frames[i].dts));
      EXPECT_EQ(frames[i].offset, i);
      EXPECT_EQ(frames[i].offset_end, i + 1);
      EXPECT_EQ(frames[i].bytes.size(), 320u * 240u);
      ASSERT_TRUE(frames[i].meta);
      guint64 frame = 0, meta_pts = 0;
      EXPECT_TRUE(gst_structure_get_uint64(frames[i].meta, "frame", &frame));
      EXPECT_TRUE(gst_structure_get_uint64(frames[i].meta, "pts", &meta_pts));
      EXPECT_EQ(frame, i);
      EXPECT_EQ(meta_pts, pts);
      double t = -1;
      EXPECT_TRUE(gst_structure_get_double(frames[i].meta, "time", &t));
      EXPECT_DOUBLE_EQ(t, double(i) * d / n) << "scene time of the frame";
    }
  }
}

TEST(LaserSceneSrc, DefaultsAre640x480At30GRAY8AndAnySizeWorks) {
  {
    const auto frames = pull_frames("num-buffers=1", "video/x-raw", 1);
    ASSERT_EQ(frames.size(), 1u);
    EXPECT_EQ(frames[0].bytes.size(), 640u * 480u);
    EXPECT_EQ(frames[0].duration, gst_util_uint64_scale(1, GST_SECOND, 30));
  }
  /* odd sizes: rows padded to 4 bytes as GstVideoInfo says; the camera scales with the size */
  const auto frames = pull_frames("", "video/x-raw,format=GRAY8,width=321,height=203,framerate=10/1", 1);
  ASSERT_EQ(frames.size(), 1u);
  GstVideoInfo info;
  gst_video_info_set_format(&info, GST_VIDEO_FORMAT_GRAY8, 321, 203);
  EXPECT_EQ(frames[0].bytes.size(), GST_VIDEO_INFO_SIZE(&info));
  double fx = 0, fy = 0;
  ASSERT_TRUE(gst_structure_get_double(frames[0].meta, "camera-fx", &fx));
  ASSERT_TRUE(gst_structure_get_double(frames[0].meta, "camera-fy", &fy));
  EXPECT_DOUBLE_EQ(fx, 375.5 * 321 / 640);
  EXPECT_DOUBLE_EQ(fy, 375.5 * 203 / 480);
}

TEST(LaserSceneSrc, EveryFormatCarriesTheSameLuma) {
  const std::string props = "seed=11 noise-sigma=2 speckle=0.2 peak-level=300 ";
  const std::string size = ",width=320,height=240,framerate=30/1";
  const auto g8 = pull_frames(props, "video/x-raw,format=GRAY8" + size, 3);
  const auto g16 = pull_frames(props, "video/x-raw,format=GRAY16_LE" + size, 3);
  const auto yuy2 = pull_frames(props, "video/x-raw,format=YUY2" + size, 3);
  ASSERT_EQ(g8.size(), 3u);
  ASSERT_EQ(g16.size(), 3u);
  ASSERT_EQ(yuy2.size(), 3u);
  size_t lit = 0;
  for (size_t f = 0; f < 3; ++f) {
    ASSERT_EQ(g16[f].bytes.size(), 320u * 240u * 2);
    ASSERT_EQ(yuy2[f].bytes.size(), 320u * 240u * 2);
    for (size_t i = 0; i < 320u * 240u; ++i) {
      const int y8 = g8[f].bytes[i];
      const int y16 = g16[f].bytes[2 * i] | (g16[f].bytes[2 * i + 1] << 8); /* little-endian */
      ASSERT_EQ(yuy2[f].bytes[2 * i], y8) << "YUY2 luma == GRAY8, frame " << f << " pixel " << i;
      ASSERT_EQ(yuy2[f].bytes[2 * i + 1], 128) << "neutral chroma";
      ASSERT_LE(std::abs(y16 - 257 * y8), 129) << "GRAY16 = 257 x luma (full precision)";
      lit += y8 > 100;
    }
  }
  EXPECT_GT(lit, 1000u) << "the frames show the ring";
}

TEST(LaserSceneSrc, SameSeedSameFramesOtherSeedOtherNoise) {
  const std::string caps = "video/x-raw,format=GRAY8,width=320,height=240,framerate=30/1";
  const auto a = pull_frames("seed=5 noise-sigma=3", caps, 2);
  const auto b = pull_frames("seed=5 noise-sigma=3", caps, 2);
  const auto c = pull_frames("seed=6 noise-sigma=3", caps, 2);
  ASSERT_EQ(a.size(), 2u);
  ASSERT_EQ(b.size(), 2u);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(a[0].bytes, b[0].bytes);
  EXPECT_EQ(a[1].bytes, b[1].bytes);
  EXPECT_NE(a[0].bytes, c[0].bytes);
  EXPECT_NE(a[0].bytes, a[1].bytes) << "fresh noise every frame";
}

TEST(LaserSceneSrc, CacheReplaysTheRenderedFramesWithFreshTimestamps) {
  const std::string caps = "video/x-raw,format=GRAY8,width=320,height=240,framerate=30/1";
  const auto live = pull_frames("scene=conveyor seed=3", caps, 3);
  const auto cached = pull_frames("scene=conveyor seed=3 cache-frames=3", caps, 8);
  ASSERT_EQ(cached.size(), 8u);
  for (size_t i = 0; i < cached.size(); ++i) {
    EXPECT_EQ(cached[i].bytes, live[i % 3].bytes) << "frame " << i << " replays frame " << i % 3;
    EXPECT_EQ(cached[i].pts, gst_util_uint64_scale(i, GST_SECOND, 30));
    EXPECT_EQ(cached[i].offset, i);
    guint64 frame = 0, content = 0;
    ASSERT_TRUE(gst_structure_get_uint64(cached[i].meta, "frame", &frame));
    ASSERT_TRUE(gst_structure_get_uint64(cached[i].meta, "scene-frame", &content));
    EXPECT_EQ(frame, i);
    EXPECT_EQ(content, i % 3);
  }
  /* replayed memory is shared read-only: a downstream writer gets its own copy */
  GstBuffer *b = gst_buffer_ref(cached[4].buffer);
  b = gst_buffer_make_writable(b);
  GstMapInfo map;
  ASSERT_TRUE(gst_buffer_map(b, &map, GST_MAP_WRITE));
  std::memset(map.data, 0, map.size);
  gst_buffer_unmap(b, &map);
  gst_buffer_unref(b);
  GstMapInfo again;
  ASSERT_TRUE(gst_buffer_map(cached[7].buffer, &again, GST_MAP_READ));
  ASSERT_EQ(again.size, live[1].bytes.size());
  EXPECT_EQ(std::memcmp(again.data, live[1].bytes.data(), again.size), 0);
  gst_buffer_unmap(cached[7].buffer, &again);
}

TEST(LaserSceneSrc, LiveSourceIsPacedByTheClockAndReportsItsLatency) {
  std::vector<std::pair<GstClockTime, gint64>> arrivals;
  std::mutex lock;
  GstClockTime latency_min = GST_CLOCK_TIME_NONE, latency_max = 0;
  gboolean live = FALSE;
  const RunResult r = laser3d::test::run_pipeline(
      "laserscenesrc is-live=true num-buffers=6 ! "
      "video/x-raw,format=GRAY8,width=160,height=120,framerate=20/1 ! fakesink name=sink sync=true",
      30, [&](GstElement *pipeline) {
        GstElement *sink = gst_bin_get_by_name(GST_BIN(pipeline), "sink");
        GstPad *pad = gst_element_get_static_pad(sink, "sink");
        gst_pad_add_probe(
            pad, GST_PAD_PROBE_TYPE_BUFFER,
            [](GstPad *p, GstPadProbeInfo *info, gpointer data) -> GstPadProbeReturn {
              auto *ctx = static_cast<std::pair<std::vector<std::pair<GstClockTime, gint64>> *, std::mutex *> *>(data);
              std::lock_guard<std::mutex> g(*ctx->second);
              ctx->first->emplace_back(GST_BUFFER_PTS(GST_PAD_PROBE_INFO_BUFFER(info)), g_get_monotonic_time());
              (void)p;
              return GST_PAD_PROBE_OK;
            },
            new std::pair<std::vector<std::pair<GstClockTime, gint64>> *, std::mutex *>(&arrivals, &lock),
            [](gpointer data) {
              delete static_cast<std::pair<std::vector<std::pair<GstClockTime, gint64>> *, std::mutex *> *>(data);
            });
        gst_object_unref(pad);
        gst_object_unref(sink);
      });
  ASSERT_TRUE(r.eos) << r.error_text;
  ASSERT_EQ(arrivals.size(), 6u);
  const GstClockTime frame = GST_SECOND / 20;
  for (size_t i = 1; i < arrivals.size(); ++i)
    EXPECT_EQ(arrivals[i].first - arrivals[0].first, i * frame) << "PTS = start + n x duration";
  const double elapsed_s = double(arrivals.back().second - arrivals.front().second) / 1e6;
  EXPECT_GT(elapsed_s, 5 * 0.05 * 0.8) << "six frames at 20 fps take ~250 ms";
  /* the latency query of a live source: one frame */
  GstElement *src = gst_element_factory_make("laserscenesrc", nullptr);
  GstElement *sink = gst_element_factory_make("fakesink", nullptr);
  GstElement *pipe = gst_pipeline_new(nullptr);
  g_object_set(src, "is-live", TRUE, nullptr);
  gst_bin_add_many(GST_BIN(pipe), src, sink, nullptr);
  GstCaps *caps = gst_caps_from_string("video/x-raw,width=64,height=48,framerate=25/1");
  ASSERT_TRUE(gst_element_link_filtered(src, sink, caps));
  gst_caps_unref(caps);
  ASSERT_NE(gst_element_set_state(pipe, GST_STATE_PLAYING), GST_STATE_CHANGE_FAILURE);
  ASSERT_NE(gst_element_get_state(pipe, nullptr, nullptr, 10 * GST_SECOND), GST_STATE_CHANGE_FAILURE);
  GstQuery *q = gst_query_new_latency();
  ASSERT_TRUE(gst_element_query(src, q));
  gst_query_parse_latency(q, &live, &latency_min, &latency_max);
  gst_query_unref(q);
  gst_element_set_state(pipe, GST_STATE_NULL);
  gst_object_unref(pipe);
  EXPECT_TRUE(live);
  EXPECT_EQ(latency_min, GST_SECOND / 25);
  EXPECT_EQ(latency_max, GST_CLOCK_TIME_NONE) << "frames are rendered when due, never dropped";
}

/* Issue 15: `laserscenesrc is-live=true ! fakesink sync=true` warned "Pipeline construction is
 * invalid, please add queues" (a maximum latency of one frame, below the sink's 20 ms
 * processing deadline). No warning at all, at the default frame rate and a fast one. */
TEST(LaserSceneSrc, LiveSourceStraightIntoASyncingSinkGivesNoLatencyWarning) {
  for (const char *caps : {"", " ! video/x-raw,width=160,height=120,framerate=100/1"}) {
    const RunResult r = laser3d::test::run_pipeline(
        std::string("laserscenesrc is-live=true num-buffers=8") + caps + " ! fakesink sync=true", 30);
    ASSERT_TRUE(r.eos) << r.error_text;
    std::string texts;
    for (GstMessage *m : r.warnings) {
      GError *e = nullptr;
      gst_message_parse_warning(m, &e, nullptr);
      texts += std::string(e ? e->message : "?") + "; ";
      if (e) g_error_free(e);
    }
    EXPECT_TRUE(r.warnings.empty()) << caps << ": " << texts;
  }
}

/* The truth message names the exact parameters: the frame it describes is reproduced bit for
 * bit by laser3d::Scene from SceneParams::from_structure, and its curve equals that of a scene
 * built here from the same values set by hand. */
TEST(LaserSceneSrc, TruthMessageReconstructsTheFrameAndTheCurve) {
  const std::string props =
      "scene=pipe seed=9 dent-depth=2.5 dent-angle=40 dent-width=25 pipe-offset-x=3 pipe-tilt-y=2 "
      "pipe-ovality=0.03 cone-phi=1.0 cone-omega=0.1 cone-tx=1.4 cone-ty=0.8 occluded-start=80 "
      "occluded-width=10 spot-level=120 glow-level=10 speed=20";
  const auto frames = pull_frames(props, "video/x-raw,format=GRAY8,width=640,height=480,framerate=30/1", 3);
  ASSERT_EQ(frames.size(), 3u);
  for (const Frame &f : frames) {
    ASSERT_TRUE(f.meta);
    const SceneParams from_truth = scene_params_from_structure(f.meta);
    guint64 content = 0;
    double t = 0;
    ASSERT_TRUE(gst_structure_get_uint64(f.meta, "scene-frame", &content));
    ASSERT_TRUE(gst_structure_get_double(f.meta, "time", &t));
    const Scene scene(from_truth, 640, 480);
    std::vector<float> luma(640 * 480);
    scene.render(content, t, luma.data(), 640);
    std::vector<uint8_t> expected(640 * 480);
    quantize_luma(luma.data(), 640, 640, 480, SceneFormat::Gray8, expected.data(), 640);
    EXPECT_EQ(expected, f.bytes) << "the frame is reproduced from its truth";

    SceneParams by_hand = SceneParams::defaults(SceneKind::Pipe);
    by_hand.image.seed = 9;
    by_hand.pipe.dent = PipeDent{2.5, 40, 25, 0, 0};
    by_hand.pipe.offset_x_mm = 3;
    by_hand.pipe.tilt_y_deg = 2;
    by_hand.pipe.ovality = 0.03;
    by_hand.cone = ConeSensor::pirate_prototype();
    by_hand.occlusion = ConeOcclusion{80, 10};
    by_hand.speed_mm_s = 20;
    const Scene mine(by_hand, 640, 480);
    const FrameTruth a = scene.truth(content, t), b = mine.truth(content, t);
    ASSERT_EQ(a.curves.size(), 1u);
    ASSERT_EQ(a.curves.size(), b.curves.size());
    ASSERT_EQ(a.curves[0].points.size(), b.curves[0].points.size());
    for (size_t i = 0; i < a.curves[0].points.size(); ++i)
      ASSERT_LT((a.curves[0].points[i].camera_point - b.curves[0].points[i].camera_point).norm(), 1e-12);
    int points = 0;
    ASSERT_TRUE(gst_structure_get_int(f.meta, "points", &points));
    EXPECT_EQ(size_t(points), a.point_count());
    gboolean spot = FALSE;
    double sx = 0, sy = 0;
    ASSERT_TRUE(gst_structure_get_boolean(f.meta, "spot-visible", &spot));
    ASSERT_TRUE(gst_structure_get_double(f.meta, "spot-x", &sx));
    ASSERT_TRUE(gst_structure_get_double(f.meta, "spot-y", &sy));
    ASSERT_TRUE(spot && a.spot_pixel);
    EXPECT_DOUBLE_EQ(sx, a.spot_pixel->x());
    EXPECT_DOUBLE_EQ(sy, a.spot_pixel->y());
  }
  /* the bus message carries the same structure */
  const RunResult r = laser3d::test::run_pipeline(
      "laserscenesrc " + props + " num-buffers=2 ! video/x-raw,width=640,height=480 ! fakesink");
  ASSERT_TRUE(r.eos) << r.error_text;
  const auto messages = r.structures("laserscene-truth");
  ASSERT_EQ(messages.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    guint64 frame = 99;
    ASSERT_TRUE(gst_structure_get_uint64(messages[i], "frame", &frame));
    EXPECT_EQ(frame, i);
    gchar *a = gst_structure_to_string(messages[i]);
    gchar *b = gst_structure_to_string(frames[i].meta);
    EXPECT_STREQ(a + std::strlen("laserscene-truth"), b + std::strlen(kSceneTruthMeta));
    g_free(a);
    g_free(b);
  }
}

TEST(LaserSceneSrc, ConveyorTruthCarriesTheMovingObjects) {
  TempDir dir;
  const std::string path = dir.file("scene.yaml");
  std::ofstream(path) << "%YAML:1.0\n---\nscene: conveyor\nspeed: 60\n"
                         "objects:\n  - { type: box, x_mm: 10, y_mm: -30, length_mm: 50, width_mm: 40, height_mm: 20 }\n";
  const auto frames =
      pull_frames("scene-file=" + path + " camera=right", "video/x-raw,width=640,height=480,framerate=10/1", 4);
  ASSERT_EQ(frames.size(), 4u);
  for (size_t i = 0; i < frames.size(); ++i) {
    const SceneParams p = scene_params_from_structure(frames[i].meta);
    EXPECT_EQ(p.kind, SceneKind::Conveyor);
    ASSERT_EQ(p.conveyor.objects.size(), 1u);
    EXPECT_DOUBLE_EQ(p.conveyor.objects[0].height_mm, 20);
    EXPECT_DOUBLE_EQ(p.speed_mm_s, 60);
    EXPECT_DOUBLE_EQ(p.conveyor.camera.yaw_deg, 180) << "camera=right";
    const Scene scene(p, 640, 480);
    const FrameTruth truth = scene.truth(i, i * 0.1);
    EXPECT_DOUBLE_EQ(truth.objects[0].y_mm, -30 + 60 * 0.1 * double(i)) << "objects move at speed";
    bool on_box = false;
    for (const StripeCurve &c : truth.curves)
      for (const StripePoint &sp : c.points) on_box = on_box || (sp.object == 0 && sp.height_mm == 20);
    EXPECT_EQ(on_box, i >= 1 && i <= 8) << "the line is on the box top while it passes, frame " << i;
  }
}

/* Properties: every numeric property has a range, and out-of-range values are refused. */
TEST(LaserSceneSrc, OutOfRangePropertiesAreRefused) {
  GstElement *e = gst_element_factory_make("laserscenesrc", nullptr);
  ASSERT_TRUE(e);
  guint n = 0;
  GParamSpec **specs = g_object_class_list_properties(G_OBJECT_GET_CLASS(e), &n);
  int checked = 0;
  for (guint i = 0; i < n; ++i) {
    GParamSpec *spec = specs[i];
    if (spec->owner_type != G_OBJECT_TYPE(e)) continue;
    GValue v = G_VALUE_INIT;
    g_value_init(&v, spec->value_type);
    if (G_IS_PARAM_SPEC_DOUBLE(spec)) {
      g_value_set_double(&v, G_PARAM_SPEC_DOUBLE(spec)->maximum * 2 + 1);
    } else if (G_IS_PARAM_SPEC_INT(spec)) {
      g_value_set_int(&v, G_PARAM_SPEC_INT(spec)->maximum + 1);
    } else if (G_IS_PARAM_SPEC_UINT(spec) && G_PARAM_SPEC_UINT(spec)->maximum < G_MAXUINT) {
      g_value_set_uint(&v, G_PARAM_SPEC_UINT(spec)->maximum + 1);
    } else {
      g_value_unset(&v);
      continue;
    }
    EXPECT_TRUE(g_param_value_validate(spec, &v)) << g_param_spec_get_name(spec) << " accepts out of range";
    g_value_unset(&v);
    ++checked;
  }
  g_free(specs);
  EXPECT_GT(checked, 40);
  /* g_object_set itself refuses (with a GLib warning, expected here) and keeps the value */
  static int refusals = 0;
  refusals = 0;
  const guint id = g_log_set_handler(
      "GLib-GObject", GLogLevelFlags(G_LOG_LEVEL_WARNING | G_LOG_FLAG_FATAL),
      [](const gchar *, GLogLevelFlags, const gchar *message, gpointer) {
        refusals += std::strstr(message, "out of range") != nullptr;
      },
      nullptr);
  /* G_DEBUG=fatal-warnings (CI's leaks run) makes warnings fatal: not these expected ones */
  g_test_log_set_fatal_handler(
      [](const gchar *domain, GLogLevelFlags, const gchar *message, gpointer) -> gboolean {
        return !(domain && std::strcmp(domain, "GLib-GObject") == 0 && std::strstr(message, "out of range"));
      },
      nullptr);
  g_object_set(e, "pipe-radius", 1.0, nullptr);
  g_object_set(e, "stripe-sigma", 100.0, nullptr);
  g_test_log_set_fatal_handler(nullptr, nullptr);
  g_log_remove_handler("GLib-GObject", id);
  EXPECT_EQ(refusals, 2) << "GLib refused both values";
  double radius = 0, sigma = 0;
  g_object_get(e, "pipe-radius", &radius, "stripe-sigma", &sigma, nullptr);
  EXPECT_DOUBLE_EQ(radius, 59);
  EXPECT_DOUBLE_EQ(sigma, 1.5);
  gst_object_unref(e);
}

void expect_error(const std::string &launch, const std::vector<std::string> &mentions) {
  const RunResult r = laser3d::test::run_pipeline(launch, 30);
  EXPECT_TRUE(r.error) << launch;
  EXPECT_FALSE(r.eos);
  for (const std::string &m : mentions)
    EXPECT_NE(r.error_text.find(m), std::string::npos) << "'" << m << "' not in: " << r.error_text;
}

TEST(LaserSceneSrc, BadFilesStopThePipelineNamingTheFileAndTheKey) {
  TempDir dir;
  const std::string missing = dir.file("absent.yaml");
  expect_error("laserscenesrc camera-file=" + missing + " ! fakesink", {missing});
  const std::string camera = dir.file("camera.yaml");
  std::ofstream(camera) << "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"
                           "distortion_coefficients: [0, 0, 0, 0, 0]\n";
  expect_error("laserscenesrc camera-file=" + camera + " ! fakesink", {camera, "camera_matrix"});
  const std::string sensor = dir.file("sensor.yaml");
  std::ofstream(sensor) << "%YAML:1.0\n---\ncone_half_angle_deg: 95\nbase_distance_tz_mm: 76.3\n";
  expect_error("laserscenesrc sensor-file=" + sensor + " ! fakesink", {sensor, "cone_half_angle_deg"});
  const std::string scene = dir.file("scene.yaml");
  std::ofstream(scene) << "%YAML:1.0\n---\nobjects:\n  - { type: box, hieght_mm: 3 }\n";
  expect_error("laserscenesrc scene-file=" + scene + " ! fakesink", {scene, "objects[0].hieght_mm"});
  const std::string syntax = dir.file("broken.yaml");
  std::ofstream(syntax) << "%YAML:1.0\n---\nobjects: [ { type: box,\n";
  expect_error("laserscenesrc scene-file=" + syntax + " ! fakesink", {syntax});
}

TEST(LaserSceneSrc, InconsistentScenesAndRefusedCapsAreClearErrors) {
  expect_error("laserscenesrc pipe-offset-x=80 ! fakesink", {"not inside the pipe"});
  expect_error("laserscenesrc camera-pose=1,2,3 scene=conveyor ! fakesink", {"camera-pose"});
  expect_error("laserscenesrc scene=plane plane-poses=abc ! fakesink", {"plane-poses"});
  /* caps that only turn out impossible at negotiation time (gst_parse would refuse the link) */
  const RunResult r = laser3d::test::run_pipeline(
      "laserscenesrc ! capsfilter name=filter ! fakesink", 30, [](GstElement *pipeline) {
        GstElement *filter = gst_bin_get_by_name(GST_BIN(pipeline), "filter");
        GstCaps *caps = gst_caps_from_string("video/x-raw,format=RGB");
        g_object_set(filter, "caps", caps, nullptr);
        gst_caps_unref(caps);
        gst_object_unref(filter);
      });
  ASSERT_TRUE(r.error);
  for (const char *m : {"laserscenesrc", "accepted", "GRAY8", "YUY2", "RGB"})
    EXPECT_NE(r.error_text.find(m), std::string::npos) << m << " not in: " << r.error_text;
}

TEST(LaserSceneSrc, PropertiesChangedWhilePlayingApplyToTheNextFrames) {
  laser3d::test::HarnessPtr h = gst_harness_new_parse("laserscenesrc");
  gst_harness_set_sink_caps_str(h, "video/x-raw,format=GRAY8,width=160,height=120,framerate=30/1");
  gst_harness_play(h);
  GstBuffer *first = gst_harness_pull(h);
  ASSERT_TRUE(first);
  double depth = -1;
  ASSERT_TRUE(gst_structure_get_double(find_structure_meta(first, kSceneTruthMeta), "dent-depth", &depth));
  EXPECT_EQ(depth, 0);
  gst_buffer_unref(first);
  g_object_set(laser3d::test::harness_element(h, "laserscenesrc"), "dent-depth", 4.0, nullptr);
  /* buffers already queued may predate the change; a later one must carry it */
  bool seen = false;
  for (int i = 0; i < 10 && !seen; ++i) {
    GstBuffer *b = gst_harness_pull(h);
    ASSERT_TRUE(b);
    ASSERT_TRUE(gst_structure_get_double(find_structure_meta(b, kSceneTruthMeta), "dent-depth", &depth));
    seen = depth == 4.0;
    gst_buffer_unref(b);
  }
  EXPECT_TRUE(seen);
  h.reset();
}

}  // namespace

/* Every row of the scene parameter table is a property with the row's range and default, and
 * its value reaches the scene: property -> truth structure -> scene file -> SceneParams. */
TEST(LaserSceneSrc, EveryTableRowRoundTripsPropertyStructureAndSceneFile) {
  using namespace laser3d;
  GstElement *e = gst_element_factory_make("laserscenesrc", nullptr);
  ASSERT_TRUE(e);
  std::string props = "scene=pipe";
  std::vector<double> values;
  for (const SceneParameter &row : scene_parameter_rows()) {
    GParamSpec *spec = g_object_class_find_property(G_OBJECT_GET_CLASS(e), row.key);
    ASSERT_TRUE(spec) << row.key << " is no property";
    EXPECT_STREQ(g_param_spec_get_blurb(spec), row.blurb);
    const double lo = row.has_automatic ? -1 : row.minimum;
    const double def = row.has_automatic ? -1 : row.fallback;
    if (G_IS_PARAM_SPEC_DOUBLE(spec)) {
      EXPECT_EQ(G_PARAM_SPEC_DOUBLE(spec)->minimum, lo) << row.key;
      EXPECT_EQ(G_PARAM_SPEC_DOUBLE(spec)->maximum, row.maximum) << row.key;
      EXPECT_EQ(G_PARAM_SPEC_DOUBLE(spec)->default_value, def) << row.key;
    } else if (G_IS_PARAM_SPEC_INT(spec)) {
      EXPECT_EQ(G_PARAM_SPEC_INT(spec)->minimum, lo) << row.key;
      EXPECT_EQ(G_PARAM_SPEC_INT(spec)->maximum, row.maximum) << row.key;
      EXPECT_EQ(G_PARAM_SPEC_INT(spec)->default_value, def) << row.key;
    } else {
      ASSERT_TRUE(G_IS_PARAM_SPEC_UINT(spec)) << row.key;
      EXPECT_EQ(G_PARAM_SPEC_UINT(spec)->minimum, lo) << row.key;
      EXPECT_EQ(G_PARAM_SPEC_UINT(spec)->maximum, row.maximum) << row.key;
      EXPECT_EQ(G_PARAM_SPEC_UINT(spec)->default_value, def) << row.key;
    }
    const double v = laser3d::test::scene_parameter_test_value(row);
    values.push_back(v);
    char text[48];
    std::snprintf(text, sizeof text, "%.17g", v);
    props += std::string(" ") + row.key + "=" + text;
  }
  gst_object_unref(e);
  const auto frames = pull_frames(props, "video/x-raw,width=160,height=120,framerate=10/1", 1);
  ASSERT_EQ(frames.size(), 1u);
  const SceneParams from_truth = scene_params_from_structure(frames[0].meta);
  TempDir dir;
  const std::string path = dir.file("scene.yaml");
  {
    std::ofstream yaml(path);
    yaml << "%YAML:1.0\n---\n";
    for (const SceneParameter &row : scene_parameter_rows()) {
      char text[48];
      std::snprintf(text, sizeof text, "%.17g", row.get(from_truth));
      yaml << row.key << ": " << text << "\n";
    }
  }
  SceneParams from_file = SceneParams::defaults(SceneKind::Conveyor);
  from_file.load_scene_file(path);
  size_t i = 0;
  for (const SceneParameter &row : scene_parameter_rows()) {
    EXPECT_EQ(row.get(from_truth), values[i]) << row.key << ": property -> structure";
    EXPECT_EQ(row.get(from_file), values[i]) << row.key << ": structure -> scene file";
    ++i;
  }
}
