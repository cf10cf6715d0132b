// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* Issue 15: a refused input is one error from the refusing element, naming what it got and what
 * it accepts, however many buffers come after (the refused caps stay sticky upstream and are
 * sent again with every buffer). Every error message on the bus is counted until EOS or the
 * pipeline stops; the upstream source's own "Internal data stream error" (GstBaseSrc, for any
 * fatal flow) is GStreamer's, not counted. */
#include <gtest/gtest.h>

#include <gst/gst.h>

#include <cstdio>
#include <string>
#include <vector>

#include "test_util.h"

namespace {

struct Case {
  const char *element;     /* the refusing element's factory (named "e" in the pipeline) */
  const char *downstream;  /* "e" and what follows */
  const char *caps;        /* what appsrc announces */
  const char *accepted;    /* a piece of the message naming what is accepted */
};

const char *kRgb = "video/x-raw,format=RGB,width=64,height=48,framerate=30/1";
const char *kColumns =
    "application/x-laser-profile,version=1,samples=64,geometry=columns,width=64,height=48,"
    "undistorted=false,framerate=30/1";
const char *kPolar =
    "application/x-laser-profile,version=1,samples=64,geometry=polar,width=64,height=32,"
    "undistorted=true,framerate=30/1,center-x=32.0,center-y=24.0,radius-start=0.0,"
    "radius-step=1.0,angle-start=0.0,angle-step=5.625,fx=100.0,fy=100.0,cx=32.0,cy=24.0";

struct Errors {
  std::vector<std::string> from_element, others;
};

Errors run(const Case &c, const std::string &dir) {
  std::string downstream = c.downstream;
  for (size_t at; (at = downstream.find("$DIR")) != std::string::npos;) downstream.replace(at, 4, dir);
  for (size_t at; (at = downstream.find("$ROOT")) != std::string::npos;)
    downstream.replace(at, 5, laser3d::test::source_root());
  const std::string description =
      std::string("appsrc name=src format=time caps=\"") + c.caps + "\" ! " + downstream;
  GError *error = nullptr;
  GstElement *pipeline = gst_parse_launch(description.c_str(), &error);
  EXPECT_TRUE(pipeline && !error) << description << ": " << (error ? error->message : "");
  Errors out;
  if (error) g_error_free(error);
  if (!pipeline) return out;
  gst_element_set_state(pipeline, GST_STATE_PLAYING);
  GstElement *src = gst_bin_get_by_name(GST_BIN(pipeline), "src");
  for (int i = 0; i < 5; ++i) {
    GstBuffer *b = gst_buffer_new_allocate(nullptr, 64 * 48 * 3, nullptr);
    GST_BUFFER_PTS(b) = i * GST_SECOND / 30;
    GstFlowReturn ret;
    g_signal_emit_by_name(src, "push-buffer", b, &ret);
    gst_buffer_unref(b);
  }
  GstFlowReturn ret;
  g_signal_emit_by_name(src, "end-of-stream", &ret);
  gst_object_unref(src);
  GstBus *bus = gst_element_get_bus(pipeline);
  /* until EOS, or 1 s without a message after the first error (nothing more is coming) */
  bool errored = false;
  while (GstMessage *m = gst_bus_timed_pop_filtered(
             bus, errored ? GST_SECOND : 10 * GST_SECOND,
             GstMessageType(GST_MESSAGE_ERROR | GST_MESSAGE_EOS))) {
    const bool eos = GST_MESSAGE_TYPE(m) == GST_MESSAGE_EOS;
    if (!eos) {
      GError *e = nullptr;
      gst_message_parse_error(m, &e, nullptr);
      (std::string(GST_OBJECT_NAME(GST_MESSAGE_SRC(m))) == "e" ? out.from_element : out.others)
          .push_back(e->message);
      g_error_free(e);
      errored = true;
    }
    gst_message_unref(m);
    if (eos) break;
  }
  gst_object_unref(bus);
  gst_element_set_state(pipeline, GST_STATE_NULL);
  gst_object_unref(pipeline);
  return out;
}

class CapsRefusal : public ::testing::TestWithParam<Case> {};

TEST_P(CapsRefusal, IsOneErrorNamingWhatIsAccepted) {
  const Case &c = GetParam();
  laser3d::test::TempDir dir;
  /* a laser plane (camera frame: 45 deg through the optical axis at 300 mm) */
  FILE *plane = std::fopen(dir.file("plane.yaml").c_str(), "w");
  ASSERT_TRUE(plane);
  std::fputs("%YAML:1.0\n---\nmodel: plane\nlaser_plane_normal: !!opencv-matrix\n   rows: 3\n"
             "   cols: 1\n   dt: d\n   data: [ 0., -0.70710678, 0.70710678 ]\n"
             "laser_plane_distance_mm: 212.13\ncamera_to_world_rotation: !!opencv-matrix\n"
             "   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0., 0., 0., 1., 0., 0., 0., 1. ]\n"
             "camera_to_world_translation_mm: !!opencv-matrix\n   rows: 3\n   cols: 1\n   dt: d\n"
             "   data: [ 0., 0., 0. ]\n", plane);
  std::fclose(plane);
  const Errors errors = run(c, dir.path());
  ASSERT_EQ(errors.from_element.size(), 1u) << [&] {
    std::string all;
    for (const auto &e : errors.from_element) all += "\n  " + e;
    for (const auto &e : errors.others) all += "\n  (other) " + e;
    return all;
  }();
  EXPECT_NE(errors.from_element[0].find(c.accepted), std::string::npos) << errors.from_element[0];
  EXPECT_EQ(errors.from_element[0].find('\n'), std::string::npos) << "one line";
  for (const auto &e : errors.others) EXPECT_EQ(e, "Internal data stream error.");
}

INSTANTIATE_TEST_SUITE_P(
    Elements, CapsRefusal,
    ::testing::Values(
        Case{"polarmap", "polarmap name=e ! fakesink", kRgb, "accepted"},
        Case{"laserpeak", "laserpeak name=e ! fakesink", kRgb, "GRAY8"},
        Case{"conetriangulate", "conetriangulate name=e ! fakesink", kColumns, "polar"},
        Case{"conetriangulate", "conetriangulate name=e ! fakesink", kRgb, "application/x-laser-profile"},
        Case{"linetriangulate",
             "linetriangulate name=e calibration-file=$DIR/plane.yaml "
             "camera-file=$ROOT/pipelines/calib/conveyor-camera-640x480.yaml ! fakesink", kPolar, "columns"},
        Case{"pointcloudsink", "pointcloudsink name=e location=$DIR/x.ply", kColumns,
             "application/x-point-cloud"},
        Case{"pointcloudsink", "pointcloudsink name=e location=$DIR/x.csv format=csv", kRgb,
             "application/x-point-cloud"},
        Case{"rtppolardepay", "rtppolardepay name=e ! fakesink",
             "application/x-rtp,media=application,clock-rate=90000,encoding-name=H264,payload=96",
             "X-LASER3D"},
        Case{"rtppolardepay", "rtppolardepay name=e ! fakesink", kRgb, "application/x-rtp"}),
    [](const ::testing::TestParamInfo<Case> &i) {
      return std::string(i.param.element) + "_" + std::to_string(i.index);
    });

}  // namespace
