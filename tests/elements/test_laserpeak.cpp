// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laserpeak element: caps (rows/columns/polar, refusals naming the accepted formats),
 * timestamps, positions against rendered ground truth, GRAY16, background subtraction
 * (reference via capture-background, alternate frames), gap filling, polar valid ranges with
 * wrap-around, buffer-size and background-file errors. */
#include <gst/check/gstharness.h>
#include <gst/video/video.h>
#include <gtest/gtest.h>

#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>
#include <laser3d/gst/meta.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "peak_detect.h"
#include "stripe_render.h"
#include "test_util.h"

using namespace laser3d;

namespace {

/* A GRAY8/GRAY16 frame whose line l (row for rows, column for columns) has one stripe at
 * centre(l) on `ambient(i)` (i = index along the line). */
template <class Pixel>
GstBuffer *render(int width, int height, bool rows, const std::function<double(int)> &centre,
                  double peak, double noise, uint32_t seed,
                  const std::function<double(int, int)> &ambient = nullptr) {
  const int lines = rows ? height : width, length = rows ? width : height;
  const double scale = sizeof(Pixel) == 2 ? 256.0 : 1.0;
  std::vector<Pixel> pixels(size_t(width) * size_t(height));
  std::mt19937 rng(seed);
  for (int l = 0; l < lines; ++l) {
    std::vector<double> line(static_cast<size_t>(length), 10.0);
    if (ambient)
      for (int i = 0; i < length; ++i) line[size_t(i)] = ambient(l, i);
    const double c = centre(l);
    if (std::isfinite(c)) laserpeak::synthetic::add_stripe(&line, c, 1.5, peak);
    Pixel *start = rows ? pixels.data() + size_t(l) * size_t(width) : pixels.data() + l;
    laserpeak::synthetic::quantise<Pixel>(line, noise, scale, &rng, start, rows ? 1 : width);
  }
  GstBuffer *b = gst_buffer_new_allocate(nullptr, pixels.size() * sizeof(Pixel), nullptr);
  gst_buffer_fill(b, 0, pixels.data(), pixels.size() * sizeof(Pixel));
  return b;
}

std::string video_caps(const char *format, int w, int h, const std::string &extra = "") {
  return std::string("video/x-raw,format=") + format + ",width=" + std::to_string(w) +
         ",height=" + std::to_string(h) + ",framerate=30/1" + extra;
}

std::vector<ProfileSample> samples_of(GstBuffer *b) {
  ProfileView v(b, GST_MAP_READ);
  EXPECT_TRUE(v.valid());
  return std::vector<ProfileSample>(v.begin(), v.end());
}

ProfileInfo src_profile(GstHarness *h) {
  CapsPtr caps(gst_pad_get_current_caps(h->sinkpad));
  EXPECT_TRUE(caps);
  std::string why;
  auto info = ProfileInfo::from_caps(caps.get(), &why);
  EXPECT_TRUE(info) << why;
  return info ? *info : ProfileInfo{};
}

/* Messages of a bus attached to the harnessed element. */
struct BusWatch {
  GstBus *bus;
  explicit BusWatch(GstHarness *h) : bus(gst_bus_new()) { gst_element_set_bus(h->element, bus); }
  /* Pending messages hold references to the element, which holds the bus: flush them so the
   * element (and with it this bus) is really freed after gst_harness_teardown(). */
  ~BusWatch() {
    gst_bus_set_flushing(bus, TRUE);
    gst_object_unref(bus);
  }
  std::string first_error() {
    while (GstMessage *m = gst_bus_pop(bus)) {
      if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR) {
        GError *e = nullptr;
        gchar *debug = nullptr;
        gst_message_parse_error(m, &e, &debug);
        std::string text = std::string(e->message) + " | " + (debug ? debug : "");
        g_error_free(e);
        g_free(debug);
        gst_message_unref(m);
        return text;
      }
      gst_message_unref(m);
    }
    return "";
  }
  int count(const char *structure_name) {
    int n = 0;
    while (GstMessage *m = gst_bus_pop(bus)) {
      const GstStructure *s = gst_message_get_structure(m);
      if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ELEMENT && s && gst_structure_has_name(s, structure_name)) ++n;
      gst_message_unref(m);
    }
    return n;
  }
};

double row_centre(int y) { return 100.0 + 0.3 * y + 0.137; }

TEST(LaserPeak, RowsGeometryPositionsAndTimestamps) {
  laser3d::test::HarnessPtr h = gst_harness_new_parse("laserpeak axis=rows method=gaussian");
  gst_harness_set_src_caps_str(h, video_caps("GRAY8", 320, 120).c_str());
  GstBuffer *in = render<uint8_t>(320, 120, true, row_centre, 200, 2, 1);
  GST_BUFFER_PTS(in) = 5 * GST_SECOND;
  GST_BUFFER_DTS(in) = 4 * GST_SECOND;
  GST_BUFFER_DURATION(in) = GST_SECOND / 30;
  GST_BUFFER_FLAG_SET(in, GST_BUFFER_FLAG_DISCONT);
  GstBuffer *out = gst_harness_push_and_pull(h, in);
  ASSERT_TRUE(out);
  EXPECT_EQ(GST_BUFFER_PTS(out), 5 * GST_SECOND);
  EXPECT_EQ(GST_BUFFER_DTS(out), 4 * GST_SECOND);
  EXPECT_EQ(GST_BUFFER_DURATION(out), GST_SECOND / 30);
  EXPECT_TRUE(GST_BUFFER_FLAG_IS_SET(out, GST_BUFFER_FLAG_DISCONT));
  const ProfileInfo info = src_profile(h);
  EXPECT_EQ(info.geometry, ProfileGeometry::Rows);
  EXPECT_EQ(info.samples, 120);
  EXPECT_EQ(info.image_width, 320);
  EXPECT_EQ(info.image_height, 120);
  EXPECT_EQ(info.fps_n, 30);
  const auto s = samples_of(out);
  ASSERT_EQ(s.size(), 120u);
  for (int y = 0; y < 120; ++y) {
    EXPECT_NEAR(s[size_t(y)].position, row_centre(y), 0.12) << y;
    EXPECT_NEAR(s[size_t(y)].strength, 190, 15);
    EXPECT_NEAR(s[size_t(y)].width, 2.3548 * std::sqrt(2.25 + 1.0 / 12), 0.3);
  }
  gst_buffer_unref(out);
  h.reset();
}

TEST(LaserPeak, ColumnsGeometryGray16) {
  laser3d::test::HarnessPtr h = gst_harness_new_parse("laserpeak");
  gst_harness_set_src_caps_str(h, video_caps("GRAY16_LE", 200, 90).c_str());
  auto centre = [](int x) { return 45.0 + 20.0 * std::sin(x / 30.0); };
  GstBuffer *out = gst_harness_push_and_pull(h, render<uint16_t>(200, 90, false, centre, 200, 3, 2));
  ASSERT_TRUE(out);
  const ProfileInfo info = src_profile(h);
  EXPECT_EQ(info.geometry, ProfileGeometry::Columns);
  EXPECT_EQ(info.samples, 200);
  const auto s = samples_of(out);
  double sum2 = 0;
  for (int x = 0; x < 200; ++x) sum2 += std::pow(s[size_t(x)].position - centre(x), 2);
  EXPECT_LT(std::sqrt(sum2 / 200), 0.05);
  EXPECT_NEAR(s[0].strength, 190 * 256, 15 * 256) << "strength in DN of the 16-bit input";
  gst_buffer_unref(out);
  h.reset();
}

/* ACCEPT_CAPS only answers (autoplugging asks elements it then does not use): no bus message
 * for any answer. Refused caps that really arrive (the CAPS event) fail and post one error
 * naming what was got and what is accepted. */
TEST(LaserPeak, AcceptCapsAnswersWithoutSideEffects) {
  laser3d::test::HarnessPtr h = laser3d::test::harness_new_element("laserpeak");
  BusWatch watch(h);
  GstPad *sink = gst_element_get_static_pad(h->element, "sink");
  ASSERT_NE(sink, nullptr);
  auto accepts = [sink](const char *format) {
    CapsPtr caps(gst_caps_from_string(video_caps(format, 64, 48).c_str()));
    return bool(gst_pad_query_accept_caps(sink, caps.get()));
  };
  EXPECT_TRUE(accepts("GRAY8"));
  EXPECT_TRUE(accepts("GRAY16_LE"));
  EXPECT_FALSE(accepts("RGB"));
  EXPECT_FALSE(accepts("I420"));
  GstMessage *message = gst_bus_pop(watch.bus);
  EXPECT_EQ(message, nullptr) << "the query posted " << GST_MESSAGE_TYPE_NAME(message);
  if (message) gst_message_unref(message);

  CapsPtr rgb(gst_caps_from_string(video_caps("RGB", 64, 48).c_str()));
  EXPECT_FALSE(gst_pad_send_event(sink, gst_event_new_caps(rgb.get())));
  const std::string error = watch.first_error();
  EXPECT_NE(error.find("GRAY8"), std::string::npos) << error;
  EXPECT_NE(error.find("GRAY16_LE"), std::string::npos) << error;
  EXPECT_NE(error.find("RGB"), std::string::npos) << "says what it got: " << error;
  /* a refused caps event leaves no caps behind: neither on the sink pad nor on the src pad */
  GstCaps *current = gst_pad_get_current_caps(sink);
  EXPECT_EQ(current, nullptr) << "sink kept " << (current ? gst_caps_to_string(current) : g_strdup(""));
  if (current) gst_caps_unref(current);
  GstPad *src = gst_element_get_static_pad(h->element, "src");
  ASSERT_NE(src, nullptr);
  current = gst_pad_get_current_caps(src);
  EXPECT_EQ(current, nullptr) << "src set " << (current ? gst_caps_to_string(current) : g_strdup(""));
  if (current) gst_caps_unref(current);
  gst_object_unref(src);
  gst_object_unref(sink);
  h.reset();
}

TEST(LaserPeak, PolarInputGivesPolarProfileAndWrapsGaps) {
  laser3d::test::HarnessPtr h = gst_harness_new_parse("laserpeak max-gap=10 method=gaussian");
  PolarImageInfo polar;
  polar.grid = {320.5, 240.25, 30.0, 0.5, 0.0, 3.0};
  polar.undistorted = true;
  polar.intrinsics = Intrinsics{375.5, 375.5, 319.5, 239.5};
  polar.rectify_phi_deg = 1.0;
  CapsPtr caps(gst_caps_from_string(video_caps("GRAY8", 120, 100).c_str())); /* 120 x 3 deg = 360 */
  set_polar_fields(gst_caps_get_structure(caps.get(), 0), polar);
  gst_harness_set_src_caps(h, gst_caps_ref(caps.get()));
  /* the stripe is missing in columns 116..119 and 0..1 (6 samples across the wrap) and in
   * columns 40..79 (40 samples) */
  auto centre = [](int a) {
    if (a >= 116 || a <= 1 || (a >= 40 && a < 80)) return std::nan("");
    return 50.0 + 10.0 * std::cos(a * 3.0 * M_PI / 180.0);
  };
  GstBuffer *in = render<uint8_t>(120, 100, false, centre, 180, 2, 3);
  /* valid rows 5..94; the area outside is 255 (polarmap outside-value) */
  std::vector<ColumnRange> ranges(120, ColumnRange{5, 94});
  {
    GstMapInfo map;
    gst_buffer_map(in, &map, GST_MAP_WRITE);
    for (int r : {0, 1, 2, 3, 4, 95, 96, 97, 98, 99})
      for (int a = 0; a < 120; ++a) map.data[r * 120 + a] = 255;
    gst_buffer_unmap(in, &map);
  }
  GBytes *bytes = make_column_ranges(ranges);
  attach_polar_valid_ranges(in, bytes);
  g_bytes_unref(bytes);
  GstBuffer *out = gst_harness_push_and_pull(h, in);
  ASSERT_TRUE(out);
  const ProfileInfo info = src_profile(h);
  EXPECT_EQ(info.geometry, ProfileGeometry::Polar);
  EXPECT_EQ(info.samples, 120);
  ASSERT_TRUE(info.polar);
  EXPECT_DOUBLE_EQ(info.polar->center_x, 320.5);
  EXPECT_DOUBLE_EQ(info.polar->radius_start, 30.0);
  EXPECT_DOUBLE_EQ(info.polar->angle_step_deg, 3.0);
  EXPECT_TRUE(info.undistorted);
  ASSERT_TRUE(info.intrinsics);
  EXPECT_DOUBLE_EQ(info.intrinsics->fx, 375.5);
  EXPECT_DOUBLE_EQ(info.rectify_phi_deg, 1.0);
  EXPECT_EQ(find_polar_valid_ranges(out), nullptr) << "image meta not copied to the profile";
  const auto s = samples_of(out);
  for (int a = 0; a < 120; ++a) {
    const double truth = 50.0 + 10.0 * std::cos(a * 3.0 * M_PI / 180.0);
    if (a >= 40 && a < 80) {
      EXPECT_TRUE(std::isnan(s[size_t(a)].position)) << a << ": 40-sample gap stays NaN";
    } else if (a >= 116 || a <= 1) {
      EXPECT_EQ(s[size_t(a)].flags, kFlagInterpolated) << a;
      EXPECT_NEAR(s[size_t(a)].position, truth, 0.3) << a << ": filled across 360 deg";
    } else {
      EXPECT_NEAR(s[size_t(a)].position, truth, 0.12) << a;
      EXPECT_EQ(s[size_t(a)].flags & (kFlagSaturated | kFlagInterpolated), 0u) << a;
    }
  }
  gst_buffer_unref(out);
  h.reset();
}

TEST(LaserPeak, PolarInputRefusesAxisRows) {
  laser3d::test::HarnessPtr h = gst_harness_new_parse("laserpeak axis=rows");
  BusWatch watch(h);
  PolarImageInfo polar;
  CapsPtr caps(gst_caps_from_string(video_caps("GRAY8", 72, 40).c_str()));
  set_polar_fields(gst_caps_get_structure(caps.get(), 0), polar);
  gst_harness_set_src_caps(h, gst_caps_ref(caps.get()));
  EXPECT_EQ(gst_harness_push(h, render<uint8_t>(72, 40, false, [](int) { return 20.0; }, 100, 0, 4)),
            GST_FLOW_NOT_NEGOTIATED);
  EXPECT_NE(watch.first_error().find("axis=columns"), std::string::npos);
  h.reset();
}

TEST(LaserPeak, SixSampleOcclusionFilledFortyLeftWithMaxGap10) {
  laser3d::test::HarnessPtr h = gst_harness_new_parse("laserpeak axis=rows max-gap=10");
  gst_harness_set_src_caps_str(h, video_caps("GRAY8", 256, 200).c_str());
  auto centre = [](int y) {
    if ((y >= 50 && y < 56) || (y >= 120 && y < 160)) return std::nan("");
    return 80.0 + 0.5 * y;
  };
  GstBuffer *out = gst_harness_push_and_pull(h, render<uint8_t>(256, 200, true, centre, 200, 1, 5));
  const auto s = samples_of(out);
  for (int y = 50; y < 56; ++y) {
    EXPECT_EQ(s[size_t(y)].flags, kFlagInterpolated) << y;
    EXPECT_NEAR(s[size_t(y)].position, 80.0 + 0.5 * y, 0.05) << y;
  }
  for (int y = 120; y < 160; ++y) EXPECT_TRUE(std::isnan(s[size_t(y)].position)) << y;
  EXPECT_EQ(s[49].flags, 0u);
  gst_buffer_unref(out);
  h.reset();
}

/* Ambient light rising along each row to near white: the plain threshold is defeated. */
double gradient(int, int x) { return 5.0 + 225.0 * x / 319.0; }

int hits(const std::vector<ProfileSample> &s) {
  int n = 0;
  for (size_t y = 0; y < s.size(); ++y)
    n += std::isfinite(s[y].position) && std::fabs(s[y].position - row_centre(int(y))) < 0.3;
  return n;
}

TEST(LaserPeak, BackgroundReferenceByCaptureSignalBeatsTheGradient) {
  laser3d::test::HarnessPtr h = gst_harness_new_parse("laserpeak axis=rows background=reference");
  BusWatch watch(h);
  gst_harness_set_src_caps_str(h, video_caps("GRAY8", 320, 60).c_str());
  auto none = [](int) { return std::nan(""); };
  /* plain detection first (background=none) */
  GstElement *e = laser3d::test::harness_element(h, "laserpeak");
  g_object_set(e, "background", 0, nullptr);
  GstBuffer *plain = gst_harness_push_and_pull(h, render<uint8_t>(320, 60, true, row_centre, 60, 1.5, 6, gradient));
  const auto plain_samples = samples_of(plain);
  EXPECT_LT(hits(plain_samples), 6) << "the plain threshold is defeated by the gradient";
  gst_buffer_unref(plain);
  /* capture a laser-off frame, then detect on the laser-on frame */
  g_object_set(e, "background", 1, nullptr);
  g_signal_emit_by_name(e, "capture-background");
  GstBuffer *off = gst_harness_push_and_pull(h, render<uint8_t>(320, 60, true, none, 0, 1.5, 7, gradient));
  for (const auto &s : samples_of(off)) EXPECT_TRUE(std::isnan(s.position)) << "off minus itself";
  gst_buffer_unref(off);
  EXPECT_EQ(watch.count("laserpeak-background"), 1);
  GstBuffer *on = gst_harness_push_and_pull(h, render<uint8_t>(320, 60, true, row_centre, 60, 1.5, 8, gradient));
  const auto s = samples_of(on);
  EXPECT_EQ(hits(s), 60);
  double worst = 0;
  for (int y = 0; y < 60; ++y) worst = std::max(worst, std::fabs(s[size_t(y)].position - row_centre(y)));
  EXPECT_LT(worst, 0.25);
  gst_buffer_unref(on);
  h.reset();
}

TEST(LaserPeak, AlternateFramesOneProfilePerLaserOnFrame) {
  laser3d::test::HarnessPtr h = gst_harness_new_parse("laserpeak axis=rows background=alternate");
  gst_harness_set_src_caps_str(h, video_caps("GRAY8", 320, 60).c_str());
  auto none = [](int) { return std::nan(""); };
  for (int k = 0; k < 6; ++k) {
    const bool laser = k % 2 == 1;
    GstBuffer *in = laser ? render<uint8_t>(320, 60, true, row_centre, 60, 1.5, 10 + k, gradient)
                          : render<uint8_t>(320, 60, true, none, 0, 1.5, 10 + k, gradient);
    GST_BUFFER_PTS(in) = k * GST_SECOND / 30;
    EXPECT_EQ(gst_harness_push(h, in), GST_FLOW_OK);
  }
  EXPECT_EQ(gst_harness_buffers_received(h), 3u) << "laser-off frames are not output";
  for (int k : {1, 3, 5}) {
    GstBuffer *out = gst_harness_pull(h);
    ASSERT_TRUE(out);
    EXPECT_EQ(GST_BUFFER_PTS(out), k * GST_SECOND / 30) << "the laser-on frame's timestamp";
    EXPECT_EQ(hits(samples_of(out)), 60);
    gst_buffer_unref(out);
  }
  h.reset();
}

/* The harness starts PLAYING; file properties are read at start, so restart with them set. */
void restart_with(GstHarness *h, const std::function<void(GstElement *)> &configure) {
  GstElement *e = laser3d::test::harness_element(h, "laserpeak");
  gst_element_set_state(h->element, GST_STATE_NULL);
  configure(e);
  gst_element_set_state(h->element, GST_STATE_PLAYING);
}

TEST(LaserPeak, BackgroundFileErrorsNameTheFile) {
  laser3d::test::TempDir dir;
  {
    laser3d::test::HarnessPtr h = gst_harness_new_parse("laserpeak");
    BusWatch watch(h);
    const std::string missing = dir.file("missing.png");
    restart_with(h, [&](GstElement *e) {
      g_object_set(e, "background-file", missing.c_str(), "background", 1, nullptr);
    });
    const std::string error = watch.first_error();
    EXPECT_NE(error.find(missing), std::string::npos) << error;
    h.reset();
  }
  {
    const std::string file = dir.file("small.png");
    ASSERT_TRUE(cv::imwrite(file, cv::Mat(10, 20, CV_8UC1, cv::Scalar(3))));
    laser3d::test::HarnessPtr h = gst_harness_new_parse("laserpeak axis=rows");
    BusWatch watch(h);
    restart_with(h, [&](GstElement *e) {
      g_object_set(e, "background-file", file.c_str(), "background", 1, nullptr);
    });
    gst_harness_set_src_caps_str(h, video_caps("GRAY8", 64, 48).c_str());
    gst_harness_push(h, render<uint8_t>(64, 48, true, [](int) { return 30.0; }, 100, 0, 9));
    const std::string error = watch.first_error();
    EXPECT_NE(error.find(file), std::string::npos) << error;
    EXPECT_NE(error.find("20x10"), std::string::npos) << error;
    h.reset();
  }
  {
    /* a matching file is the reference */
    const std::string file = dir.file("ambient.png");
    GstBuffer *dark = render<uint8_t>(320, 60, true, [](int) { return std::nan(""); }, 0, 0, 11, gradient);
    GstMapInfo map;
    gst_buffer_map(dark, &map, GST_MAP_READ);
    ASSERT_TRUE(cv::imwrite(file, cv::Mat(60, 320, CV_8UC1, map.data).clone()));
    gst_buffer_unmap(dark, &map);
    gst_buffer_unref(dark);
    laser3d::test::HarnessPtr h = gst_harness_new_parse("laserpeak axis=rows background=reference");
    restart_with(h, [&](GstElement *e) { g_object_set(e, "background-file", file.c_str(), nullptr); });
    gst_harness_set_src_caps_str(h, video_caps("GRAY8", 320, 60).c_str());
    GstBuffer *out = gst_harness_push_and_pull(h, render<uint8_t>(320, 60, true, row_centre, 60, 0, 12, gradient));
    EXPECT_EQ(hits(samples_of(out)), 60);
    gst_buffer_unref(out);
    h.reset();
  }
}

TEST(LaserPeak, ShortBufferIsAnErrorNotAnOverread) {
  laser3d::test::HarnessPtr h = gst_harness_new_parse("laserpeak");
  BusWatch watch(h);
  gst_harness_set_src_caps_str(h, video_caps("GRAY8", 64, 48).c_str());
  GstBuffer *in = gst_buffer_new_allocate(nullptr, 64 * 48 - 100, nullptr);
  gst_buffer_memset(in, 0, 0, 64 * 48 - 100);
  EXPECT_EQ(gst_harness_push(h, in), GST_FLOW_ERROR);
  EXPECT_NE(watch.first_error().find("smaller than"), std::string::npos);
  h.reset();
}

TEST(LaserPeak, PropertiesChangeWhilePlaying) {
  laser3d::test::HarnessPtr h = gst_harness_new_parse("laserpeak axis=rows");
  gst_harness_set_src_caps_str(h, video_caps("GRAY8", 128, 8).c_str());
  GstElement *e = laser3d::test::harness_element(h, "laserpeak");
  auto frame = [] { return render<uint8_t>(128, 8, true, [](int) { return 64.3; }, 150, 0, 13); };
  GstBuffer *a = gst_harness_push_and_pull(h, frame());
  guint threshold = 0;
  g_object_get(e, "last-threshold", &threshold, nullptr);
  EXPECT_EQ(threshold, 15u) << "automatic: median 10 + 5 x max(sigma, 1)";
  g_object_set(e, "threshold", 120.0, "method", 2 /* gaussian */, nullptr);
  GstBuffer *b = gst_harness_push_and_pull(h, frame());
  g_object_get(e, "last-threshold", &threshold, nullptr);
  EXPECT_EQ(threshold, 120u);
  EXPECT_NEAR(samples_of(a)[0].position, 64.3, 0.02);
  EXPECT_NEAR(samples_of(b)[0].position, 64.3, 0.02);
  g_object_set(e, "threshold", 250.0, nullptr); /* above the stripe: nothing */
  GstBuffer *c = gst_harness_push_and_pull(h, frame());
  EXPECT_TRUE(std::isnan(samples_of(c)[0].position));
  for (GstBuffer *x : {a, b, c}) gst_buffer_unref(x);
  h.reset();
}

}  // namespace
