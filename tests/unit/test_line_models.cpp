/* Line-scanner models (line_models.h) against independent computations: the laser-plane model
 * inverts CameraModel::project exactly (rows and columns, with distortion, at another stream
 * size); 000 eq. 1-3 with hand-computed offsets; eq. 4; file round trips and precise errors;
 * the encoder meta. */
#include <laser3d/calibration/calib_file.h>
#include <laser3d/calibration/model_files.h>
#include <laser3d/geometry/line_models.h>
#include <laser3d/gst/line_scan.h>
#include <laser3d/gst/meta.h>

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include "line_rig.h"
#include "test_util.h"

using namespace laser3d;
using laser3d::test::LineRig;
using laser3d::test::TempDir;

namespace {

void write_text(const std::string &path, const std::string &text) {
  std::ofstream(path) << text;
}

/* Runs fn and returns the CalibrationError it throws (fails the test if none). */
template <class Fn>
CalibrationError expect_calibration_error(Fn &&fn) {
  try {
    fn();
  } catch (const CalibrationError &e) {
    return e;
  }
  ADD_FAILURE() << "no CalibrationError";
  return CalibrationError(CalibrationError::Kind::BadValue, "", "", "none");
}

LinePolynomialModel sample_polynomial() {
  LinePolynomialModel m;
  m.image_width = 480;
  m.image_height = 360;
  m.geometry = ProfileGeometry::Columns;
  m.reference_across_px = 250.5;
  m.reference_slope = 0.01;
  m.reference_along_px = 240.0;
  m.height_mm = {0.02, -0.41, 0.0013};
  m.ratio_mm_per_px = {0.62, -0.0011, 2.0e-6};
  m.line_origin_x_mm = -3.5;
  m.x_offset_range_px = std::make_pair(-160.0, 2.0);
  return m;
}

}  // namespace

TEST(LineModels, SamplePixelMapping) {
  /* geometry=columns: sample index = column u, position = row v; rows: the reverse */
  EXPECT_EQ(profile_sample_pixel(ProfileGeometry::Columns, 7, 123.25), Eigen::Vector2d(7, 123.25));
  EXPECT_EQ(profile_sample_pixel(ProfileGeometry::Rows, 7, 123.25), Eigen::Vector2d(123.25, 7));
  for (auto g : {ProfileGeometry::Rows, ProfileGeometry::Columns}) {
    const Eigen::Vector2d aa = pixel_along_across(g, profile_sample_pixel(g, 11, 42.5));
    EXPECT_EQ(aa, Eigen::Vector2d(11, 42.5));
  }
}

TEST(LineModels, RescalePixelMatchesCameraScaling) {
  /* A point projected by a camera at 1280x960 and by the same camera scaled to 640x480 lands on
   * pixels related by rescale_pixel. */
  CameraModel big = CameraModel::ideal(1280, 960, 1000, 641.3, 478.9);
  big.dist = {-0.2, 0.07, 0.001, 0.0, 0, 0, 0, 0};
  const CameraModel small = big.scaled_to(640, 480);
  const Eigen::Vector3d p(31.0, -17.5, 300.0);
  const Eigen::Vector2d a = *big.project(p), b = *small.project(p);
  const Eigen::Vector2d mapped = rescale_pixel(b, 640, 480, 1280, 960);
  EXPECT_NEAR(mapped.x(), a.x(), 1e-9);
  EXPECT_NEAR(mapped.y(), a.y(), 1e-9);
  EXPECT_EQ(rescale_pixel(b, 640, 480, 640, 480), b);
}

TEST(LineModels, Polynomial000Equations) {
  const LinePolynomialModel m = sample_polynomial();
  EXPECT_DOUBLE_EQ(evaluate_polynomial({1, 2, 3}, 2.0), 1 + 2 * 2 + 3 * 4);
  EXPECT_DOUBLE_EQ(evaluate_polynomial({}, 2.0), 0.0);
  /* along = 300, across = 180: y_offset = 300 - 240 = 60; reference line at 250.5 + 0.01*60 =
   * 251.1, so x_offset = 180 - 251.1 = -71.1 */
  const auto o = m.offsets(Eigen::Vector2d(300, 180));
  EXPECT_NEAR(o.y_offset, 60.0, 1e-12);
  EXPECT_NEAR(o.x_offset, -71.1, 1e-12);
  const Eigen::Vector3d p = m.world_point(o);
  const double z = 0.02 - 0.41 * -71.1 + 0.0013 * 71.1 * 71.1;               /* eq. 1 */
  const double ratio = 0.62 - 0.0011 * -71.1 + 2.0e-6 * 71.1 * 71.1;         /* eq. 3 */
  EXPECT_NEAR(p.z(), z, 1e-12);
  EXPECT_NEAR(p.x(), -3.5 + ratio * 60.0, 1e-12); /* eq. 2 */
  EXPECT_EQ(p.y(), 0.0) << "points lie on the laser sheet";
  /* the calibrated range, widened by 10 % of its span (16.2 px) on each side */
  EXPECT_TRUE(m.in_range(-170));
  EXPECT_TRUE(m.in_range(18));
  EXPECT_FALSE(m.in_range(-177));
  EXPECT_FALSE(m.in_range(19));
}

TEST(LineModels, PolynomialFileRoundTripAndErrors) {
  TempDir dir;
  const LinePolynomialModel m = sample_polynomial();
  const std::string path = dir.file("poly.yaml");
  save_model_file(m, path);
  const LinePolynomialModel r = load_line_polynomial(path);
  EXPECT_EQ(r.image_width, 480);
  EXPECT_EQ(r.image_height, 360);
  EXPECT_EQ(r.geometry, ProfileGeometry::Columns);
  EXPECT_FALSE(r.undistorted);
  EXPECT_DOUBLE_EQ(r.reference_across_px, m.reference_across_px);
  EXPECT_DOUBLE_EQ(r.reference_slope, m.reference_slope);
  EXPECT_DOUBLE_EQ(r.reference_along_px, m.reference_along_px);
  EXPECT_EQ(r.height_mm, m.height_mm);
  EXPECT_EQ(r.ratio_mm_per_px, m.ratio_mm_per_px);
  EXPECT_DOUBLE_EQ(r.line_origin_x_mm, m.line_origin_x_mm);
  ASSERT_TRUE(r.x_offset_range_px.has_value());
  EXPECT_EQ(r.x_offset_range_px->first, -160.0);

  const std::string head =
      "%YAML:1.0\n---\nmodel: \"polynomial\"\nimage_width: 480\nimage_height: 360\n"
      "profile_geometry: \"columns\"\nreference_along_px: 240\n";
  write_text(dir.file("missing.yaml"), head + "height_coefficients_mm: [0, 1]\n"
                                              "ratio_coefficients_mm_per_px: [1]\n");
  auto e = expect_calibration_error([&] { load_line_polynomial(dir.file("missing.yaml")); });
  EXPECT_EQ(e.kind(), CalibrationError::Kind::MissingKey);
  EXPECT_EQ(e.key(), "reference_across_px");
  EXPECT_NE(std::string(e.what()).find("missing.yaml"), std::string::npos) << e.what();

  write_text(dir.file("geometry.yaml"),
             "%YAML:1.0\n---\nmodel: \"polynomial\"\nimage_width: 480\nimage_height: 360\n"
             "profile_geometry: \"polar\"\n");
  e = expect_calibration_error([&] { load_line_polynomial(dir.file("geometry.yaml")); });
  EXPECT_EQ(e.key(), "profile_geometry");

  write_text(dir.file("degree.yaml"), head + "reference_across_px: 250\n"
                                             "height_coefficients_mm: [0,1,2,3,4,5,6,7,8,9]\n"
                                             "ratio_coefficients_mm_per_px: [1]\n");
  e = expect_calibration_error([&] { load_line_polynomial(dir.file("degree.yaml")); });
  EXPECT_EQ(e.key(), "height_coefficients_mm");

  write_text(dir.file("nan.yaml"), head + "reference_across_px: .nan\n"
                                          "height_coefficients_mm: [0, 1]\n"
                                          "ratio_coefficients_mm_per_px: [1]\n");
  e = expect_calibration_error([&] { load_line_polynomial(dir.file("nan.yaml")); });
  EXPECT_EQ(e.key(), "reference_across_px");

  /* the wrong model kind is named */
  LaserPlaneModel plane;
  save_model_file(plane, dir.file("plane.yaml"));
  e = expect_calibration_error([&] { load_line_polynomial(dir.file("plane.yaml")); });
  EXPECT_EQ(e.key(), "model");
}

TEST(LineModels, PlaneModelInvertsProjection) {
  /* Points on the true sheet, projected with distortion, come back to within 1e-6 mm, for both
   * profile geometries and at half the calibrated resolution. */
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> xs(-120, 120), zs(0, 60);
  for (auto g : {ProfileGeometry::Columns, ProfileGeometry::Rows}) {
    const LineRig rig = LineRig::conveyor(g);
    LineModel model;
    model.kind = LineModelKind::Plane;
    model.plane = rig.plane_model();
    model.camera = rig.camera;
    const CameraModel half = rig.camera.scaled_to(320, 240);
    for (int i = 0; i < 200; ++i) {
      const Eigen::Vector3d p(xs(rng), 0.0, zs(rng));
      const auto uv = rig.project(p);
      ASSERT_TRUE(uv.has_value());
      const auto back = model.world_point(*uv, g, false);
      ASSERT_TRUE(back.has_value());
      EXPECT_NEAR((*back - p).norm(), 0.0, 1e-6) << "point " << p.transpose();
      /* the same point seen by the half-size stream */
      const auto uv_half = half.project(rig.camera_to_world.inverse() * p);
      ASSERT_TRUE(uv_half.has_value());
      const auto back_half =
          model.world_point(rescale_pixel(*uv_half, 320, 240, 640, 480), g, false);
      ASSERT_TRUE(back_half.has_value());
      EXPECT_NEAR((*back_half - p).norm(), 0.0, 1e-6);
      /* an already undistorted pixel: the ideal projection with the same K */
      const Eigen::Vector3d pc = rig.camera_to_world.inverse() * p;
      const Eigen::Vector2d ideal = rig.camera.normalized_to_pixel(pc.head<2>() / pc.z());
      const auto back_ideal = model.world_point(ideal, g, true);
      ASSERT_TRUE(back_ideal.has_value());
      EXPECT_NEAR((*back_ideal - p).norm(), 0.0, 1e-6);
    }
  }
}

TEST(LineModels, PlaneGeometry) {
  const LineRig rig = LineRig::conveyor();
  const LaserPlaneModel m = rig.plane_model();
  EXPECT_NEAR(m.normal.norm(), 1.0, 1e-12);
  /* the world plane of the sheet is y = 0 */
  const auto w = m.world_plane();
  EXPECT_NEAR(std::abs(w.normal().y()), 1.0, 1e-12);
  EXPECT_NEAR(w.offset(), 0.0, 1e-9);
  /* a ray parallel to the sheet has no intersection; one pointing away from it neither */
  const Eigen::Vector3d in_sheet = rig.camera_to_world.linear().transpose() * Eigen::Vector3d::UnitX();
  EXPECT_FALSE(m.intersect_ray(in_sheet).has_value());
  const Eigen::Vector3d towards = rig.camera_to_world.inverse() * Eigen::Vector3d(0, 0, 0);
  EXPECT_TRUE(m.intersect_ray(towards).has_value());
  EXPECT_FALSE(m.intersect_ray(-towards).has_value());
}

TEST(LineModels, PlaneFileRoundTripAndErrors) {
  TempDir dir;
  const LineRig rig = LineRig::conveyor();
  LaserPlaneModel m = rig.plane_model();
  m.rms_mm = 0.031;
  m.fit_points = 1234;
  const std::string path = dir.file("plane.yaml");
  save_model_file(m, path);
  const LaserPlaneModel r = load_laser_plane(path);
  EXPECT_NEAR((r.normal - m.normal).norm(), 0.0, 1e-12);
  EXPECT_NEAR(r.distance_mm, m.distance_mm, 1e-12);
  EXPECT_TRUE(r.rotation.isApprox(m.rotation, 1e-12));
  EXPECT_TRUE(r.translation_mm.isApprox(m.translation_mm, 1e-12));
  EXPECT_DOUBLE_EQ(r.rms_mm, 0.031);
  EXPECT_EQ(r.fit_points, 1234);
  EXPECT_FALSE(r.camera.has_value());

  /* LineModel: the plane model without a camera is refused naming camera_matrix */
  auto e = expect_calibration_error([&] { load_line_model(path, ""); });
  EXPECT_EQ(e.key(), "camera_matrix");
  save_model_file(rig.camera, dir.file("camera.yaml"));
  const LineModel lm = load_line_model(path, dir.file("camera.yaml"));
  EXPECT_EQ(lm.kind, LineModelKind::Plane);
  ASSERT_TRUE(lm.camera.has_value());
  EXPECT_EQ(lm.calibrated_width(), 640);
  /* missing camera file */
  e = expect_calibration_error([&] { load_line_model(path, dir.file("nope.yaml")); });
  EXPECT_EQ(e.kind(), CalibrationError::Kind::FileNotFound);

  /* a camera embedded in the plane file is used */
  write_text(dir.file("embedded.yaml"),
             "%YAML:1.0\n---\nmodel: \"plane\"\n"
             "laser_plane_normal: !!opencv-matrix\n  rows: 3\n  cols: 1\n  dt: d\n"
             "  data: [0, 0.6, -0.8]\nlaser_plane_distance_mm: 120\n"
             "camera_to_world_rotation: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n"
             "  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
             "camera_to_world_translation_mm: !!opencv-matrix\n  rows: 3\n  cols: 1\n  dt: d\n"
             "  data: [0, 0, 0]\n"
             "image_width: 480\nimage_height: 360\n"
             "camera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  dt: d\n"
             "  data: [400, 0, 240, 0, 400, 180, 0, 0, 1]\n"
             "distortion_coefficients: [0, 0, 0, 0, 0]\n");
  const LineModel em = load_line_model(dir.file("embedded.yaml"), "");
  ASSERT_TRUE(em.camera.has_value());
  EXPECT_EQ(em.camera->width, 480);
  EXPECT_EQ(em.calibrated_height(), 360);

  /* a non-unit normal and a non-rotation are refused with their keys */
  std::string text = test::read_file(dir.file("embedded.yaml"));
  std::string bad = text;
  bad.replace(bad.find("[0, 0.6, -0.8]"), 14, "[0, 0.6, -0.9]");
  write_text(dir.file("bad_normal.yaml"), bad);
  e = expect_calibration_error([&] { load_line_model(dir.file("bad_normal.yaml"), ""); });
  EXPECT_EQ(e.key(), "laser_plane_normal");
  bad = text;
  bad.replace(bad.find("[1, 0, 0, 0, 1, 0, 0, 0, 1]"), 27, "[1, 0, 0, 0, 1, 0, 0, 0, -1]");
  write_text(dir.file("bad_rotation.yaml"), bad);
  e = expect_calibration_error([&] { load_line_model(dir.file("bad_rotation.yaml"), ""); });
  EXPECT_EQ(e.key(), "camera_to_world_rotation");
  write_text(dir.file("bad_model.yaml"), "%YAML:1.0\n---\nmodel: \"cone\"\n");
  e = expect_calibration_error([&] { load_line_model(dir.file("bad_model.yaml"), ""); });
  EXPECT_EQ(e.key(), "model");
}

TEST(LineModels, PolynomialUndistortedNeedsCamera) {
  TempDir dir;
  LinePolynomialModel m = sample_polynomial();
  m.undistorted = true;
  save_model_file(m, dir.file("poly.yaml"));
  auto e = expect_calibration_error([&] { load_line_model(dir.file("poly.yaml"), ""); });
  EXPECT_EQ(e.key(), "undistorted");
  /* with a camera calibrated at 640x480 the model keeps it at its own 480x360 */
  const LineRig rig = LineRig::conveyor();
  save_model_file(rig.camera, dir.file("camera.yaml"));
  const LineModel lm = load_line_model(dir.file("poly.yaml"), dir.file("camera.yaml"));
  ASSERT_TRUE(lm.camera.has_value());
  EXPECT_EQ(lm.camera->width, 480);
  EXPECT_EQ(lm.camera->height, 360);
  EXPECT_NEAR(lm.camera->fx, rig.camera.fx * 0.75, 1e-9);
  /* world_point of a distorted pixel = eq. 1-3 of its undistorted offsets */
  const Eigen::Vector2d raw(300.0, 180.0);
  const Eigen::Vector2d ideal = lm.camera->normalized_to_pixel(*lm.camera->pixel_to_normalized(raw));
  const auto p = lm.world_point(raw, ProfileGeometry::Columns, false);
  ASSERT_TRUE(p.has_value());
  const Eigen::Vector3d expected = m.world_point(m.offsets(ideal));
  EXPECT_NEAR((*p - expected).norm(), 0.0, 1e-9);
  /* outside the calibrated x_offset range: no point */
  EXPECT_FALSE(lm.world_point(Eigen::Vector2d(300.0, 355.0), ProfileGeometry::Columns, false));
}

TEST(LineModels, ScanMotionEq4) {
  /* 000 eq. 4: travel = velocity x time */
  EXPECT_DOUBLE_EQ(travel_from_time(25.0, 3 * GST_SECOND, GST_SECOND), 50.0);
  EXPECT_DOUBLE_EQ(travel_from_time(25.0, GST_SECOND / 2, GST_SECOND), -12.5);
  EXPECT_DOUBLE_EQ(travel_from_time(25.0, GST_CLOCK_TIME_NONE, GST_SECOND), 0.0);
  ScanMotion motion;
  motion.origin = Eigen::Vector3d(1, 2, 3);
  /* the belt carried the object +50 mm along y: the point seen now stood 50 mm earlier */
  const Eigen::Vector3d scan = Eigen::Vector3d(10, 0, 5) + motion.offset(50.0);
  EXPECT_TRUE(scan.isApprox(Eigen::Vector3d(11, -48, 8)));
}

TEST(LineModels, ScanPositionMeta) {
  GstBuffer *b = gst_buffer_new();
  EXPECT_FALSE(find_scan_position(b).has_value());
  attach_scan_position(b, 123.25);
  ASSERT_TRUE(find_scan_position(b).has_value());
  EXPECT_DOUBLE_EQ(*find_scan_position(b), 123.25);
  /* metas travel with copies (laserpeak copies its input's metadata) */
  GstBuffer *copy = gst_buffer_copy(b);
  ASSERT_TRUE(find_scan_position(copy).has_value());
  EXPECT_DOUBLE_EQ(*find_scan_position(copy), 123.25);
  gst_buffer_unref(copy);
  gst_buffer_unref(b);
}

#if __has_include("line_lut.h")
#include "line_lut.h"

TEST(LineLut, HermiteTableMatchesExactModel) {
  /* The element's lookup table against the exact plane model with distortion, on random
   * positions of every sample that sees the scanner's volume (z in [-20, 200] mm): the error
   * bound documented in line_lut.h. */
  const LineRig rig = LineRig::conveyor();
  LineModel model;
  model.kind = LineModelKind::Plane;
  model.plane = rig.plane_model();
  model.camera = rig.camera;
  auto exact = [&](int index, double position) {
    return model.world_point(profile_sample_pixel(rig.geometry, index, position), rig.geometry,
                             false);
  };
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> across(0, rig.across_extent() - 1);
  for (double step : {4.0, 8.0, 16.0, 32.0}) {
    linescan::SampleLut lut;
    lut.build(rig.samples(), rig.across_extent(), step, exact);
    double worst = 0;
    for (int n = 0; n < 20000; ++n) {
      const int i = int(rng() % uint32_t(rig.samples()));
      const float p = float(across(rng));
      const auto e = exact(i, p);
      const Eigen::Vector3f t = lut.evaluate(i, p);
      if (!e) {
        EXPECT_TRUE(std::isnan(t.x()));
        continue;
      }
      /* the scanner's volume: from just below the belt to well above the objects */
      if (e->z() < -20 || e->z() > 200) continue;
      worst = std::max(worst, (t.cast<double>() - *e).norm());
    }
    std::printf("step %.0f px: table %zu bytes, worst error %.3g mm\n", step, lut.table_bytes(),
                worst);
    if (step <= 8) {
      EXPECT_LT(worst, 1e-4) << "step " << step;
    }
  }
}
#endif
