/* Line-scanner calibration (line_calibration.h) on analytic data from a known rig
 * (tests/common/line_rig.h): the polynomial method of 000 section 3.1 recovers heights and
 * positions; the laser plane comes back from checkerboard views and from slabs of known height;
 * the world frame from a board on the belt and a translated board; robust fits reject
 * outliers; bad inputs get one-line reasons. */
#include <laser3d/calibration/line_calibration.h>
#include <laser3d/core/numeric.h>
#include <laser3d/geometry/line_models.h>
#include <laser3d/simulation/calibration_slabs.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "line_rig.h"
#include "test_util.h"

using namespace laser3d;
using laser3d::test::LineRig;

namespace {


/* Profiles of slabs of the given heights spanning |x| <= half_width, plus empty-belt frames;
 * positions with Gaussian noise (px). The strength is what a renderer and a stripe detector
 * give at a slab end: the fraction of the pixel the lit top covers (samples under a quarter
 * are not detected), full strength elsewhere. */
struct SlabFrames {
  std::vector<std::vector<float>> positions;
  std::vector<std::vector<float>> strengths;
};
SlabFrames slab_frames(const LineRig &rig, const std::vector<double> &heights, double half_width,
                       double noise_px, unsigned seed, int repeats = 3) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_px);
  SlabFrames out;
  std::vector<double> all = heights;
  all.insert(all.begin(), 0.0); /* the empty belt first */
  for (double h : all) {
    std::vector<Eigen::Vector3d> truth;
    const std::vector<float> clean =
        rig.profile([&](double x) { return std::abs(x) <= half_width ? h : 0.0; }, &truth);
    /* raw along coordinates of the top's two ends */
    const double end_a = rig.project(Eigen::Vector3d(-half_width, 0, h)).value()
                             .dot(rig.geometry == ProfileGeometry::Rows ? Eigen::Vector2d(0, 1)
                                                                        : Eigen::Vector2d(1, 0));
    const double end_b = rig.project(Eigen::Vector3d(half_width, 0, h)).value()
                             .dot(rig.geometry == ProfileGeometry::Rows ? Eigen::Vector2d(0, 1)
                                                                        : Eigen::Vector2d(1, 0));
    const double lo = std::min(end_a, end_b), hi = std::max(end_a, end_b);
    /* the top's stripe continued past its ends, for the partly covered end pixels */
    const std::vector<float> top = rig.profile([&](double) { return h; });
    std::vector<float> strength(clean.size(), 120.0f);
    std::vector<float> positions = clean;
    for (size_t i = 0; i < clean.size() && h > 0; ++i) {
      const double coverage =
          std::clamp(std::min(double(i) + 0.5 - lo, hi - (double(i) - 0.5)), 0.0, 1.0);
      const bool on_top = std::isfinite(clean[i]) && std::abs(truth[i].z() - h) < 1e-6;
      if (coverage >= 1.0 || (!on_top && coverage <= 0.0)) continue;
      if (coverage < 0.25) {
        if (on_top) positions[i] = NAN;
        continue;
      }
      positions[i] = top[i];
      strength[i] = float(120.0 * coverage);
    }
    for (int k = 0; k < repeats; ++k) {
      std::vector<float> p = positions;
      for (float &v : p)
        if (std::isfinite(v)) v = float(v + noise(rng));
      out.positions.push_back(p);
      out.strengths.push_back(strength);
    }
  }
  return out;
}

std::vector<CalibrationProfile> calibration_profiles(const SlabFrames &frames, const LineRig &rig,
                                                     bool undistort) {
  std::vector<CalibrationProfile> out;
  for (size_t f = 0; f < frames.positions.size(); ++f)
    out.push_back(make_calibration_profile(frames.positions[f], frames.strengths[f], rig.geometry,
                                           undistort ? &rig.camera : nullptr));
  return out;
}

/* The model's world point of a true sheet point (projected with distortion). */
std::optional<Eigen::Vector3d> model_point(const LineModel &model, const LineRig &rig,
                                           const Eigen::Vector3d &p) {
  const auto px = rig.project(p);
  if (!px) return std::nullopt;
  return model.world_point(*px, rig.geometry, false);
}

}  // namespace

TEST(LineCalibration, FitPolynomial) {
  std::vector<double> x, y;
  for (int i = -50; i <= 50; ++i) {
    x.push_back(3.0 * i);
    y.push_back(0.5 - 0.02 * 3 * i + 1e-4 * 9 * i * i + 3e-7 * 27 * i * i * i);
  }
  const auto c = fit_polynomial(x, y, 3);
  ASSERT_EQ(c.size(), 4u);
  EXPECT_NEAR(c[0], 0.5, 1e-9);
  EXPECT_NEAR(c[1], -0.02, 1e-11);
  EXPECT_NEAR(c[2], 1e-4, 1e-13);
  EXPECT_NEAR(c[3], 3e-7, 1e-15);
  /* weights: a zero-weight outlier changes nothing */
  x.push_back(10.0);
  y.push_back(1000.0);
  std::vector<double> w(x.size(), 1.0);
  w.back() = 0.0;
  EXPECT_NEAR(fit_polynomial(x, y, 3, w)[1], -0.02, 1e-11);
  EXPECT_THROW(fit_polynomial({1, 1, 1}, {1, 2, 3}, 2), std::invalid_argument);
}

TEST(LineCalibration, FlatRuns) {
  AlongAcross p(100, Eigen::Vector2d(NAN, NAN));
  for (int i = 0; i < 30; ++i) p[size_t(i)] = Eigen::Vector2d(i, 200 + 0.01 * i);
  for (int i = 33; i < 60; ++i) p[size_t(i)] = Eigen::Vector2d(i, 180);  /* a step up */
  p[45] = Eigen::Vector2d(NAN, NAN);                                    /* a 1-sample gap */
  for (int i = 60; i < 70; ++i) p[size_t(i)] = Eigen::Vector2d(i, 180 - 3.0 * (i - 59)); /* wall */
  for (int i = 70; i < 100; ++i) p[size_t(i)] = Eigen::Vector2d(i, 150 + 1.2 * std::sin(i)); /* rough */
  const auto runs = find_flat_runs(p);
  ASSERT_EQ(runs.size(), 2u) << "the wall is too steep, the rough part too rough";
  EXPECT_EQ(runs[0].first, 0);
  EXPECT_EQ(runs[0].last, 29);
  EXPECT_NEAR(runs[0].b, 0.01, 1e-9);
  EXPECT_EQ(runs[1].first, 33);
  EXPECT_EQ(runs[1].last, 59);
  EXPECT_NEAR(runs[1].across_at(50), 180, 1e-9);
}

TEST(LineCalibration, PolynomialMethodOf000) {
  /* 000 section 3.1 with its quadratic, on undistorted profiles of a pitched camera: the fit
   * reproduces the slab heights and edges, and the model measures the sheet within the
   * calibrated volume (0..60 mm, |x| <= 100 mm) to a few tenths of a millimetre */
  for (auto geometry : {ProfileGeometry::Columns, ProfileGeometry::Rows}) {
    const LineRig rig = LineRig::conveyor(geometry);
    const std::vector<double> heights{10, 25, 40, 60};
    const SlabFrames frames = slab_frames(rig, heights, 100.0, 0.05, 7);
    std::vector<CalibrationSlab> slabs;
    for (double h : heights) slabs.push_back({h, -100, 100});
    for (int degree : {2, 3}) {
      PolyCalibrationOptions options;
      options.degree = degree;
      /* eq. 2's reference point: the principal point of the undistorted image */
      options.reference_along_px =
          geometry == ProfileGeometry::Rows ? rig.camera.cy : rig.camera.cx;
      const PolyCalibration c = calibrate_polynomial(calibration_profiles(frames, rig, true), slabs,
                                                     geometry, rig.camera.width, rig.camera.height,
                                                     true, options);
      ASSERT_EQ(c.levels.size(), 5u);
      EXPECT_EQ(c.levels[0].height_mm, 0.0);
      EXPECT_EQ(c.levels[4].height_mm, 60.0);
      for (size_t l = 1; l < c.levels.size(); ++l) EXPECT_EQ(c.levels[l].edges, 6) << l;
      LineModel model;
      model.kind = LineModelKind::Polynomial;
      model.polynomial = c.model;
      model.camera = rig.camera;
      double worst_z = 0, worst_x = 0;
      for (double z = 0; z <= 60; z += 5)
        for (double x = -100; x <= 100; x += 10) {
          const auto p = model_point(model, rig, Eigen::Vector3d(x, 0, z));
          ASSERT_TRUE(p.has_value()) << x << " " << z;
          worst_z = std::max(worst_z, std::abs(p->z() - z));
          worst_x = std::max(worst_x, std::abs(p->x() - x));
          EXPECT_EQ(p->y(), 0.0);
        }
      std::printf("%s degree %d: height RMS %.3f mm, edge RMS %.3f mm; over the volume worst "
                  "|dz| %.3f mm, |dx| %.3f mm\n",
                  to_string(geometry), degree, c.height_rms_mm, c.edge_rms_mm, worst_z, worst_x);
      /* the quadratic's own approximation error on this geometry is ~0.1 mm; the cubic's far
       * less; the edges are located to a fraction of a pixel */
      EXPECT_LT(worst_z, degree == 2 ? 0.3 : 0.1);
      EXPECT_LT(worst_x, 0.5);
      EXPECT_LT(c.height_rms_mm, degree == 2 ? 0.2 : 0.05);
      EXPECT_LT(c.edge_rms_mm, 0.4);
    }
  }
}

TEST(LineCalibration, PolynomialRefusals) {
  const LineRig rig = LineRig::conveyor();
  const SlabFrames frames = slab_frames(rig, {10, 25}, 100.0, 0.05, 8, 1);
  const auto profiles = calibration_profiles(frames, rig, true);
  /* three heights listed, two seen */
  try {
    calibrate_polynomial(profiles, {{10, -100, 100}, {25, -100, 100}, {40, -100, 100}},
                         rig.geometry, 640, 480, true);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error &e) {
    EXPECT_NE(std::string(e.what()).find("found 2 surface level"), std::string::npos) << e.what();
  }
  /* a cubic needs four levels */
  PolyCalibrationOptions cubic;
  cubic.degree = 3;
  EXPECT_THROW(calibrate_polynomial(profiles, {{10, -100, 100}, {25, -100, 100}}, rig.geometry,
                                    640, 480, true, cubic),
               std::runtime_error);
  /* the built-in slab set is the laserscenesrc preset */
  const auto preset = load_calibration_slabs("");
  ASSERT_EQ(preset.size(), 4u);
  EXPECT_EQ(preset[0].height_mm, 10.0);
  EXPECT_EQ(preset[0].x_min_mm, -150.0);
  EXPECT_EQ(preset[3].height_mm, 60.0);
}

TEST(LineCalibration, RansacPlane) {
  std::mt19937 rng(2);
  std::normal_distribution<double> noise(0.0, 0.02);
  std::uniform_real_distribution<double> u(-50, 50), outlier(-20, 20);
  const Eigen::Vector3d n = Eigen::Vector3d(0.1, -0.7, 0.7).normalized();
  const double d = 150;
  const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 900; ++i) points.push_back(d * n + u(rng) * e1 + u(rng) * e2 + noise(rng) * n);
  for (int i = 0; i < 100; ++i) points.push_back(d * n + u(rng) * e1 + u(rng) * e2 + (3 + std::abs(outlier(rng))) * n);
  const PlaneFit fit = fit_plane_ransac(points);
  EXPECT_LT(std::acos(std::min(1.0, fit.normal.dot(n))), 1e-3);
  EXPECT_NEAR(fit.distance, d, 0.01);
  EXPECT_NEAR(fit.rms, 0.02, 0.005);
  EXPECT_EQ(fit.inliers, 900) << "every outlier rejected, every inlier kept";
  EXPECT_THROW(fit_plane_ransac({points[0], points[1]}), std::runtime_error);
}

namespace {

/* A board pose (board -> camera) whose centre sits at world point `centre`, tilted by
 * (tilt_x, tilt_y) from lying flat, turned by `yaw` about the board normal. */
Eigen::Isometry3d board_on(const LineRig &rig, const BoardSpec &board, const Eigen::Vector3d &centre,
                           double tilt_x_deg, double tilt_y_deg, double yaw_deg) {
  Eigen::Isometry3d board_to_world = Eigen::Isometry3d::Identity();
  /* flat on the belt, face up: board z = world -z would face down; the board's z points into
   * the board (OpenCV), so lying face up means board z = world -z */
  Eigen::Matrix3d flat;
  flat << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  board_to_world.linear() = (Eigen::AngleAxisd(tilt_x_deg * kDeg, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(tilt_y_deg * kDeg, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(yaw_deg * kDeg, Eigen::Vector3d::UnitZ()))
                                .toRotationMatrix() *
                            flat;
  board_to_world.translation() = centre - board_to_world.linear() * board_centre(board);
  return rig.camera_to_world.inverse() * board_to_world;
}

std::vector<cv::Point2f> project_corners(const LineRig &rig, const BoardSpec &board,
                                         const Eigen::Isometry3d &pose, std::mt19937 &rng) {
  std::normal_distribution<double> noise(0.0, 0.02);
  std::vector<cv::Point2f> corners;
  for (const cv::Point3f &o : board.object_points()) {
    const auto px = rig.camera.project(pose * Eigen::Vector3d(o.x, o.y, 0));
    corners.emplace_back(float(px->x() + noise(rng)), float(px->y() + noise(rng)));
  }
  return corners;
}

/* Pixels of the laser line on a board: the sheet y = 0 cut with the board plane. */
std::vector<Eigen::Vector2d> laser_on_board(const LineRig &rig, const BoardSpec &board,
                                            const Eigen::Isometry3d &pose, std::mt19937 &rng) {
  std::normal_distribution<double> noise(0.0, 0.05);
  std::vector<Eigen::Vector2d> pixels;
  const Eigen::Isometry3d board_to_world = rig.camera_to_world * pose;
  /* board points q (z = 0) with world y = 0: a line in board coordinates */
  const double w = (board.cols + 1) * board.square_mm, h = (board.rows + 1) * board.square_mm;
  for (double qx = -board.square_mm; qx <= w; qx += 0.5) {
    /* solve world y(qx, qy) = 0 for qy (y is affine in qy) */
    const double y0 = (board_to_world * Eigen::Vector3d(qx, 0, 0)).y();
    const double y1 = (board_to_world * Eigen::Vector3d(qx, 1, 0)).y();
    if (std::abs(y1 - y0) < 1e-9) continue;
    const double qy = -y0 / (y1 - y0);
    if (qy < -board.square_mm || qy > h) continue;
    const auto px = rig.camera.project(pose * Eigen::Vector3d(qx, qy, 0));
    if (px) pixels.push_back(*px + Eigen::Vector2d(noise(rng), noise(rng)));
  }
  return pixels;
}

}  // namespace

TEST(LineCalibration, LaserPlaneFromCheckerboards) {
  const LineRig rig = LineRig::conveyor();
  const LaserPlaneModel truth = rig.plane_model();
  BoardSpec board;
  board.cols = 9;
  board.rows = 6;
  board.square_mm = 15;
  std::mt19937 rng(4);
  std::vector<BoardView> views;
  const double tilts[][3] = {{0, 0, 0}, {25, 0, 10}, {-20, 10, -5}, {10, -15, 30}, {40, 5, 0}};
  const double heights[] = {0, 20, 45, 30, 60};
  for (int v = 0; v < 5; ++v) {
    const auto pose = board_on(rig, board, Eigen::Vector3d(5 * v - 10, 0, heights[v]), tilts[v][0],
                               tilts[v][1], tilts[v][2]);
    views.push_back({"view" + std::to_string(v), project_corners(rig, board, pose, rng),
                     laser_on_board(rig, board, pose, rng)});
  }
  views.push_back({"no board", {}, {}});
  const LaserPlaneCalibration c = calibrate_laser_plane(rig.camera, board, views);
  ASSERT_EQ(c.views.size(), 6u);
  EXPECT_FALSE(c.views[5].used);
  for (int v = 0; v < 5; ++v) {
    EXPECT_TRUE(c.views[size_t(v)].used) << v;
    EXPECT_LT(c.views[size_t(v)].pnp_rms_px, 0.05) << v;
  }
  const double angle = std::acos(std::min(1.0, std::abs(c.plane.normal.dot(truth.normal)))) / kDeg;
  const double d = c.plane.normal.dot(truth.normal) > 0 ? c.plane.distance : -c.plane.distance;
  std::printf("laser plane: %d points, RMS %.4f mm, normal off by %.4f deg, distance off by %.4f "
              "mm\n",
              c.plane.inliers, c.plane.rms, angle, d - truth.distance_mm);
  EXPECT_LT(angle, 0.02);
  /* The plane's distance scatters with the simulated noise: sigma 0.034 mm over seeds 1-30 of
   * this rig (mean -0.001 mm, extremes -0.062 / +0.097 mm), and one RANSAC inlier more or less
   * moves it by ~0.09 mm (x86-64 -0.038 mm with 1291 points, arm64 +0.050 mm with 1290: the same
   * seed, other rounding). 0.15 mm is 4.4 sigma: a bias would still fail it. */
  EXPECT_NEAR(d, truth.distance_mm, 0.15);
  EXPECT_LT(c.plane.rms, 0.05);
  /* one view only: refused */
  EXPECT_THROW(calibrate_laser_plane(rig.camera, board, {views[0]}), std::runtime_error);
}

TEST(LineCalibration, WorldFrameFromBoards) {
  const LineRig rig = LineRig::conveyor();
  BoardSpec board;
  board.square_mm = 15;
  std::mt19937 rng(5);
  WorldFrameInput in;
  in.board = board;
  const Eigen::Vector3d centre(10, 20, 0);
  in.floor_board_centre_world = centre;
  const auto floor = board_on(rig, board, centre, 0, 0, 17);
  in.floor_board_to_camera = *board_pose(rig.camera, board, project_corners(rig, board, floor, rng));
  for (int k = 0; k < 4; ++k) {
    const auto pose = board_on(rig, board, centre + Eigen::Vector3d(0, 10.0 * k, 0), 0, 0, 17);
    in.motion_board_to_camera.push_back(*board_pose(rig.camera, board, project_corners(rig, board, pose, rng)));
    in.motion_travel_mm.push_back(10.0 * k);
  }
  const WorldFrame w = calibrate_world_frame(in);
  EXPECT_TRUE(w.motion_from_board);
  EXPECT_NEAR(w.travel_scale, 1.0, 2e-3);
  EXPECT_LT(w.motion_rms_mm, 0.05);
  const Eigen::Matrix3d dr = w.camera_to_world.linear() * rig.camera_to_world.linear().transpose();
  EXPECT_LT(Eigen::AngleAxisd(dr).angle() / kDeg, 0.05);
  EXPECT_LT((w.camera_to_world.translation() - rig.camera_to_world.translation()).norm(), 0.2);

  /* without motion views: the laser sheet's normal gives y */
  in.motion_board_to_camera.clear();
  in.sheet_normal_camera = -rig.plane_model().normal; /* either sign */
  const WorldFrame s = calibrate_world_frame(in);
  EXPECT_FALSE(s.motion_from_board);
  EXPECT_NEAR(s.sheet_tilt_deg, 0.0, 1e-6);
  const Eigen::Matrix3d ds = s.camera_to_world.linear() * rig.camera_to_world.linear().transpose();
  EXPECT_LT(Eigen::AngleAxisd(ds).angle() / kDeg, 0.05);
  in.sheet_normal_camera.reset();
  EXPECT_THROW(calibrate_world_frame(in), std::runtime_error);
}

TEST(LineCalibration, LaserPlaneFromSlabHeights) {
  /* method 3: the slab profiles of the polynomial calibration and the camera pose give the
   * sheet; the plane model then agrees with the true one */
  const LineRig rig = LineRig::conveyor();
  const SlabFrames frames = slab_frames(rig, {10, 25, 40, 60}, 100.0, 0.05, 9, 2);
  std::vector<CalibrationSlab> slabs;
  for (double h : {10.0, 25.0, 40.0, 60.0}) slabs.push_back({h, -100, 100});
  const auto levels = slab_level_pixels(frames.positions, rig.geometry, rig.camera, slabs);
  ASSERT_EQ(levels.size(), 5u);
  EXPECT_EQ(levels[2].height_mm, 25.0);
  const LaserPlaneCalibration c = calibrate_plane_from_heights(rig.camera, rig.camera_to_world, levels);
  const LaserPlaneModel truth = rig.plane_model();
  const double angle = std::acos(std::min(1.0, std::abs(c.plane.normal.dot(truth.normal)))) / kDeg;
  EXPECT_LT(angle, 0.05);
  EXPECT_LT(c.plane.rms, 0.1);
  /* the plane model built from it measures the sheet */
  LineModel model;
  model.kind = LineModelKind::Plane;
  model.plane.normal = c.plane.normal;
  model.plane.distance_mm = c.plane.distance;
  model.plane.set_camera_to_world(rig.camera_to_world);
  model.camera = rig.camera;
  double worst = 0;
  for (double z = 0; z <= 60; z += 10)
    for (double x = -100; x <= 100; x += 20) {
      const auto p = model_point(model, rig, Eigen::Vector3d(x, 0, z));
      ASSERT_TRUE(p.has_value());
      worst = std::max(worst, (*p - Eigen::Vector3d(x, 0, z)).norm());
    }
  EXPECT_LT(worst, 0.1);
}
