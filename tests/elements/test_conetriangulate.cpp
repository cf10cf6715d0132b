// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* conetriangulate: the element around the cone kernel and the pipe fit.
 *  - GstHarness with analytic polar profiles: points on the cone/pipe, timestamps and flags
 *    unchanged, the pipe-fit message and meta (same fields), model selection, fit window,
 *    outlier flags, distorted input through camera-file, and every refusal (caps, files,
 *    sizes, property ranges) with its one-line message.
 *  - laserscenesrc ! polarmap ! laserpeak ! conetriangulate against the scene's ground truth
 *    (its laserscene-truth messages): diameter within 0.1 mm and RMS point-to-wall <= 0.2 mm on
 *    pipes of 57-119 mm with the sensor offset and tilted, a 2 mm dent at its angle and depth
 *    (+-0.3 mm), a misaligned cone (exact vs aligned model), the occluded sector, ovality.
 *  - the polar band from the sensor (polarmap sensor-file): pipes of 57-150 mm through pinhole
 *    and fisheye cameras with the centre spot on and only camera-file and sensor-file given;
 *    a ring beyond the band (warning, no point) and one cut by its edge (NaN, never off the
 *    wall); a frame whose points are no pipe is an invalid fit with its reason. */
#include <laser3d/calibration/model_files.h>
#include <laser3d/core/numeric.h>
#include <laser3d/geometry/cone_model.h>
#include <laser3d/geometry/pipe_fit.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>
#include <laser3d/gst/meta.h>
#include <laser3d/gst/pipe_fit_structure.h>
#include <laser3d/gst/scene_structure.h>
#include <laser3d/simulation/scene.h>

#include <gst/check/gstharness.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <mutex>

#include "test_util.h"

using namespace laser3d;
using laser3d::test::TempDir;

namespace {

const Intrinsics kK{375.5, 375.5, 321.8, 241.3};

ProfileInfo polar_info(int samples = 720, bool intrinsics = true) {
  ProfileInfo info;
  info.samples = samples;
  info.geometry = ProfileGeometry::Polar;
  info.image_width = samples;
  info.image_height = 256;
  info.fps_n = 30;
  info.fps_d = 1;
  PolarGrid g;
  g.center_x = kK.cx;
  g.center_y = kK.cy;
  g.radius_start = 100;
  g.radius_step = 0.5;
  g.angle_start_deg = 0;
  g.angle_step_deg = 360.0 / samples;
  info.polar = g;
  info.undistorted = true;
  if (intrinsics) info.intrinsics = kK;
  return info;
}

/* The profile of a pipe of radius R around a sensor on its axis (aligned cone): the ring
 * images at r_c = f R / (R / tan(alpha) - t_z) (002 eq. 9). */
GstBuffer *ring_profile(const ProfileInfo &info, double radius_mm, GstClockTime pts) {
  const ConeSensor s = ConeSensor::pirate_aligned();
  const double r_c = kK.fx * radius_mm / (radius_mm / s.tan_alpha() - s.tz_mm);
  GstBuffer *b = new_profile_buffer(info.samples);
  {
    ProfileView v(b, GST_MAP_WRITE);
    for (int j = 0; j < info.samples; ++j)
      v[size_t(j)] = ProfileSample{float((r_c - info.polar->radius_start) / info.polar->radius_step),
                                   float(100 + j % 5), 2.5f, (j % 11 == 0 ? uint32_t(kFlagInterpolated) : 0u)};
  }
  GST_BUFFER_PTS(b) = pts;
  GST_BUFFER_DTS(b) = pts;
  GST_BUFFER_DURATION(b) = GST_SECOND / 30;
  GST_BUFFER_OFFSET(b) = pts / (GST_SECOND / 30);
  GST_BUFFER_OFFSET_END(b) = GST_BUFFER_OFFSET(b) + 1;
  return b;
}

/* A harness around conetriangulate with its own bus, so posted messages can be read. */
struct Harness {
  test::HarnessPtr h = nullptr;
  GstBus *bus = nullptr;
  explicit Harness(const std::string &props, const ProfileInfo *caps = nullptr) {
    h = test::harness_new_element("conetriangulate " + props);
    bus = gst_bus_new();
    gst_element_set_bus(element(), bus);
    if (caps) gst_harness_set_src_caps(h, caps->to_caps());
  }
  ~Harness() {
    /* a flushing bus drops the state-changed messages of the teardown, which would keep the
     * element (their source) alive in a cycle with the bus it holds */
    gst_bus_set_flushing(bus, TRUE);
    h.reset();
    gst_object_unref(bus);
  }
  GstElement *element() { return test::harness_element(h, "conetriangulate"); }
  std::vector<MessagePtr> messages(GstMessageType type) {
    std::vector<MessagePtr> out;
    while (GstMessage *m = gst_bus_pop_filtered(bus, type)) out.emplace_back(m);
    return out;
  }
  std::string error_text() {
    std::string text;
    for (auto &m : messages(GST_MESSAGE_ERROR)) {
      GError *err = nullptr;
      gchar *debug = nullptr;
      gst_message_parse_error(m.get(), &err, &debug);
      text += std::string(err ? err->message : "") + " | " + (debug ? debug : "") + "\n";
      g_clear_error(&err);
      g_free(debug);
    }
    return text;
  }
};

void write_text(const std::string &path, const std::string &text) {
  FILE *f = std::fopen(path.c_str(), "w");
  ASSERT_TRUE(f);
  std::fputs(text.c_str(), f);
  std::fclose(f);
}

TEST(ConeTriangulate, PointsTimestampsMessageAndMeta) {
  const ProfileInfo info = polar_info();
  Harness t("", &info);
  const GstClockTime pts = 2 * GST_SECOND;
  GstBuffer *in = ring_profile(info, 59.0, pts);
  GST_BUFFER_FLAG_SET(in, GST_BUFFER_FLAG_DISCONT);
  GstBuffer *out = gst_harness_push_and_pull(t.h, in);
  ASSERT_TRUE(out);
  EXPECT_EQ(GST_BUFFER_PTS(out), pts);
  EXPECT_EQ(GST_BUFFER_DTS(out), pts);
  EXPECT_EQ(GST_BUFFER_DURATION(out), GST_SECOND / 30);
  EXPECT_EQ(GST_BUFFER_OFFSET(out), 60u);
  EXPECT_TRUE(GST_BUFFER_FLAG_IS_SET(out, GST_BUFFER_FLAG_DISCONT));
  /* output caps */
  CapsPtr caps(gst_pad_get_current_caps(t.h->sinkpad));
  const auto cloud = CloudInfo::from_caps(caps.get());
  ASSERT_TRUE(cloud);
  EXPECT_TRUE(cloud->organized);
  EXPECT_EQ(cloud->points, 720);
  EXPECT_EQ(cloud->frame, CloudFrame::Camera);
  EXPECT_EQ(cloud->fps_n, 30);
  {
    CloudView v(out, GST_MAP_READ);
    ASSERT_EQ(v.size(), 720u);
    const double depth = 59.0 / std::tan(17.4 * kDeg) - 76.3;
    for (size_t j = 0; j < 720; ++j) {
      EXPECT_NEAR(std::hypot(v[j].x, v[j].y), 59.0, 1e-3);
      EXPECT_NEAR(v[j].z, depth, 1e-3);
      EXPECT_NEAR(std::atan2(v[j].y, v[j].x), std::remainder(j * 0.5 * kDeg, 2 * M_PI), 1e-5);
      EXPECT_EQ(v[j].strength, float(100 + j % 5));
      EXPECT_EQ(v[j].flags, (j % 11 == 0 ? uint32_t(kFlagInterpolated) : 0u));
    }
  }
  const GstStructure *meta = find_structure_meta(out, kPipeFitMeta);
  ASSERT_TRUE(meta);
  const auto fit = pipe_fit_from_structure(meta);
  ASSERT_TRUE(fit && fit->valid);
  EXPECT_NEAR(fit->diameter_mm(), 118.0, 1e-3);
  auto messages = t.messages(GST_MESSAGE_ELEMENT);
  ASSERT_EQ(messages.size(), 1u);
  const GstStructure *m = gst_message_get_structure(messages[0].get());
  EXPECT_TRUE(gst_structure_has_name(m, "pipe-fit"));
  EXPECT_EQ(GST_MESSAGE_SRC(messages[0].get()), GST_OBJECT(t.element()));
  guint64 ts = 0, duration = 0, running = 0;
  ASSERT_TRUE(gst_structure_get_uint64(m, pipe_fit_field::kTimestamp, &ts));
  ASSERT_TRUE(gst_structure_get_uint64(m, pipe_fit_field::kDuration, &duration));
  ASSERT_TRUE(gst_structure_get_uint64(m, pipe_fit_field::kRunningTime, &running));
  EXPECT_EQ(ts, pts);
  EXPECT_EQ(duration, GST_SECOND / 30);
  EXPECT_EQ(running, pts) << "harness segment starts at 0";
  /* message and meta carry the same fields */
  gchar *a = gst_structure_to_string(m);
  GstStructure *renamed = gst_structure_copy(meta);
  gst_structure_set_name(renamed, "pipe-fit");
  gchar *b = gst_structure_to_string(renamed);
  EXPECT_STREQ(a, b);
  g_free(a);
  g_free(b);
  gst_structure_free(renamed);
  gst_buffer_unref(out);
}

TEST(ConeTriangulate, RefusesNonPolarProfilesNamingWhatIsAccepted) {
  ProfileInfo rows = polar_info();
  rows.geometry = ProfileGeometry::Rows;
  rows.polar.reset();
  {
    /* accept-caps answers exactly what set_caps takes, and posts nothing */
    Harness q("");
    GstPad *sink = gst_element_get_static_pad(q.element(), "sink");
    CapsPtr polar(polar_info().to_caps()), plain(rows.to_caps());
    EXPECT_TRUE(gst_pad_query_accept_caps(sink, polar.get()));
    EXPECT_FALSE(gst_pad_query_accept_caps(sink, plain.get()));
    EXPECT_TRUE(q.messages(GST_MESSAGE_ERROR).empty());
    gst_object_unref(sink);
  }
  Harness t("", &rows);
  EXPECT_NE(gst_harness_push(t.h, new_profile_buffer(720)), GST_FLOW_OK);
  const std::string text = t.error_text();
  EXPECT_NE(text.find("needs polar profiles"), std::string::npos) << text;
  EXPECT_NE(text.find("accepted: application/x-laser-profile"), std::string::npos) << text;
  EXPECT_NE(text.find("geometry=(string)polar"), std::string::npos) << text;
}

TEST(ConeTriangulate, NeedsIntrinsicsOrACameraFile) {
  const ProfileInfo info = polar_info(720, false);
  {
    Harness t("", &info);
    EXPECT_NE(gst_harness_push(t.h, ring_profile(info, 59, 0)), GST_FLOW_OK);
    const std::string text = t.error_text();
    EXPECT_NE(text.find("no camera intrinsics"), std::string::npos) << text;
  }
  {
    /* with a camera file at another resolution, scaled with image-width/height */
    TempDir dir;
    CameraModel camera = CameraModel::ideal(1280, 960, 751.0, 2 * kK.cx + 0.5, 2 * kK.cy + 0.5);
    save_model_file(camera, dir.file("camera.yaml"));
    Harness t("camera-file=" + dir.file("camera.yaml") + " image-width=640 image-height=480", &info);
    GstBuffer *out = gst_harness_push_and_pull(t.h, ring_profile(info, 59, 0));
    ASSERT_TRUE(out);
    {
      CloudView v(out, GST_MAP_READ);
      EXPECT_NEAR(std::hypot(v[100].x, v[100].y), 59.0, 1e-3);
    }
    gst_buffer_unref(out);
  }
}

TEST(ConeTriangulate, BufferSizeDisagreeingWithTheCapsIsAnError) {
  const ProfileInfo info = polar_info();
  Harness t("", &info);
  GstBuffer *short_buffer = gst_buffer_new_allocate(nullptr, 719 * sizeof(ProfileSample), nullptr);
  EXPECT_EQ(gst_harness_push(t.h, short_buffer), GST_FLOW_ERROR);
  const std::string text = t.error_text();
  EXPECT_NE(text.find("caps say 720 samples"), std::string::npos) << text;
  /* not a whole number of records: refused by transform_size */
  EXPECT_NE(gst_harness_push(t.h, gst_buffer_new_allocate(nullptr, 7, nullptr)), GST_FLOW_OK);
}

/* Starts a conetriangulate with `sensor_file`; expects the state change to fail with one error
 * of `code` whose message contains `message_part` and whose debug text contains `debug_part`. */
void expect_start_error(const std::string &sensor_file, GstResourceError code, const std::string &message_part,
                        const std::string &debug_part) {
  GstElement *e = gst_element_factory_make("conetriangulate", nullptr);
  g_object_set(e, "sensor-file", sensor_file.c_str(), nullptr);
  GstBus *bus = gst_bus_new();
  gst_element_set_bus(e, bus);
  EXPECT_EQ(gst_element_set_state(e, GST_STATE_PAUSED), GST_STATE_CHANGE_FAILURE);
  GstMessage *m = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR);
  EXPECT_TRUE(m);
  if (m) {
    GError *err = nullptr;
    gchar *debug = nullptr;
    gst_message_parse_error(m, &err, &debug);
    EXPECT_TRUE(g_error_matches(err, GST_RESOURCE_ERROR, code)) << err->message;
    EXPECT_NE(std::string(err->message).find(message_part), std::string::npos) << err->message;
    EXPECT_NE(std::string(debug ? debug : "").find(debug_part), std::string::npos) << debug;
    g_error_free(err);
    g_free(debug);
    gst_message_unref(m);
  }
  gst_bus_set_flushing(bus, TRUE);
  gst_element_set_state(e, GST_STATE_NULL);
  gst_element_set_bus(e, nullptr);
  gst_object_unref(bus);
  gst_object_unref(e);
}

TEST(ConeTriangulate, MissingOrMalformedSensorFileStopsWithTheFileAndKey) {
  TempDir dir;
  expect_start_error("/nonexistent/sensor.yaml", GST_RESOURCE_ERROR_NOT_FOUND, "/nonexistent/sensor.yaml",
                     "/nonexistent/sensor.yaml");
  write_text(dir.file("bad.yaml"), "%YAML:1.0\n---\ncone_half_angle_deg: 17.4\nbase_distance_tz_mm: -5\n");
  expect_start_error(dir.file("bad.yaml"), GST_RESOURCE_ERROR_SETTINGS, "base_distance_tz_mm", "bad.yaml");
  write_text(dir.file("noangle.yaml"), "%YAML:1.0\n---\nbase_distance_tz_mm: 76.3\n");
  expect_start_error(dir.file("noangle.yaml"), GST_RESOURCE_ERROR_SETTINGS, "cone_half_angle_deg", "noangle.yaml");
}

TEST(ConeTriangulate, PropertyRangesAreRefused) {
  GstElement *e = gst_element_factory_make("conetriangulate", nullptr);
  auto refused = [&](const char *name, double value) {
    GParamSpec *spec = g_object_class_find_property(G_OBJECT_GET_CLASS(e), name);
    EXPECT_TRUE(spec) << name;
    GValue v = G_VALUE_INIT;
    g_value_init(&v, spec->value_type);
    GValue d = G_VALUE_INIT;
    g_value_init(&d, G_TYPE_DOUBLE);
    g_value_set_double(&d, value);
    if (spec->value_type == G_TYPE_UINT) g_value_set_uint(&v, guint(std::max(0.0, value)));
    else if (spec->value_type == G_TYPE_INT) g_value_set_int(&v, int(value));
    else g_value_transform(&d, &v);
    const bool changed = g_param_value_validate(spec, &v); /* TRUE: out of range, clamped */
    g_value_unset(&v);
    g_value_unset(&d);
    return changed;
  };
  EXPECT_TRUE(refused("fit-window", 0));
  EXPECT_TRUE(refused("fit-window", 1000));
  EXPECT_TRUE(refused("tilt-sigma", 60));
  EXPECT_TRUE(refused("speed", 1e6));
  EXPECT_TRUE(refused("outlier-threshold", 0.5));
  EXPECT_TRUE(refused("image-width", -1));
  EXPECT_FALSE(refused("fit-window", 8));
  EXPECT_FALSE(refused("tilt-sigma", 2));
  gst_object_unref(e);
}

/* Cloud points of a misaligned cone for one profile, with model = aligned / exact / auto. */
std::vector<CloudPoint> triangulate_with(const std::string &sensor_file, const char *model, const ProfileInfo &info,
                                         GstBuffer *profile) {
  Harness t(std::string("fit=false model=") + model + " sensor-file=" + sensor_file, &info);
  GstBuffer *out = gst_harness_push_and_pull(t.h, gst_buffer_ref(profile));
  std::vector<CloudPoint> points;
  if (!out) return points;
  {
    CloudView v(out, GST_MAP_READ);
    points.assign(v.begin(), v.end());
  }
  EXPECT_FALSE(find_structure_meta(out, kPipeFitMeta)) << "fit=false attaches no fit";
  gst_buffer_unref(out);
  return points;
}

TEST(ConeTriangulate, ModelPropertyExactVsAligned) {
  TempDir dir;
  const ConeSensor sensor = ConeSensor::pirate_prototype();
  save_model_file(sensor, dir.file("sensor.yaml"));
  const ProfileInfo info = polar_info();
  GstBuffer *profile = ring_profile(info, 59.0, 0);
  const auto exact = triangulate_with(dir.file("sensor.yaml"), "exact", info, profile);
  const auto aligned = triangulate_with(dir.file("sensor.yaml"), "aligned", info, profile);
  const auto automatic = triangulate_with(dir.file("sensor.yaml"), "auto", info, profile);
  ASSERT_EQ(exact.size(), 720u);
  ASSERT_EQ(aligned.size(), 720u);
  double aligned_error = 0;
  for (size_t j = 0; j < 720; ++j) {
    const Eigen::Vector3d e(exact[j].x, exact[j].y, exact[j].z), a(aligned[j].x, aligned[j].y, aligned[j].z);
    EXPECT_NEAR(sensor.cone_residual(e), 0, 1e-4) << "exact points lie on the cone (eq. 5)";
    aligned_error = std::max(aligned_error, std::abs(sensor.cone_residual(a)));
    EXPECT_EQ(automatic[j].x, exact[j].x) << "auto = exact when t_x, t_y != 0";
  }
  EXPECT_GT(aligned_error, 0.3) << "eq. 10 ignores t_x = 1.4, t_y = 0.8 mm";
  gst_buffer_unref(profile);
}

TEST(ConeTriangulate, FitWindowPoolsRingsAndResetsOnDiscont) {
  const ProfileInfo info = polar_info();
  Harness t("fit-window=3", &info);
  std::vector<int> rings;
  for (int k = 0; k < 6; ++k) {
    GstBuffer *in = ring_profile(info, 59.0, k * GST_SECOND / 30);
    if (k == 4) GST_BUFFER_FLAG_SET(in, GST_BUFFER_FLAG_DISCONT);
    GstBuffer *out = gst_harness_push_and_pull(t.h, in);
    ASSERT_TRUE(out);
    gst_buffer_unref(out);
    auto m = t.messages(GST_MESSAGE_ELEMENT);
    ASSERT_EQ(m.size(), 1u);
    int n = 0;
    gst_structure_get_int(gst_message_get_structure(m[0].get()), pipe_fit_field::kRings, &n);
    int points = 0;
    gst_structure_get_int(gst_message_get_structure(m[0].get()), pipe_fit_field::kPoints, &points);
    EXPECT_EQ(points, 720 * n);
    rings.push_back(n);
  }
  EXPECT_EQ(rings, (std::vector<int>{1, 2, 3, 3, 1, 2}));
  /* post-messages=false: only the meta */
  g_object_set(t.element(), "post-messages", FALSE, nullptr);
  GstBuffer *out = gst_harness_push_and_pull(t.h, ring_profile(info, 59.0, GST_SECOND));
  EXPECT_TRUE(find_structure_meta(out, kPipeFitMeta));
  EXPECT_TRUE(t.messages(GST_MESSAGE_ELEMENT).empty());
  gst_buffer_unref(out);
}

TEST(ConeTriangulate, SpeedMovesOlderRingsBackAlongTheOpticalAxis) {
  /* the same ring twice, 1 s apart: at speed 10 mm/s the older one is moved 10 mm back (the
   * sensor travelled forward), so the pooled points' median depth sits 5 mm before the ring */
  const ProfileInfo info = polar_info();
  const double depth = 59.0 / std::tan(17.4 * kDeg) - 76.3;
  for (double speed : {0.0, 10.0}) {
    char props[64];
    std::snprintf(props, sizeof props, "fit-window=2 speed=%g", speed);
    Harness t(props, &info);
    for (int k = 0; k < 2; ++k) gst_buffer_unref(gst_harness_push_and_pull(t.h, ring_profile(info, 59.0, k * GST_SECOND)));
    auto m = t.messages(GST_MESSAGE_ELEMENT);
    ASSERT_EQ(m.size(), 2u);
    const auto fit = pipe_fit_from_structure(gst_message_get_structure(m[1].get()));
    ASSERT_TRUE(fit && fit->valid);
    EXPECT_EQ(fit->rings, 2);
    EXPECT_EQ(fit->points, 1440);
    EXPECT_NEAR(fit->diameter_mm(), 118.0, 1e-3) << "both rings lie on the same wall";
    EXPECT_NEAR(fit->ring_depth_mm, depth - speed / 2, 0.01) << "speed " << speed;
    EXPECT_LT(fit->tilt_deg, 0.01);
  }
}

TEST(ConeTriangulate, RejectedPointsCarryTheOutlierFlag) {
  const ProfileInfo info = polar_info();
  for (bool mark : {true, false}) {
    Harness t(std::string("mark-outliers=") + (mark ? "true" : "false"), &info);
    GstBuffer *in = ring_profile(info, 59.0, 0);
    {
      ProfileView v(in, GST_MAP_WRITE);
      for (size_t j = 300; j < 320; ++j) v[j].position += 12.0f; /* stray detections 6 px out */
    }
    GstBuffer *out = gst_harness_push_and_pull(t.h, in);
    ASSERT_TRUE(out);
    {
      CloudView v(out, GST_MAP_READ);
      for (size_t j = 0; j < 720; ++j) {
        const bool flagged = v[j].flags & kFlagOutlier;
        EXPECT_EQ(flagged, mark && j >= 300 && j < 320) << j;
      }
    }
    const auto fit = pipe_fit_from_structure(find_structure_meta(out, kPipeFitMeta));
    ASSERT_TRUE(fit);
    ASSERT_EQ(fit->outlier_sectors.size(), 1u);
    EXPECT_NEAR(fit->outlier_sectors[0].start_deg, 150.0, 1e-9);
    EXPECT_NEAR(fit->outlier_sectors[0].end_deg, 159.5, 1e-9);
    EXPECT_NEAR(fit->diameter_mm(), 118.0, 1e-3);
    gst_buffer_unref(out);
  }
}

TEST(ConeTriangulate, PointsThatAreNoPipeGiveAnInvalidFitWithItsReason) {
  /* detections scattered over the polar band (what a band without the ring gives: stray light,
   * the centre spot's glow): many finite points, no wall; the fit must say so, not a diameter */
  const ProfileInfo info = polar_info();
  Harness t("", &info);
  GstBuffer *in = ring_profile(info, 59.0, 0);
  {
    ProfileView v(in, GST_MAP_WRITE);
    uint32_t state = 12345;
    for (size_t j = 0; j < 720; ++j) {
      state = state * 1664525u + 1013904223u; /* LCG: positions spread over rows 0-255 */
      v[j].position = float((state >> 8) % 256);
    }
  }
  GstBuffer *out = gst_harness_push_and_pull(t.h, in);
  ASSERT_TRUE(out);
  const auto fit = pipe_fit_from_structure(find_structure_meta(out, kPipeFitMeta));
  ASSERT_TRUE(fit);
  EXPECT_FALSE(fit->valid);
  EXPECT_GT(fit->points, 600);
  EXPECT_NE(fit->reason.find("do not fit a pipe"), std::string::npos) << fit->reason;
  gst_buffer_unref(out);
}

TEST(ConeTriangulate, DistortedInputIsUndistortedWithTheCameraFile) {
  /* polarmap without a camera file unwraps the raw image: the positions are pixels of the
   * distorted image and conetriangulate undistorts them with camera-file */
  TempDir dir;
  const CameraModel camera = pirate_camera();
  save_model_file(camera, dir.file("camera.yaml"));
  ProfileInfo info = polar_info(720, false);
  info.undistorted = false;
  info.polar->center_x = camera.cx;
  info.polar->center_y = camera.cy;
  const ConeSensor s = ConeSensor::pirate_aligned();
  const double depth = 59.0 / s.tan_alpha() - s.tz_mm;
  GstBuffer *in = new_profile_buffer(720);
  {
    ProfileView v(in, GST_MAP_WRITE);
    for (int j = 0; j < 720; ++j) {
      const double a = j * 0.5 * kDeg;
      const auto px = camera.project(Eigen::Vector3d(59.0 * std::cos(a), 59.0 * std::sin(a), depth));
      ASSERT_TRUE(px);
      /* the ring point's distorted pixel lies (nearly) on column j: its radius along it */
      const double r = (*px - Eigen::Vector2d(camera.cx, camera.cy)).norm();
      v[size_t(j)] = ProfileSample{float((r - info.polar->radius_start) / info.polar->radius_step), 50, 2, 0};
    }
  }
  Harness t("camera-file=" + dir.file("camera.yaml"), &info);
  GstBuffer *out = gst_harness_push_and_pull(t.h, in);
  ASSERT_TRUE(out);
  {
    CloudView v(out, GST_MAP_READ);
    for (size_t j = 0; j < 720; j += 7) {
      EXPECT_NEAR(std::hypot(v[j].x, v[j].y), 59.0, 0.02) << j;
      EXPECT_NEAR(v[j].z, depth, 0.05) << j;
    }
  }
  gst_buffer_unref(out);
  /* without the camera file it is refused */
  Harness u("", &info);
  EXPECT_NE(gst_harness_push(u.h, new_profile_buffer(720)), GST_FLOW_OK);
  EXPECT_NE(u.error_text().find("distorted image"), std::string::npos);
}

/* ---- laserscenesrc ground truth ---------------------------------------------------------------- */

struct SceneRun {
  test::RunResult result;
  std::vector<PipeFit> fits;                  /* from the messages, in order */
  std::vector<std::vector<CloudPoint>> clouds; /* from the buffers, in order */
  std::vector<GstClockTime> cloud_pts;
  std::vector<SceneParams> truth;             /* from laserscene-truth, in order */
  std::vector<double> truth_time;
};

void collect_cloud(GstElement *, GstBuffer *buffer, GstPad *, gpointer data) {
  auto *run = static_cast<SceneRun *>(data);
  CloudView v(buffer, GST_MAP_READ);
  run->clouds.emplace_back(v.begin(), v.end());
  run->cloud_pts.push_back(GST_BUFFER_PTS(buffer));
}

SceneRun run_scene(const std::string &scene_props, const std::string &triangulate_props, int frames = 3,
                   const std::string &polarmap_props = "") {
  SceneRun run;
  const std::string calib = test::source_root() + "/pipelines/calib/";
  const std::string line = "laserscenesrc scene=pipe num-buffers=" + std::to_string(frames) + " " + scene_props +
                           " ! polarmap camera-file=" + calib + "pirate-camera-640x480.yaml " + polarmap_props +
                           " ! laserpeak ! conetriangulate " + triangulate_props +
                           " ! fakesink name=sink signal-handoffs=true";
  run.result = test::run_pipeline(line, 120, [&](GstElement *pipeline) {
    GstElement *sink = gst_bin_get_by_name(GST_BIN(pipeline), "sink");
    g_signal_connect(sink, "handoff", G_CALLBACK(collect_cloud), &run);
    gst_object_unref(sink);
  });
  for (const GstStructure *s : run.result.structures("pipe-fit")) {
    const auto f = pipe_fit_from_structure(s);
    EXPECT_TRUE(f);
    if (f) run.fits.push_back(*f);
  }
  for (const GstStructure *s : run.result.structures("laserscene-truth")) {
    run.truth.push_back(scene_params_from_structure(s));
    double t = 0;
    gst_structure_get_double(s, "time", &t);
    run.truth_time.push_back(t);
  }
  return run;
}

/* RMS over a frame's points of (distance from the true pipe axis - true wall radius there). */
double rms_point_to_wall(const SceneParams &params, double time_s, const std::vector<CloudPoint> &cloud,
                         int *count, double *max_error = nullptr) {
  const Scene scene(params, 640, 480);
  const Eigen::Isometry3d to_pipe = scene.pipe_to_camera(time_s).inverse();
  double sse = 0;
  int n = 0;
  for (const CloudPoint &p : cloud) {
    if (!std::isfinite(p.x)) continue;
    const Eigen::Vector3d q = to_pipe * Eigen::Vector3d(p.x, p.y, p.z);
    const double phi = std::atan2(q.y(), q.x());
    const double e = std::hypot(q.x(), q.y()) - scene.pipe_wall_radius(phi, q.z());
    sse += e * e;
    if (max_error) *max_error = std::max(*max_error, std::abs(e));
    ++n;
  }
  *count = n;
  return n ? std::sqrt(sse / n) : HUGE_VAL;
}

/* The chainage of every ring (travel + ring-depth) against laserscenesrc's ring-position truth,
 * with the travel from speed x time and from the buffer offset (the position code shared with
 * linetriangulate, scan_travel.h). */
TEST(ConeTriangulateScene, ChainageOfEveryRingFromTimeOrOffsetIsTheRingsPosition) {
  for (const std::string source : {"speed=150", "position-source=offset mm-per-offset=5"}) {
    SCOPED_TRACE(source);
    /* 30 fps: 150 mm/s is 5 mm per frame, like mm-per-offset=5 */
    const SceneRun run = run_scene("speed=150 dent-depth=2 dent-angle=60 dent-length=20 dent-position=130",
                                   source, 6);
    ASSERT_TRUE(run.result.eos) << run.result.error_text;
    const auto fits = run.result.structures("pipe-fit");
    const auto truths = run.result.structures("laserscene-truth");
    ASSERT_EQ(fits.size(), 6u);
    ASSERT_EQ(truths.size(), 6u);
    for (size_t f = 0; f < fits.size(); ++f) {
      double travel = NAN, chainage = NAN, depth = NAN, position = NAN;
      ASSERT_TRUE(gst_structure_get_double(fits[f], pipe_fit_field::kTravel, &travel));
      ASSERT_TRUE(gst_structure_get_double(fits[f], pipe_fit_field::kChainage, &chainage));
      ASSERT_TRUE(gst_structure_get_double(fits[f], pipe_fit_field::kRingDepth, &depth));
      ASSERT_TRUE(gst_structure_get_double(truths[f], "ring-position", &position));
      EXPECT_NEAR(travel, 5.0 * double(f), 1e-6) << f;
      EXPECT_DOUBLE_EQ(chainage, travel + depth);
      /* the median depth of a ring with a dent stays within a few hundredths of the mean s */
      EXPECT_NEAR(chainage, position, 0.3) << f;
    }
    /* the cloud carries its travel */
    ASSERT_EQ(run.clouds.size(), 6u);
  }
  /* the encoder source without the meta is an error naming it */
  const SceneRun bad = run_scene("", "position-source=meta", 2);
  EXPECT_FALSE(bad.result.eos);
  EXPECT_NE(bad.result.error_text.find("Laser3dScanPositionMeta"), std::string::npos) << bad.result.error_text;
}

TEST(ConeTriangulateScene, DiameterAndWallErrorAcrossPipeSizes) {
  struct Case {
    double diameter, offset_x, offset_y, tilt_x, tilt_y;
    bool partial;
  };
  /* the Table I camera: full rings from 93.8 mm (eq. 16), arcs below */
  const Case cases[] = {{118, 0, 0, 0, 0, false},   {118, 3, -2, 2, -1.5, false}, {119, -2, 1.5, -1, 2, false},
                        {100, 2, 2, 1.5, 1, false}, {80, 1.5, -1, 1, -1, true},   {72, 1, 1, -1, 0.5, true}};
  for (const Case &c : cases) {
    char props[256];
    std::snprintf(props, sizeof props,
                  "pipe-radius=%g pipe-offset-x=%g pipe-offset-y=%g pipe-tilt-x=%g pipe-tilt-y=%g", c.diameter / 2,
                  c.offset_x, c.offset_y, c.tilt_x, c.tilt_y);
    /* rings beyond polarmap's default 0-255 px need a wider radial range */
    const SceneRun run = run_scene(props, "", 3, c.partial ? "radius-min=120 radius-max=390" : "");
    ASSERT_TRUE(run.result.eos) << run.result.error_text;
    ASSERT_EQ(run.fits.size(), 3u);
    ASSERT_EQ(run.clouds.size(), 3u);
    ASSERT_EQ(run.truth.size(), 3u);
    for (size_t f = 0; f < 3; ++f) {
      const PipeFit &fit = run.fits[f];
      ASSERT_TRUE(fit.valid) << props << ": " << fit.reason;
      EXPECT_NEAR(fit.diameter_mm(), c.diameter, 0.1) << props;
      EXPECT_LE(fit.rms_mm, 0.2) << props;
      int n = 0;
      const double rms = rms_point_to_wall(run.truth[f], run.truth_time[f], run.clouds[f], &n);
      EXPECT_LE(rms, 0.2) << props << ": RMS of the points against the true wall";
      EXPECT_GT(n, c.partial ? 150 : 680) << props;
      if (c.partial) {
        /* the barrel distortion widens the field beyond eq. 16's pinhole limit, but the ring
         * still leaves the frame */
        EXPECT_LT(n, 690) << props << " is a partial ring";
        EXPECT_FALSE(fit.gap_sectors.empty()) << props;
      }
      EXPECT_NEAR(fit.center_x_mm, c.offset_x + fit.ring_depth_mm * std::tan(c.tilt_y * kDeg), 0.5) << props;
    }
    /* timestamps of the clouds are the frames' */
    for (size_t f = 0; f < 3; ++f) EXPECT_EQ(run.cloud_pts[f], f * GST_SECOND / 30);
  }
}

TEST(ConeTriangulateScene, SmallPipeWithAWideLens) {
  /* 57 mm: below what the Table I lens sees at all; 002 recommends a wider lens. Camera with
   * f = 150 px: the ring (r_c ~ 290 px) leaves the frame at top and bottom, arcs remain. */
  TempDir dir;
  CameraModel wide = CameraModel::ideal(640, 480, 150.0, 319.5, 239.5);
  wide.dist = {-0.02, 0.001, 0, 0, 0, 0, 0, 0};
  save_model_file(wide, dir.file("wide.yaml"));
  SceneRun run;
  const std::string line = "laserscenesrc scene=pipe num-buffers=2 pipe-radius=28.5 pipe-offset-x=1 pipe-tilt-y=1 "
                           "camera-file=" + dir.file("wide.yaml") + " ! polarmap radius-min=150 radius-max=390 camera-file=" + dir.file("wide.yaml") +
                           " ! laserpeak ! conetriangulate ! fakesink";
  run.result = test::run_pipeline(line, 120);
  ASSERT_TRUE(run.result.eos) << run.result.error_text;
  const auto fits = run.result.structures("pipe-fit");
  ASSERT_EQ(fits.size(), 2u);
  for (const GstStructure *s : fits) {
    const auto fit = pipe_fit_from_structure(s);
    ASSERT_TRUE(fit && fit->valid) << (fit ? fit->reason : "");
    EXPECT_NEAR(fit->diameter_mm(), 57.0, 0.1);
    EXPECT_LE(fit->rms_mm, 0.2);
    EXPECT_FALSE(fit->gap_sectors.empty()) << "a partial ring";
  }
}

TEST(ConeTriangulateScene, TwoMillimetreDentAtItsAngleAndDepth) {
  for (double angle : {60.0, 250.0}) {
    char props[256];
    std::snprintf(props, sizeof props,
                  "pipe-offset-x=2 pipe-offset-y=-1 pipe-tilt-x=1 dent-depth=2 dent-angle=%g dent-width=20", angle);
    const SceneRun run = run_scene(props, "", 2);
    ASSERT_TRUE(run.result.eos) << run.result.error_text;
    ASSERT_EQ(run.fits.size(), 2u);
    for (const PipeFit &fit : run.fits) {
      ASSERT_TRUE(fit.valid);
      EXPECT_NEAR(fit.diameter_mm(), 118.0, 0.1);
      EXPECT_NEAR(fit.deepest_deviation_mm, -2.0, 0.3) << angle;
      EXPECT_NEAR(std::remainder(fit.deepest_angle_deg - angle, 360.0), 0.0, 3.0) << angle;
      EXPECT_FALSE(fit.outlier_sectors.empty());
    }
  }
}

TEST(ConeTriangulateScene, MisalignedConeNeedsTheExactModel) {
  /* 002 Table I's misalignment (phi 1.0, omega 0.1 deg, t_x 1.4, t_y 0.8 mm) in the scene and in
   * the sensor file */
  TempDir dir;
  save_model_file(ConeSensor::pirate_prototype(), dir.file("sensor.yaml"));
  const std::string scene = "sensor-file=" + dir.file("sensor.yaml") + " pipe-offset-x=1 pipe-tilt-y=1";
  const SceneRun exact = run_scene(scene, "model=exact sensor-file=" + dir.file("sensor.yaml"), 2);
  const SceneRun aligned = run_scene(scene, "model=aligned sensor-file=" + dir.file("sensor.yaml"), 2);
  ASSERT_TRUE(exact.result.eos && aligned.result.eos) << exact.result.error_text << aligned.result.error_text;
  ASSERT_EQ(exact.clouds.size(), 2u);
  ASSERT_EQ(aligned.clouds.size(), 2u);
  /* every frame, not one (what the misalignment means is checked independently of the shared
   * ConeSensor code in tests/unit/test_cone_kernels.cpp, MisalignedPointsBuiltByHandAreRecovered) */
  for (size_t f = 0; f < 2; ++f) {
    SCOPED_TRACE(f);
    int n = 0;
    const double rms_exact = rms_point_to_wall(exact.truth[f], exact.truth_time[f], exact.clouds[f], &n);
    EXPECT_GT(n, 600) << "points compared";
    const double rms_aligned = rms_point_to_wall(aligned.truth[f], aligned.truth_time[f], aligned.clouds[f], &n);
    EXPECT_LE(rms_exact, 0.2);
    EXPECT_NEAR(exact.fits[f].diameter_mm(), 118.0, 0.1);
    EXPECT_GT(rms_aligned, 2 * rms_exact) << "eq. 10 alone misplaces the points of a misaligned cone";
    /* by about the apex offset it ignores: |(t_x, t_y)| = 1.6 mm (measured 2.83 mm with the tilt) */
    EXPECT_GT(rms_aligned, 1.0);
    RecordProperty("rms_exact_mm_" + std::to_string(f), std::to_string(rms_exact));
    RecordProperty("rms_aligned_mm_" + std::to_string(f), std::to_string(rms_aligned));
  }
}

TEST(ConeTriangulateScene, OccludedWiringSectorIsReported) {
  const SceneRun run = run_scene("occluded-start=160 occluded-width=15", "", 2);
  ASSERT_TRUE(run.result.eos) << run.result.error_text;
  for (const PipeFit &fit : run.fits) {
    ASSERT_TRUE(fit.valid);
    EXPECT_NEAR(fit.diameter_mm(), 118.0, 0.1);
    bool found = false;
    for (const AngularSector &s : fit.gap_sectors)
      if (s.start_deg > 155 && s.start_deg < 165 && s.end_deg > 170 && s.end_deg < 180) found = true;
    EXPECT_TRUE(found) << "gap sector of the blocked cone angles 160-175 deg";
  }
}

TEST(ConeTriangulateScene, OvalPipe) {
  const SceneRun run = run_scene("pipe-ovality=0.02 pipe-ovality-angle=30", "pipe-shape=oval tilt-sigma=0", 2);
  ASSERT_TRUE(run.result.eos) << run.result.error_text;
  for (const PipeFit &fit : run.fits) {
    ASSERT_TRUE(fit.valid);
    EXPECT_EQ(fit.shape, PipeShape::Oval);
    EXPECT_NEAR(fit.ovality, 0.02, 0.002);
    EXPECT_NEAR(std::remainder(fit.ovality_angle_deg - 30, 180.0), 0, 3.0);
    EXPECT_NEAR(fit.diameter_mm(), 118.0, 0.1);
  }
}

/* ---- the polar band from the sensor (issue 13 item 1) -------------------------------------------- */

/* laserscenesrc with its own camera and sensor ! polarmap / laserpeak / conetriangulate
 * configured with the same two files and nothing else (plus `polarmap_props`). The centre spot
 * is on (as bright as the ring): a band that reaches into the vanishing ring gives laserpeak the
 * spot instead of the ring. */
SceneRun run_band_scene(const std::string &camera, double diameter, const std::string &scene_props,
                        const std::string &polarmap_props = "") {
  SceneRun run;
  const std::string sensor = test::source_root() + "/pipelines/calib/pirate-sensor.yaml";
  char radius[64];
  std::snprintf(radius, sizeof radius, "pipe-radius=%g ", diameter / 2);
  const std::string line = "laserscenesrc scene=pipe num-buffers=2 spot-level=250 glow-level=12 " +
                           std::string(radius) + scene_props + " camera-file=" + camera + " sensor-file=" +
                           sensor + " ! polarmap camera-file=" + camera + " sensor-file=" + sensor + " " +
                           polarmap_props + " ! laserpeak ! conetriangulate camera-file=" + camera +
                           " sensor-file=" + sensor + " ! fakesink name=sink signal-handoffs=true";
  run.result = test::run_pipeline(line, 120, [&](GstElement *pipeline) {
    GstElement *sink = gst_bin_get_by_name(GST_BIN(pipeline), "sink");
    g_signal_connect(sink, "handoff", G_CALLBACK(collect_cloud), &run);
    gst_object_unref(sink);
  });
  for (const GstStructure *s : run.result.structures("pipe-fit"))
    if (const auto f = pipe_fit_from_structure(s)) run.fits.push_back(*f);
  for (const GstStructure *s : run.result.structures("laserscene-truth")) {
    run.truth.push_back(scene_params_from_structure(s));
    double t = 0;
    gst_structure_get_double(s, "time", &t);
    run.truth_time.push_back(t);
  }
  return run;
}

std::vector<std::string> warning_texts(const test::RunResult &r) {
  std::vector<std::string> texts;
  for (GstMessage *m : r.warnings) {
    GError *error = nullptr;
    gst_message_parse_warning(m, &error, nullptr);
    texts.push_back(error ? error->message : "");
    g_clear_error(&error);
  }
  return texts;
}

/* Exactly one warning, saying `what` and naming the property to change. */
void expect_one_warning(const test::RunResult &r, const char *what, const char *property) {
  const auto texts = warning_texts(r);
  ASSERT_EQ(texts.size(), 1u);
  EXPECT_NE(texts[0].find(what), std::string::npos) << texts[0];
  EXPECT_NE(texts[0].find(property), std::string::npos) << texts[0];
}

/* An OpenCV fisheye (equidistant) camera at 640x480: f = 210 px sees the 57 mm pipe's ring at an
 * undistorted radius near 410 px (62.9 deg off the axis), inside the frame. */
std::string save_fisheye(const TempDir &dir) {
  CameraModel fisheye = CameraModel::ideal(640, 480, 210.0, 319.5, 239.5);
  fisheye.lens = LensModel::Fisheye;
  fisheye.num_coefficients = 4;
  fisheye.dist = {0.02, -0.005, 0.001, 0, 0, 0, 0, 0};
  save_model_file(fisheye, dir.file("fisheye.yaml"));
  return dir.file("fisheye.yaml");
}

TEST(PolarBandScene, CameraAndSensorFilesAloneMeasurePipesOf57To150mm) {
  /* the truth is the scene's pipe (pipe-radius, offset), never the band code: the diameter of
   * every frame within 0.1 mm of it, the points within 0.2 mm RMS of the true wall and no point
   * farther than 1 mm from it, and no warning */
  TempDir dir;
  const std::string pinhole = test::source_root() + "/pipelines/calib/pirate-camera-640x480.yaml";
  const std::string fisheye = save_fisheye(dir);
  struct Case {
    const std::string *camera;
    double diameter;
    const char *scene;
    int min_points;
  };
  /* Table I's lens sees full rings from 93.8 mm (eq. 16) and arcs of the 80 mm pipe; the
   * fisheye the small pipes */
  const Case cases[] = {{&pinhole, 150, "pipe-offset-x=2 pipe-tilt-y=1", 680},
                        {&pinhole, 118, "pipe-offset-x=3 pipe-offset-y=-1.5 pipe-tilt-y=1.5", 680},
                        {&pinhole, 100, "", 680},
                        {&pinhole, 80, "pipe-offset-x=1", 400},
                        {&fisheye, 100, "pipe-offset-y=1", 680},
                        {&fisheye, 70, "pipe-offset-x=1", 680},
                        {&fisheye, 57, "", 680},
                        {&fisheye, 57, "pipe-offset-x=0.5 pipe-tilt-y=0.5", 680}};
  for (const Case &c : cases) {
    SCOPED_TRACE(std::string(c.camera == &pinhole ? "pinhole " : "fisheye ") + std::to_string(c.diameter) +
                 " mm " + c.scene);
    const SceneRun run = run_band_scene(*c.camera, c.diameter, c.scene);
    ASSERT_TRUE(run.result.eos) << run.result.error_text;
    EXPECT_TRUE(run.result.warnings.empty()) << warning_texts(run.result)[0];
    ASSERT_EQ(run.fits.size(), 2u);
    ASSERT_EQ(run.truth.size(), 2u);
    for (size_t f = 0; f < 2; ++f) {
      const PipeFit &fit = run.fits[f];
      ASSERT_TRUE(fit.valid) << fit.reason;
      EXPECT_NEAR(fit.diameter_mm(), c.diameter, 0.1);
      int n = 0;
      double worst = 0;
      const double rms = rms_point_to_wall(run.truth[f], run.truth_time[f], run.clouds[f], &n, &worst);
      EXPECT_LE(rms, 0.2);
      EXPECT_LE(worst, 1.0) << "a point off the wall";
      EXPECT_GE(n, c.min_points);
      RecordProperty("diameter_" + std::to_string(int(c.diameter)) + "_" + std::to_string(f),
                     std::to_string(fit.diameter_mm()));
    }
  }
}

TEST(PolarBandScene, RingBeyondTheBandWarnsAndGivesNoPoint) {
  /* the 80 mm pipe's ring (r ~ 292 px) with a band named for pipes of 100 mm and more: no
   * point at all, the pipe fit invalid with its reason, and a warning naming the property */
  const std::string pinhole = test::source_root() + "/pipelines/calib/pirate-camera-640x480.yaml";
  const SceneRun run = run_band_scene(pinhole, 80, "pipe-offset-x=1", "pipe-diameter-min=100");
  ASSERT_TRUE(run.result.eos) << run.result.error_text;
  ASSERT_EQ(run.clouds.size(), 2u);
  for (const auto &cloud : run.clouds)
    for (const CloudPoint &p : cloud) EXPECT_TRUE(std::isnan(p.x)) << "a point from outside the band";
  ASSERT_EQ(run.fits.size(), 2u);
  for (const PipeFit &fit : run.fits) {
    EXPECT_FALSE(fit.valid);
    EXPECT_FALSE(fit.reason.empty());
  }
  expect_one_warning(run.result, "no laser stripe in the polar band", "pipe-diameter-min");
}

TEST(PolarBandScene, RingCutByTheBandEdgeIsNaNNotAPointOffTheWall) {
  /* the 118 mm pipe 4 mm off the sensor's axis, the band named for 118 mm pipes: its nearest
   * wall (55 mm, r ~ 208 px) images beyond the band's outer edge (59 mm, r ~ 198 px + 6 px), so
   * the ring leaves the band over a sector. There: NaN, never a point off the wall; elsewhere
   * the wall; one warning naming the property */
  const std::string pinhole = test::source_root() + "/pipelines/calib/pirate-camera-640x480.yaml";
  const SceneRun run = run_band_scene(pinhole, 118, "pipe-offset-x=4", "pipe-diameter-min=118");
  ASSERT_TRUE(run.result.eos) << run.result.error_text;
  ASSERT_EQ(run.clouds.size(), 2u);
  ASSERT_EQ(run.truth.size(), 2u);
  for (size_t f = 0; f < 2; ++f) {
    int n = 0;
    double worst = 0;
    const double rms = rms_point_to_wall(run.truth[f], run.truth_time[f], run.clouds[f], &n, &worst);
    EXPECT_LE(rms, 0.2);
    EXPECT_LE(worst, 1.0) << "a point off the wall";
    int cut = 0;
    for (const CloudPoint &p : run.clouds[f]) cut += std::isnan(p.x) && (p.flags & kFlagBorder);
    EXPECT_GE(cut, 10) << "samples cut by the band edge are NaN and flagged";
    EXPECT_GE(n, 200);
  }
  expect_one_warning(run.result, "outer edge of the polar band", "pipe-diameter-min");
}

TEST(PolarBandScene, ExplicitRadiiWinOverTheBand) {
  /* radius-min and radial-samples set by hand with the sensor file: the grid is theirs (the
   * capsfilter's height=100 negotiates only then) */
  const std::string pinhole = test::source_root() + "/pipelines/calib/pirate-camera-640x480.yaml";
  const std::string sensor = test::source_root() + "/pipelines/calib/pirate-sensor.yaml";
  auto explicit_rows = test::run_pipeline(
      "laserscenesrc scene=pipe num-buffers=1 ! polarmap camera-file=" + pinhole + " sensor-file=" + sensor +
      " radius-min=50 radial-samples=100 ! video/x-raw,height=100 ! fakesink");
  EXPECT_TRUE(explicit_rows.eos) << explicit_rows.error_text;
  /* and the sensor file needs the camera file */
  auto bad = test::run_pipeline("laserscenesrc scene=pipe num-buffers=1 ! polarmap sensor-file=" + sensor +
                                " ! fakesink");
  EXPECT_TRUE(bad.error);
  EXPECT_NE(bad.error_text.find("sensor-file needs camera-file"), std::string::npos) << bad.error_text;
}

TEST(ConeTriangulateScene, DefaultSettingsMeasureRoundAndOvalPipes) {
  /* Issue 13: with the default settings (pipe-shape=auto), ovality 0-5 % at various angles, a
   * tilted and offset sensor and a dent: ovality within 0.002 and the diameter within 0.1 mm on
   * every ring. The truth is laserscenesrc's wall (scene.h: semi-axes R (1 +- ovality / 2)), read
   * from its laserscene-truth messages, not from the fit. */
  struct Case {
    const char *scene;
  };
  const Case cases[] = {
      {"pipe-ovality=0 pipe-tilt-x=1.5 pipe-tilt-y=-1 pipe-offset-x=2"},
      {"pipe-ovality=0.005 pipe-ovality-angle=-20 pipe-offset-y=1"},
      {"pipe-ovality=0.02 pipe-ovality-angle=30 pipe-tilt-y=1 pipe-offset-x=-1.5"},
      {"pipe-ovality=0.0407 pipe-ovality-angle=30"},
      {"pipe-ovality=0.05 pipe-ovality-angle=100 pipe-tilt-x=-1 pipe-offset-y=-2 dent-depth=2 dent-angle=250"},
      {"pipe-ovality=0 dent-depth=2.5 dent-angle=140"},
  };
  for (const Case &c : cases) {
    SCOPED_TRACE(c.scene);
    const SceneRun run = run_scene(c.scene, "", 3);
    ASSERT_TRUE(run.result.eos) << run.result.error_text;
    ASSERT_EQ(run.fits.size(), 3u);
    ASSERT_FALSE(run.truth.empty());
    const double ovality = run.truth.front().pipe.ovality;
    const double diameter = 2 * run.truth.front().pipe.radius_mm;
    for (const PipeFit &fit : run.fits) {
      ASSERT_TRUE(fit.valid) << fit.reason;
      EXPECT_NEAR(fit.ovality, ovality, 0.002) << to_string(fit.shape) << " evidence " << fit.oval_evidence;
      EXPECT_NEAR(fit.diameter_mm(), diameter, 0.1) << to_string(fit.shape);
      EXPECT_TRUE(fit.ovality_valid) << "ovality-error " << fit.ovality_error;
      if (ovality >= 0.01) {
        EXPECT_EQ(fit.shape, PipeShape::Oval);
      }
      if (ovality == 0) {
        EXPECT_EQ(fit.shape, PipeShape::Round);
      }
    }
  }
}

}  // namespace
