// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* linetriangulate: profiles made by projecting exact sheet points (tests/common/line_rig.h)
 * come back as the same world points; eq. 1-3 and eq. 4 against hand computations; every
 * position source; timestamps pass through; refusals name what is wrong. */
#include <laser3d/calibration/model_files.h>
#include <laser3d/geometry/line_models.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>
#include <laser3d/gst/meta.h>
#include <laser3d/simulation/scene.h>

#include <gst/app/gstappsink.h>
#include <gst/check/gstharness.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "line_rig.h"
#include "test_util.h"

using namespace laser3d;
using laser3d::test::LineRig;
using laser3d::test::TempDir;

namespace {

/* A smooth surface under the laser line: a bump on a tilted slab, mm. */
double bump(double x) { return 12.0 + 0.05 * x + 18.0 * std::exp(-x * x / (2 * 40.0 * 40.0)); }

GstBuffer *profile_buffer(const std::vector<float> &positions, GstClockTime pts,
                          uint32_t flags = 0) {
  GstBuffer *b = new_profile_buffer(int(positions.size()));
  {
    ProfileView v(b, GST_MAP_WRITE);
    for (size_t i = 0; i < positions.size(); ++i) {
      v[i].position = positions[i];
      if (std::isfinite(positions[i])) {
        v[i].strength = 100.0f + float(i % 50);
        v[i].width = 3.0f;
        v[i].flags = flags;
      }
    }
  }
  GST_BUFFER_PTS(b) = pts;
  GST_BUFFER_DTS(b) = pts;
  GST_BUFFER_DURATION(b) = GST_SECOND / 30;
  return b;
}

struct Files {
  std::string camera, plane;
};

Files write_rig_files(const TempDir &dir, const LineRig &rig) {
  Files f{dir.file("camera.yaml"), dir.file("plane.yaml")};
  save_model_file(rig.camera, f.camera);
  save_model_file(rig.plane_model(), f.plane);
  return f;
}

test::HarnessPtr make_harness(const std::string &props, const ProfileInfo &info) {
  test::HarnessPtr h = gst_harness_new_parse(("linetriangulate " + props).c_str());
  gst_harness_set_src_caps(h, info.to_caps());
  return h;
}

void expect_cloud_matches(GstBuffer *out, const std::vector<Eigen::Vector3d> &truth,
                          const std::vector<float> &positions, const Eigen::Vector3d &shift,
                          double tolerance) {
  CloudView v(out, GST_MAP_READ);
  ASSERT_EQ(v.size(), truth.size());
  int compared = 0;
  double worst = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (!std::isfinite(positions[i])) {
      EXPECT_TRUE(std::isnan(v[i].x)) << "sample " << i << " has no stripe";
      continue;
    }
    const Eigen::Vector3d p(v[i].x, v[i].y, v[i].z);
    const double error = (p - (truth[i] + shift)).norm();
    worst = std::max(worst, error);
    EXPECT_LT(error, tolerance) << "sample " << i << " at " << p.transpose() << " truth "
                                << (truth[i] + shift).transpose();
    EXPECT_FLOAT_EQ(v[i].strength, 100.0f + float(i % 50));
    ++compared;
  }
  EXPECT_GT(compared, int(truth.size()) / 2) << "most samples see the surface";
  ::testing::Test::RecordProperty("worst_error_mm", std::to_string(worst));
}

}  // namespace

class PlaneGeometries : public ::testing::TestWithParam<ProfileGeometry> {};

TEST_P(PlaneGeometries, RecoversTheSurface) {
  /* exact camera + sheet: every point within 1e-3 mm (the lookup table's bound is 1e-4 mm;
   * float32 positions add ~1e-5 mm) */
  TempDir dir;
  const LineRig rig = LineRig::conveyor(GetParam());
  const Files files = write_rig_files(dir, rig);
  std::vector<Eigen::Vector3d> truth;
  std::vector<float> positions = rig.profile(bump, &truth);
  for (size_t i = 0; i < positions.size(); i += 37) positions[i] = NAN; /* a few misses */

  test::HarnessPtr h = make_harness("calibration-file=" + files.plane + " camera-file=" + files.camera,
                               rig.profile_info());
  GstBuffer *in = profile_buffer(positions, 3 * GST_SECOND);
  GST_BUFFER_OFFSET(in) = 90;
  GST_BUFFER_OFFSET_END(in) = 91;
  GST_BUFFER_FLAG_SET(in, GST_BUFFER_FLAG_DISCONT);
  ASSERT_EQ(gst_harness_push(h, in), GST_FLOW_OK);
  GstBuffer *out = gst_harness_pull(h);
  ASSERT_TRUE(out);
  /* timestamps, offsets and flags of the camera frame */
  EXPECT_EQ(GST_BUFFER_PTS(out), 3 * GST_SECOND);
  EXPECT_EQ(GST_BUFFER_DTS(out), 3 * GST_SECOND);
  EXPECT_EQ(GST_BUFFER_DURATION(out), GST_SECOND / 30);
  EXPECT_EQ(GST_BUFFER_OFFSET(out), 90u);
  EXPECT_EQ(GST_BUFFER_OFFSET_END(out), 91u);
  EXPECT_TRUE(GST_BUFFER_FLAG_IS_SET(out, GST_BUFFER_FLAG_DISCONT));
  expect_cloud_matches(out, truth, positions, Eigen::Vector3d::Zero(), 1e-3);
  gst_buffer_unref(out);

  /* output caps: organized, one point per sample, scan frame */
  GstCaps *caps = gst_pad_get_current_caps(h->sinkpad);
  ASSERT_TRUE(caps);
  const auto cloud = CloudInfo::from_caps(caps);
  gst_caps_unref(caps);
  ASSERT_TRUE(cloud.has_value());
  EXPECT_TRUE(cloud->organized);
  EXPECT_EQ(cloud->points, rig.samples());
  EXPECT_EQ(cloud->frame, CloudFrame::Scan);
  EXPECT_EQ(cloud->fps_n, 30);
  h.reset();
}

INSTANTIATE_TEST_SUITE_P(LineTriangulate, PlaneGeometries,
                         ::testing::Values(ProfileGeometry::Columns, ProfileGeometry::Rows),
                         [](const ::testing::TestParamInfo<ProfileGeometry> &p) {
                           return std::string(to_string(p.param));
                         });

TEST(LineTriangulate, StreamAtAnotherResolution) {
  /* calibrated at 640x480, streaming at 320x240: the camera is scaled, the points stay */
  TempDir dir;
  const LineRig rig = LineRig::conveyor();
  const Files files = write_rig_files(dir, rig);
  LineRig half = rig;
  half.camera = rig.camera.scaled_to(320, 240);
  std::vector<Eigen::Vector3d> truth;
  const std::vector<float> positions = half.profile(bump, &truth);
  test::HarnessPtr h = make_harness("calibration-file=" + files.plane + " camera-file=" + files.camera,
                               half.profile_info());
  ASSERT_EQ(gst_harness_push(h, profile_buffer(positions, 0)), GST_FLOW_OK);
  GstBuffer *out = gst_harness_pull(h);
  expect_cloud_matches(out, truth, positions, Eigen::Vector3d::Zero(), 1e-3);
  gst_buffer_unref(out);
  h.reset();
}

TEST(LineTriangulate, ScanMotionFromTimestampsEq4) {
  /* speed 40 mm/s, direction -y, origin (1, 2, 3): travel = 40 x (PTS - first PTS) */
  TempDir dir;
  const LineRig rig = LineRig::conveyor();
  const Files files = write_rig_files(dir, rig);
  std::vector<Eigen::Vector3d> truth;
  const std::vector<float> positions = rig.profile(bump, &truth);
  test::HarnessPtr h = make_harness("calibration-file=" + files.plane + " camera-file=" + files.camera +
                                   " speed=40 direction=\"<0.0,-1.0,0.0>\" origin=\"<1,2,3>\"",
                               rig.profile_info());
  const GstClockTime times[] = {GST_SECOND, GST_SECOND * 3 / 2, 2 * GST_SECOND};
  for (GstClockTime t : times) {
    ASSERT_EQ(gst_harness_push(h, profile_buffer(positions, t)), GST_FLOW_OK);
    GstBuffer *out = gst_harness_pull(h);
    const double travel = 40.0 * double(t - GST_SECOND) / GST_SECOND;
    /* p - direction * travel + origin, direction = -y */
    expect_cloud_matches(out, truth, positions, Eigen::Vector3d(1, 2 + travel, 3), 1e-3);
    gst_buffer_unref(out);
  }
  gdouble travel = 0;
  g_object_get(test::harness_element(h, "linetriangulate"), "travel", &travel, nullptr);
  EXPECT_DOUBLE_EQ(travel, 40.0);

  /* speed changed while playing: the new speed applies from the previous profile on */
  g_object_set(test::harness_element(h, "linetriangulate"), "speed", 10.0, nullptr);
  ASSERT_EQ(gst_harness_push(h, profile_buffer(positions, 3 * GST_SECOND)), GST_FLOW_OK);
  GstBuffer *out = gst_harness_pull(h);
  expect_cloud_matches(out, truth, positions, Eigen::Vector3d(1, 2 + 40.0 + 10.0, 3), 1e-3);
  gst_buffer_unref(out);
  h.reset();
}

TEST(LineTriangulate, StartTimeProperty) {
  TempDir dir;
  const LineRig rig = LineRig::conveyor();
  const Files files = write_rig_files(dir, rig);
  std::vector<Eigen::Vector3d> truth;
  const std::vector<float> positions = rig.profile(bump, &truth);
  test::HarnessPtr h = make_harness("calibration-file=" + files.plane + " camera-file=" + files.camera +
                                   " speed=20 start-time=500000000",
                               rig.profile_info());
  ASSERT_EQ(gst_harness_push(h, profile_buffer(positions, 2 * GST_SECOND)), GST_FLOW_OK);
  GstBuffer *out = gst_harness_pull(h);
  /* travel = 20 x (2 - 0.5) = 30 mm along +y: the point stood 30 mm before the sheet */
  expect_cloud_matches(out, truth, positions, Eigen::Vector3d(0, -30, 0), 1e-3);
  gst_buffer_unref(out);
  h.reset();
}

TEST(LineTriangulate, EncoderMetaAndOffset) {
  TempDir dir;
  const LineRig rig = LineRig::conveyor();
  const Files files = write_rig_files(dir, rig);
  std::vector<Eigen::Vector3d> truth;
  const std::vector<float> positions = rig.profile(bump, &truth);
  {
    test::HarnessPtr h = make_harness("calibration-file=" + files.plane + " camera-file=" +
                                     files.camera + " position-source=meta speed=1000",
                                 rig.profile_info());
    const double readings[] = {100.0, 103.5, 99.0};
    for (double r : readings) {
      GstBuffer *b = profile_buffer(positions, GST_SECOND);
      attach_scan_position(b, r);
      ASSERT_EQ(gst_harness_push(h, b), GST_FLOW_OK);
      GstBuffer *out = gst_harness_pull(h);
      expect_cloud_matches(out, truth, positions, Eigen::Vector3d(0, -(r - 100.0), 0), 1e-3);
      gst_buffer_unref(out);
    }
    h.reset();
  }
  {
    test::HarnessPtr h = make_harness("calibration-file=" + files.plane + " camera-file=" +
                                     files.camera + " position-source=offset mm-per-offset=0.5",
                                 rig.profile_info());
    for (guint64 offset : {7u, 8u, 17u}) {
      GstBuffer *b = profile_buffer(positions, GST_CLOCK_TIME_NONE);
      GST_BUFFER_OFFSET(b) = offset;
      ASSERT_EQ(gst_harness_push(h, b), GST_FLOW_OK);
      GstBuffer *out = gst_harness_pull(h);
      EXPECT_FALSE(GST_BUFFER_PTS_IS_VALID(out));
      expect_cloud_matches(out, truth, positions, Eigen::Vector3d(0, -0.5 * (offset - 7.0), 0),
                           1e-3);
      gst_buffer_unref(out);
    }
    h.reset();
  }
}

TEST(LineTriangulate, PolynomialModelEq1to3) {
  /* a polynomial file with known coefficients; the element must compute 000 eq. 1-3 on the
   * offsets from the reference line, here computed by hand (no camera: raw positions) */
  TempDir dir;
  LinePolynomialModel m;
  m.image_width = 480;
  m.image_height = 360;
  m.geometry = ProfileGeometry::Columns;
  m.reference_across_px = 260.0;
  m.reference_slope = -0.02;
  m.reference_along_px = 236.0;
  m.height_mm = {0.0, -0.35, 0.0009};
  m.ratio_mm_per_px = {0.55, -0.0012, 1.0e-6};
  m.line_origin_x_mm = 2.0;
  save_model_file(m, dir.file("poly.yaml"));
  ProfileInfo info;
  info.samples = 480;
  info.geometry = ProfileGeometry::Columns;
  info.image_width = 480;
  info.image_height = 360;
  std::vector<float> positions(480);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> across(120.0f, 270.0f);
  for (auto &p : positions) p = across(rng);
  test::HarnessPtr h = make_harness("model=polynomial calibration-file=" + dir.file("poly.yaml"), info);
  ASSERT_EQ(gst_harness_push(h, profile_buffer(positions, 0)), GST_FLOW_OK);
  GstBuffer *out = gst_harness_pull(h);
  {
    CloudView v(out, GST_MAP_READ);
    for (int i = 0; i < 480; ++i) {
      const double y_offset = i - 236.0;
      const double x_offset = positions[size_t(i)] - (260.0 - 0.02 * y_offset);
      const double z = -0.35 * x_offset + 0.0009 * x_offset * x_offset;
      const double ratio = 0.55 - 0.0012 * x_offset + 1.0e-6 * x_offset * x_offset;
      EXPECT_NEAR(v[size_t(i)].z, z, 2e-4) << i;
      EXPECT_NEAR(v[size_t(i)].x, 2.0 + ratio * y_offset, 2e-4) << i;
      EXPECT_NEAR(v[size_t(i)].y, 0.0, 1e-6) << i;
    }
  }
  gst_buffer_unref(out);
  h.reset();
}

TEST(LineTriangulate, DropInterpolated) {
  TempDir dir;
  const LineRig rig = LineRig::conveyor();
  const Files files = write_rig_files(dir, rig);
  const std::vector<float> positions = rig.profile(bump);
  test::HarnessPtr h = make_harness("calibration-file=" + files.plane + " camera-file=" + files.camera +
                                   " drop-interpolated=true",
                               rig.profile_info());
  ASSERT_EQ(gst_harness_push(h, profile_buffer(positions, 0, kFlagInterpolated)), GST_FLOW_OK);
  GstBuffer *out = gst_harness_pull(h);
  {
    CloudView v(out, GST_MAP_READ);
    for (size_t i = 0; i < v.size(); ++i) {
      EXPECT_TRUE(std::isnan(v[i].x)) << i;
      if (std::isfinite(positions[i])) {
        EXPECT_EQ(v[i].flags, uint32_t(kFlagInterpolated)) << "flags kept";
      }
    }
  }
  gst_buffer_unref(out);
  h.reset();
}

/* ---- refusals: one clear line each ----------------------------------------------------- */

namespace {

std::string run_error(const std::string &element, const std::string &caps,
                      GstBuffer *buffer = nullptr) {
  auto r = test::run_pipeline(
      "appsrc name=src format=time caps=\"" + caps + "\" ! " + element + " ! fakesink", 10,
      [&](GstElement *pipeline) {
        if (buffer) {
          gst_element_set_state(pipeline, GST_STATE_PAUSED);
          test::appsrc_push(pipeline, "src", buffer);
        }
        test::appsrc_eos(pipeline, "src");
      });
  EXPECT_TRUE(r.error) << "expected an error for " << element;
  EXPECT_FALSE(r.timed_out);
  return r.error_text;
}

std::string profile_caps_string(const ProfileInfo &info) {
  CapsPtr caps(info.to_caps());
  GCharPtr text(gst_caps_to_string(caps.get()));
  return text.get();
}

}  // namespace

TEST(LineTriangulate, Refusals) {
  TempDir dir;
  const LineRig rig = LineRig::conveyor();
  const Files files = write_rig_files(dir, rig);
  const std::string caps = profile_caps_string(rig.profile_info());
  std::string e = run_error("linetriangulate", caps);
  EXPECT_NE(e.find("no calibration-file"), std::string::npos) << e;

  e = run_error("linetriangulate calibration-file=" + dir.file("missing.yaml"), caps);
  EXPECT_NE(e.find("missing.yaml"), std::string::npos) << e;

  e = run_error("linetriangulate calibration-file=" + files.plane, caps);
  EXPECT_NE(e.find("camera_matrix"), std::string::npos) << e;

  e = run_error("linetriangulate model=polynomial calibration-file=" + files.plane +
                    " camera-file=" + files.camera,
                caps);
  EXPECT_NE(e.find("'model'"), std::string::npos) << e;

  /* polar profiles are refused naming what is accepted */
  ProfileInfo polar = rig.profile_info();
  polar.geometry = ProfileGeometry::Polar;
  polar.polar = PolarGrid{};
  GstBuffer *b = new_profile_buffer(polar.samples);
  e = run_error("linetriangulate calibration-file=" + files.plane + " camera-file=" + files.camera,
                profile_caps_string(polar), b);
  EXPECT_NE(e.find("not polar"), std::string::npos) << e;
  EXPECT_NE(e.find("geometry=(string){ rows, columns }"), std::string::npos) << e;
  {
    /* accept-caps answers exactly what set_caps takes (an error-free query) */
    GstElement *lt = gst_element_factory_make("linetriangulate", nullptr);
    GstPad *sink = gst_element_get_static_pad(lt, "sink");
    CapsPtr polar_caps(gst_caps_from_string(profile_caps_string(polar).c_str()));
    CapsPtr plain_caps(gst_caps_from_string(profile_caps_string(rig.profile_info()).c_str()));
    EXPECT_FALSE(gst_pad_query_accept_caps(sink, polar_caps.get()));
    EXPECT_TRUE(gst_pad_query_accept_caps(sink, plain_caps.get()));
    gst_object_unref(sink);
    gst_object_unref(lt);
  }

  /* a polynomial calibrated for columns refuses rows */
  LinePolynomialModel m;
  save_model_file(m, dir.file("poly.yaml"));
  ProfileInfo rows = rig.profile_info();
  rows.geometry = ProfileGeometry::Rows;
  rows.samples = 480;
  e = run_error("linetriangulate calibration-file=" + dir.file("poly.yaml"),
                profile_caps_string(rows), new_profile_buffer(480));
  EXPECT_NE(e.find("geometry=columns"), std::string::npos) << e;

  /* a cropped stream (other aspect ratio) */
  ProfileInfo cropped = rig.profile_info();
  cropped.image_height = 400;
  e = run_error("linetriangulate calibration-file=" + files.plane + " camera-file=" + files.camera,
                profile_caps_string(cropped), new_profile_buffer(cropped.samples));
  EXPECT_NE(e.find("aspect ratio"), std::string::npos) << e;

  /* issue 18 item 4: hostile caps from upstream never size the lookup table: samples must be
   * one per image column/row (262144 on a 640x480 calibration was a 396 MB table) */
  for (int hostile : {262144, 641, 1}) {
    ProfileInfo many = rig.profile_info();
    many.samples = hostile;
    e = run_error("linetriangulate calibration-file=" + files.plane + " camera-file=" + files.camera,
                  profile_caps_string(many), new_profile_buffer(hostile));
    EXPECT_NE(e.find("the profile has " + std::to_string(hostile) + " samples for a " +
                     std::to_string(many.image_width) + "x" + std::to_string(many.image_height) +
                     " image"),
              std::string::npos)
        << e;
    EXPECT_NE(e.find("needs one per image"), std::string::npos) << e;
  }

  /* a buffer that disagrees with the caps */
  e = run_error("linetriangulate calibration-file=" + files.plane + " camera-file=" + files.camera,
                caps, new_profile_buffer(rig.samples() - 1));
  EXPECT_NE(e.find("samples"), std::string::npos) << e;

  /* position-source=meta without the meta */
  e = run_error("linetriangulate position-source=meta calibration-file=" + files.plane +
                    " camera-file=" + files.camera,
                caps, new_profile_buffer(rig.samples()));
  EXPECT_NE(e.find("Laser3dScanPositionMeta"), std::string::npos) << e;
}

/* ---- against laserscenesrc's exact scene --------------------------------------------- */

TEST(LineTriangulate, SceneTruthWithTheTrueSheet) {
  /* laserscenesrc's conveyor (blocks at 50 mm/s) through laserpeak and linetriangulate with
   * the scene's own camera and sheet: every point away from an edge lies on the true surface
   * where the object stood at t = 0 (000 eq. 4 with the motion's sign), PTS are the frames' */
  TempDir dir;
  SceneParams scene = SceneParams::defaults(SceneKind::Conveyor);
  scene.conveyor.objects = ConveyorParams::preset(ConveyorPreset::Blocks);
  const Eigen::Isometry3d camera_to_world = scene.conveyor.camera.camera_to_world();
  const Eigen::Vector3d n_w = scene.conveyor.laser.normal();
  LaserPlaneModel plane;
  plane.normal = camera_to_world.linear().transpose() * n_w;
  plane.distance_mm = n_w.dot(scene.conveyor.laser.origin_mm - camera_to_world.translation());
  plane.set_camera_to_world(camera_to_world);
  save_model_file(plane, dir.file("plane.yaml"));
  save_model_file(conveyor_camera(), dir.file("camera.yaml"));
  const Scene truth(scene, 640, 480);

  std::vector<GstBuffer *> clouds;
  auto r = test::run_pipeline(
      "laserscenesrc scene=conveyor conveyor-preset=blocks num-buffers=75 ! laserpeak "
      "axis=columns ! linetriangulate calibration-file=" + dir.file("plane.yaml") +
          " camera-file=" + dir.file("camera.yaml") +
          " speed=50 ! appsink name=out sync=false emit-signals=true",
      60, [&](GstElement *pipeline) {
        GstElement *sink = gst_bin_get_by_name(GST_BIN(pipeline), "out");
        g_signal_connect(sink, "new-sample",
                         G_CALLBACK(+[](GstAppSink *s, gpointer data) -> GstFlowReturn {
                           GstSample *sample = gst_app_sink_pull_sample(s);
                           static_cast<std::vector<GstBuffer *> *>(data)->push_back(
                               gst_buffer_ref(gst_sample_get_buffer(sample)));
                           gst_sample_unref(sample);
                           return GST_FLOW_OK;
                         }),
                         &clouds);
        gst_object_unref(sink);
      });
  ASSERT_TRUE(r.eos) << r.error_text;
  ASSERT_EQ(clouds.size(), 75u);
  std::vector<double> errors, signed_errors;
  int on_objects = 0;
  for (size_t k = 0; k < clouds.size(); ++k) {
    EXPECT_EQ(GST_BUFFER_PTS(clouds[k]), gst_util_uint64_scale(k, GST_SECOND, 30));
    BufferPtr owned(clouds[k]);
    CloudView v(owned.get(), GST_MAP_READ);
    for (const CloudPoint &p : v) {
      if (std::isnan(p.x)) continue;
      /* away from edges: the same height 1.5 mm around */
      const double h = truth.conveyor_height_at(p.x, p.y, 0);
      bool flat = true;
      for (double dx : {-1.5, 1.5})
        for (double dy : {-1.5, 1.5})
          flat = flat && truth.conveyor_height_at(p.x + dx, p.y + dy, 0) == h;
      if (!flat) continue;
      errors.push_back(std::abs(p.z - h));
      signed_errors.push_back(p.z - h);
      if (h > 0) ++on_objects;
    }
  }
  ASSERT_GT(errors.size(), 20000u);
  EXPECT_GT(on_objects, 3000) << "the blocks' tops were seen";
  std::sort(errors.begin(), errors.end());
  std::sort(signed_errors.begin(), signed_errors.end());
  const double median = errors[errors.size() / 2], p99 = errors[errors.size() * 99 / 100];
  const double bias = signed_errors[signed_errors.size() / 2];
  std::printf("scene truth: %zu points, dz median %+.4f mm, |dz| median %.4f mm, 99th "
              "percentile %.4f mm\n",
              errors.size(), bias, median, p99);
  /* no bias; the spread is laserpeak's on the rendered speckle and noise */
  EXPECT_LT(std::abs(bias), 0.02);
  EXPECT_LT(median, 0.1);
  EXPECT_LT(p99, 0.5);
}
