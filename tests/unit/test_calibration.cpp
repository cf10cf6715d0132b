// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* The 002 calibrations (calibration.h, appendix G):
 *  - camera: synthetic checkerboard views rendered by the scene model (laserscenesrc's renderer)
 *    recover its camera; a corrupted view is rejected; Debian's opencv-doc photographs
 *    (left01..left14.jpg) give OpenCV's own published calibration of them (left_intrinsics.yml)
 *    and their known bad view is rejected (skipped, with the reason, without opencv-doc);
 *  - mirror alignment: the ellipse fit and the tilt it implies;
 *  - cone characterisation: rings on planes at known distances recover the sensor of 002
 *    Table I with its misalignment: half angle within 0.02 deg, t_z within 0.2 mm, tilt within
 *    0.05 deg (issue 7). */
#include <laser3d/calibration/calibration.h>
#include <laser3d/calibration/model_files.h>
#include <laser3d/core/numeric.h>
#include <laser3d/simulation/scene.h>

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <random>
#include <tuple>

#include "test_util.h"

using namespace laser3d;

namespace {


/* Synthetic checkerboard views from the scene model: 9x6 inner corners, 20 mm squares. */
std::vector<cv::Mat> render_board_views(const std::vector<PlanePose> &poses, const CameraModel &camera) {
  SceneParams p = SceneParams::defaults(SceneKind::Plane);
  p.camera = camera;
  p.plane.laser = PlaneLaser::None;
  p.plane.board.cols = 9;
  p.plane.board.rows = 6;
  p.plane.board.square_mm = 20;
  p.plane.poses = poses;
  p.image.ambient = 160;
  p.image.noise_sigma = 1.0;
  p.image.seed = 7;
  const Scene scene(p, camera.width, camera.height);
  std::vector<cv::Mat> images;
  std::vector<float> luma(size_t(camera.width) * size_t(camera.height));
  for (size_t f = 0; f < poses.size(); ++f) {
    scene.render(f, 0.0, luma.data(), size_t(camera.width));
    cv::Mat gray(camera.height, camera.width, CV_8UC1);
    quantize_luma(luma.data(), size_t(camera.width), camera.width, camera.height, SceneFormat::Gray8,
                  gray.data, gray.step);
    images.push_back(gray);
  }
  return images;
}

std::vector<PlanePose> board_poses() {
  std::vector<PlanePose> poses;
  const double tilts[][2] = {{0, 0},     {25, 0},   {-25, 0},  {0, 25},   {0, -25}, {20, 20},
                             {-20, 20},  {20, -20}, {-20, -20}, {10, -30}, {30, 10}, {-10, 30}};
  const double offsets[][2] = {{0, 0},   {-60, -40}, {60, 40},  {-60, 40}, {60, -40}, {0, -50},
                               {0, 50},  {-70, 0},   {70, 0},   {40, 30},  {-40, -30}, {30, -45}};
  for (int i = 0; i < 12; ++i) {
    PlanePose pose;
    pose.distance_mm = 300 + 25 * (i % 4);
    pose.tilt_x_deg = tilts[i][0];
    pose.tilt_y_deg = tilts[i][1];
    pose.offset_x_mm = offsets[i][0];
    pose.offset_y_mm = offsets[i][1];
    poses.push_back(pose);
  }
  return poses;
}

/* Largest difference between the two cameras' distortion functions (px at a's focal length)
 * over the rays of the image points the views cover (the calibrated area: models extrapolate
 * differently beyond it): for the ideal ray n of a corner (from camera a), |d_a(n) - d_b(n)|. */
double max_distortion_difference_px(const CameraModel &a, const CameraModel &b,
                                    const std::vector<CalibrationView> &views) {
  double worst = 0;
  for (const CalibrationView &v : views)
    for (const cv::Point2f &c : v.corners) {
      const auto n = a.pixel_to_normalized({c.x, c.y});
      if (!n) return HUGE_VAL;
      worst = std::max(worst, a.fx * (a.distort(*n) - b.distort(*n)).norm());
    }
  return worst;
}

TEST(CameraCalibration, SyntheticViewsRecoverTheSceneCamera) {
  const CameraModel truth = pirate_camera();
  const BoardSpec board{9, 6, 20.0};
  const std::vector<cv::Mat> images = render_board_views(board_poses(), truth);
  std::vector<CalibrationView> views;
  for (size_t i = 0; i < images.size(); ++i) {
    CalibrationView v;
    v.name = "view" + std::to_string(i);
    if (auto corners = find_checkerboard(images[i], board)) v.corners = *corners;
    views.push_back(v);
  }
  int found = 0;
  for (const auto &v : views) found += !v.corners.empty();
  ASSERT_GE(found, 10) << "the renderer's boards are detected";

  /* a bad view: one board whose corners came out 1.5 px off (a blurred capture) */
  CalibrationView bad = views[0];
  bad.name = "smeared";
  std::mt19937 rng(3);
  std::normal_distribution<float> smear(0.0f, 1.5f);
  for (auto &c : bad.corners) c += cv::Point2f(smear(rng), smear(rng));
  views.push_back(bad);
  /* and a frame without a board */
  views.push_back(CalibrationView{"empty", {}});

  const CameraCalibration cal = calibrate_camera(views, board, cv::Size(640, 480));
  EXPECT_EQ(cal.used_views, found);
  EXPECT_LT(cal.rms_px, 0.15);
  EXPECT_NEAR(cal.camera.fx, truth.fx, 0.005 * truth.fx);
  EXPECT_NEAR(cal.camera.fy, truth.fy, 0.005 * truth.fy);
  EXPECT_NEAR(cal.camera.cx, truth.cx, 2.0);
  EXPECT_NEAR(cal.camera.cy, truth.cy, 2.0);
  EXPECT_LT(max_distortion_difference_px(truth, cal.camera, views), 0.3);
  const ViewReport &smeared = cal.views[views.size() - 2];
  EXPECT_TRUE(smeared.found);
  EXPECT_FALSE(smeared.used);
  EXPECT_NE(smeared.note.find("rejected"), std::string::npos) << smeared.note;
  EXPECT_GT(smeared.rms_px, 1.0);
  const ViewReport &empty = cal.views.back();
  EXPECT_FALSE(empty.found);
  EXPECT_EQ(empty.note, "board not found");
  const std::string report = format_calibration_report(cal);
  EXPECT_NE(report.find("REJECTED smeared"), std::string::npos) << report;
  /* the camera file round-trips */
  test::TempDir dir;
  save_model_file(cal.camera, dir.file("camera.yaml"));
  const CameraModel back = load_camera_model(dir.file("camera.yaml"));
  EXPECT_EQ(back.fx, cal.camera.fx);
  EXPECT_EQ(back.dist, cal.camera.dist);
}

TEST(CameraCalibration, FisheyeModelFromSyntheticViews) {
  CameraModel truth = CameraModel::ideal(640, 480, 300, 318.0, 242.0);
  truth.lens = LensModel::Fisheye;
  truth.dist = {0.05, -0.02, 0.01, -0.003, 0, 0, 0, 0};
  truth.num_coefficients = 4;
  const BoardSpec board{9, 6, 20.0};
  const std::vector<cv::Mat> images = render_board_views(board_poses(), truth);
  std::vector<CalibrationView> views;
  for (size_t i = 0; i < images.size(); ++i)
    if (auto corners = find_checkerboard(images[i], board)) views.push_back({"v" + std::to_string(i), *corners});
  ASSERT_GE(views.size(), 8u);
  CameraCalibrationOptions fisheye;
  fisheye.lens = LensModel::Fisheye;
  const CameraCalibration cal = calibrate_camera(views, board, cv::Size(640, 480), fisheye);
  EXPECT_EQ(cal.camera.lens, LensModel::Fisheye);
  EXPECT_LT(cal.rms_px, 0.15);
  EXPECT_NEAR(cal.camera.fx, 300, 1.5);
  EXPECT_NEAR(cal.camera.cx, 318, 2.0);
  EXPECT_LT(max_distortion_difference_px(truth, cal.camera, views), 0.3);
}

TEST(CameraCalibration, TooFewViewsIsAClearError) {
  const BoardSpec board{9, 6, 20.0};
  std::vector<CalibrationView> views(5);
  try {
    calibrate_camera(views, board, cv::Size(640, 480));
    ADD_FAILURE() << "must throw";
  } catch (const std::runtime_error &e) {
    EXPECT_NE(std::string(e.what()).find("only 0 of 5 views"), std::string::npos) << e.what();
  }
}

TEST(CameraCalibration, OpenCvDocPhotographs) {
  const std::string dir = "/usr/share/doc/opencv-doc/examples/data";
  /* opencv-doc is one of setup.sh's test packages: its absence is a failure, not a skip */
  ASSERT_TRUE(test::file_exists(dir + "/left01.jpg") && test::file_exists(dir + "/left_intrinsics.yml"))
      << "Debian's opencv-doc package is not installed (" << dir << "/left01.jpg): ./setup.sh deps";
  const BoardSpec board{9, 6, 25.0};
  std::vector<CalibrationView> views;
  for (int i = 1; i <= 14; ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "left%02d.jpg", i);
    const cv::Mat gray = cv::imread(dir + "/" + name, cv::IMREAD_GRAYSCALE);
    if (gray.empty()) continue; /* the package ships no left10.jpg */
    ASSERT_EQ(gray.cols, 640);
    ASSERT_EQ(gray.rows, 480);
    CalibrationView v;
    v.name = name;
    if (auto corners = find_checkerboard(gray, board)) v.corners = *corners;
    views.push_back(v);
  }
  ASSERT_EQ(views.size(), 13u);
  for (const auto &v : views) EXPECT_FALSE(v.corners.empty()) << v.name;
  /* one photograph's corners as a careless capture would give them: 1.5 px off */
  CalibrationView smeared = views[4];
  smeared.name = "left05-smeared";
  std::mt19937 rng(8);
  std::normal_distribution<float> smear(0.0f, 1.5f);
  for (auto &c : smeared.corners) c += cv::Point2f(smear(rng), smear(rng));
  views.push_back(smeared);
  const CameraCalibration cal = calibrate_camera(views, board, cv::Size(640, 480));
  /* OpenCV's own calibration of these photographs (its sample, fixed aspect ratio) */
  const CameraModel reference = load_camera_model(dir + "/left_intrinsics.yml");
  EXPECT_NEAR(cal.camera.fx, reference.fx, 0.02 * reference.fx);
  EXPECT_NEAR(cal.camera.fy, reference.fy, 0.02 * reference.fy);
  EXPECT_NEAR(cal.camera.cx, reference.cx, 6.0);
  EXPECT_NEAR(cal.camera.cy, reference.cy, 6.0);
  EXPECT_LT(cal.rms_px, 0.3);
  EXPECT_LT(max_distortion_difference_px(reference, cal.camera, views), 1.5);
  EXPECT_EQ(cal.used_views, 13);
  const ViewReport &bad = cal.views.back();
  EXPECT_TRUE(bad.found);
  EXPECT_FALSE(bad.used) << format_calibration_report(cal);
  EXPECT_GT(bad.rms_px, 1.0);
  RecordProperty("report", format_calibration_report(cal));
}

TEST(EllipseFit, RecoversRadiiCentreAndAngleAndRejectsStrays) {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<Eigen::Vector2d> pts;
  const double a = 172.4, b = 170.9, angle = 37 * kDeg;
  for (int i = 0; i < 720; ++i) {
    const double t = i * M_PI / 360;
    const Eigen::Vector2d local(a * std::cos(t), b * std::sin(t));
    pts.emplace_back(321.8 + local.x() * std::cos(angle) - local.y() * std::sin(angle) + noise(rng),
                     241.3 + local.x() * std::sin(angle) + local.y() * std::cos(angle) + noise(rng));
  }
  for (int i = 0; i < 20; ++i) pts.emplace_back(321.8 + 40 + i, 241.3 - 30); /* stray light */
  const EllipseFit e = fit_ellipse(pts);
  ASSERT_TRUE(e.valid);
  EXPECT_NEAR(e.major, a, 0.02);
  EXPECT_NEAR(e.minor, b, 0.02);
  EXPECT_NEAR(e.center.x(), 321.8, 0.02);
  EXPECT_NEAR(e.center.y(), 241.3, 0.02);
  EXPECT_NEAR(e.angle_deg, 37.0, 1.0);
  EXPECT_EQ(e.inliers, 720);
  EXPECT_LT(e.rms, 0.08);
}

TEST(MirrorAlignment, EllipseOfTheRingTellsTheConeTilt) {
  /* rings of a tilted cone on a plane 200 mm in front of the camera, perpendicular to the
   * optical axis (002 G.0.2), from the scene model's exact truth */
  for (double tilt : {0.0, 1.0, 3.0}) {
    SceneParams p = SceneParams::defaults(SceneKind::Plane);
    p.cone = ConeSensor::pirate_aligned();
    p.cone.phi_deg = tilt;
    p.cone.tx_mm = 1.4; /* a translation keeps the circle */
    p.plane.poses = {PlanePose{200, 0, 0, 0, 0}};
    const Scene scene(p, 640, 480);
    const FrameTruth truth = scene.truth(0, 0.0);
    ASSERT_FALSE(truth.curves.empty());
    std::vector<Eigen::Vector2d> pixels;
    for (const StripeCurve &c : truth.curves)
      for (const StripePoint &s : c.points) pixels.push_back(s.ideal_pixel);
    const EllipseFit e = fit_ellipse(pixels);
    ASSERT_TRUE(e.valid);
    EXPECT_NEAR(tilt_from_ellipse_deg(e, 17.4), tilt, 0.05) << "major " << e.major << " minor " << e.minor;
    if (tilt == 0) {
      EXPECT_NEAR(e.major - e.minor, 0, 1e-3);
    }
  }
}

/* Rings of the cone on planes at the given distances, from the scene's exact truth, with
 * Gaussian noise on the ideal pixels. */
std::vector<RingObservation> synthetic_rings(const ConeSensor &sensor, const std::vector<double> &distances,
                                             double noise_px, uint32_t seed, Intrinsics *k) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_px);
  std::vector<RingObservation> rings;
  for (double d : distances) {
    SceneParams p = SceneParams::defaults(SceneKind::Plane);
    p.cone = sensor;
    p.plane.poses = {PlanePose{d, 0, 0, 0, 0}};
    const Scene scene(p, 640, 480);
    *k = Intrinsics{scene.camera().fx, scene.camera().fy, scene.camera().cx, scene.camera().cy};
    const FrameTruth truth = scene.truth(0, 0.0);
    RingObservation ring;
    ring.distance_mm = d;
    for (const StripeCurve &c : truth.curves)
      for (const StripePoint &s : c.points)
        ring.pixels.push_back(s.ideal_pixel + Eigen::Vector2d(noise(rng), noise(rng)));
    rings.push_back(ring);
  }
  return rings;
}

TEST(ConeCharacterization, RecoversTableIWithItsMisalignment) {
  const ConeSensor truth = ConeSensor::pirate_prototype(); /* phi 1.0, omega 0.1 deg, t 1.4/0.8 */
  Intrinsics k;
  const auto rings = synthetic_rings(truth, {150, 200, 250, 300, 350}, 0.05, 5, &k);
  const ConeCharacterization c = characterize_cone(rings, k);
  EXPECT_NEAR(c.sensor.half_angle_deg, truth.half_angle_deg, 0.02);
  EXPECT_NEAR(c.sensor.tz_mm, truth.tz_mm, 0.2);
  EXPECT_NEAR(c.sensor.phi_deg, truth.phi_deg, 0.05);
  EXPECT_NEAR(c.sensor.omega_deg, truth.omega_deg, 0.05);
  EXPECT_NEAR(c.sensor.tx_mm, truth.tx_mm, 0.2);
  EXPECT_NEAR(c.sensor.ty_mm, truth.ty_mm, 0.2);
  EXPECT_LT(c.rms_mm, 0.05);
  ASSERT_EQ(c.rings.size(), 5u);
  /* the reported uncertainties are of the right size: within 0.5-2x the scatter of the
   * estimates over seeds (a one-sided |err| < 5 sigma would pass an inflated sigma). 12 seeds:
   * the scatter itself is known to ~20 %. */
  {
    const int seeds = 12;
    double tz2 = 0, phi2 = 0, alpha2 = 0, tz_sigma = 0, phi_sigma = 0, alpha_sigma = 0;
    for (uint32_t seed = 100; seed < 100 + seeds; ++seed) {
      Intrinsics ks;
      const ConeCharacterization e = characterize_cone(synthetic_rings(truth, {150, 200, 250, 300, 350}, 0.05, seed, &ks), ks);
      tz2 += std::pow(e.sensor.tz_mm - truth.tz_mm, 2);
      phi2 += std::pow(e.sensor.phi_deg - truth.phi_deg, 2);
      alpha2 += std::pow(e.sensor.half_angle_deg - truth.half_angle_deg, 2);
      tz_sigma += e.tz_sigma_mm / seeds;
      phi_sigma += e.phi_sigma_deg / seeds;
      alpha_sigma += e.half_angle_sigma_deg / seeds;
    }
    const double tz_scatter = std::sqrt(tz2 / seeds), phi_scatter = std::sqrt(phi2 / seeds),
                 alpha_scatter = std::sqrt(alpha2 / seeds);
    std::printf("reported / scatter over %d seeds: t_z %.4f / %.4f mm, phi %.5f / %.5f deg, alpha %.5f / %.5f deg\n",
                seeds, tz_sigma, tz_scatter, phi_sigma, phi_scatter, alpha_sigma, alpha_scatter);
    for (const auto &[what, sigma, scatter] : {std::tuple{"t_z", tz_sigma, tz_scatter},
                                               std::tuple{"phi", phi_sigma, phi_scatter},
                                               std::tuple{"half angle", alpha_sigma, alpha_scatter}}) {
      EXPECT_GE(sigma, 0.5 * scatter) << what;
      EXPECT_LE(sigma, 2.0 * scatter) << what;
    }
  }
  /* the sensor file it writes loads back (atomically written by ConeSensor::save) */
  test::TempDir dir;
  save_model_file(c.sensor, dir.file("sensor.yaml"));
  const ConeSensor back = load_cone_sensor(dir.file("sensor.yaml"));
  EXPECT_EQ(back.half_angle_deg, c.sensor.half_angle_deg);
  EXPECT_EQ(back.tz_mm, c.sensor.tz_mm);
  EXPECT_EQ(back.tx_mm, c.sensor.tx_mm);
  EXPECT_EQ(back.ty_mm, c.sensor.ty_mm);
  EXPECT_EQ(back.phi_deg, c.sensor.phi_deg);
  EXPECT_EQ(back.omega_deg, c.sensor.omega_deg);
}

TEST(ConeCharacterization, NoiseFreeIsExactAndTwoRingsAreEnough) {
  const ConeSensor truth = ConeSensor::pirate_prototype();
  Intrinsics k;
  const ConeCharacterization c = characterize_cone(synthetic_rings(truth, {180, 320}, 0.0, 1, &k), k);
  EXPECT_NEAR(c.sensor.half_angle_deg, truth.half_angle_deg, 1e-4);
  EXPECT_NEAR(c.sensor.tz_mm, truth.tz_mm, 1e-3);
  EXPECT_NEAR(c.sensor.phi_deg, truth.phi_deg, 1e-4);
  EXPECT_NEAR(c.sensor.omega_deg, truth.omega_deg, 1e-4);
  EXPECT_LT(c.rms_mm, 1e-4);
}

TEST(ConeCharacterization, OneRingIsRefused) {
  Intrinsics k;
  const auto rings = synthetic_rings(ConeSensor::pirate_aligned(), {200}, 0.0, 1, &k);
  EXPECT_THROW(characterize_cone(rings, k), std::runtime_error);
}

}  // namespace
