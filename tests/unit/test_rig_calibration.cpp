// SPDX-License-Identifier: LGPL-2.1-or-later
/* Rig calibration (rig_calibration.h):
 *  - synthetic: checkerboard views of the synthetic rig (9 x 7 squares of 20 mm, 001's
 *    protocol) rendered with noise; the calibrated poses and intrinsics agree with the true
 *    rig within tolerances derived from the noise (4 times the 1-sigma uncertainty the joint
 *    refinement computes from its residuals and Jacobian, plus the rendering's corner bias), the
 *    RMS is the corner detector's noise, 001's checks pass;
 *  - fisheye lenses (RigCalibrationOptions::camera.lens): corners projected through a rig of
 *    fisheye cameras (the synthetic rig's poses, OpenCV's equidistant model) with 0.15 px of
 *    noise per coordinate; the poses and focal lengths come back within 4 sigma, the RMS is the
 *    noise;
 *  - a corrupted view is rejected and named;
 *  - real photographs: Debian's opencv-doc stereo series (left01..14.jpg, right01..14.jpg) as a
 *    two-camera rig: low reprojection error and a plausible baseline, the left camera's
 *    intrinsics close to OpenCV's own calibration of them (left_intrinsics.yml, required);
 *  - the reported 1-sigma figures the tolerances use match the spread of the estimates over
 *    seeds (projected corners).
 */
#include <laser3d/calibration/calibration.h>
#include <laser3d/calibration/rig_calibration.h>
#include <laser3d/simulation/rig_scene.h>

#include "test_util.h"

#include <opencv2/imgcodecs.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <random>

using namespace laser3d;

namespace {

struct Synthetic {
  Rig truth;
  std::vector<std::vector<CalibrationView>> views;
  std::vector<cv::Size> sizes;
};

/* every second of 001's 27 board positions (14), five cameras, corners found in the rendered images */
const Synthetic &synthetic() {
  static const Synthetic s = [] {
    Synthetic out;
    RigSceneParams p = RigSceneParams::defaults(RigSceneMode::Checkerboard);
    std::vector<RigBoardPose> poses;
    for (size_t i = 0; i < p.board_poses.size(); i += 2) poses.push_back(p.board_poses[i]);
    p.board_poses = poses;
    const RigScene scene(p);
    out.truth = scene.rig();
    const BoardSpec board{p.board_cols, p.board_rows, p.board_square_mm};
    for (int c = 0; c < scene.camera_count(); ++c) {
      std::vector<CalibrationView> camera;
      for (size_t k = 0; k < poses.size(); ++k) {
        const RigView v = scene.render(c, int64_t(k) * p.view_interval_ns);
        const std::vector<uint8_t> g = v.gray8();
        const cv::Mat gray(v.height, v.width, CV_8U, const_cast<uint8_t *>(g.data()));
        CalibrationView view;
        view.name = "cam" + std::to_string(c) + "-" + std::to_string(k);
        if (const auto corners = find_checkerboard(gray, board)) view.corners = *corners;
        camera.push_back(view);
      }
      out.views.push_back(camera);
      out.sizes.emplace_back(p.width, p.height);
    }
    return out;
  }();
  return s;
}

RigCalibrationOptions synthetic_options() {
  RigCalibrationOptions o;
  o.board = BoardSpec{8, 6, 20};
  o.names = {"centre", "left", "right", "top", "bottom"};
  return o;
}

}  // namespace

TEST(RigCalibration, SyntheticRigWithinTheNoise) {
  const Synthetic &s = synthetic();
  for (const auto &camera : s.views)
    for (const CalibrationView &v : camera) ASSERT_EQ(v.corners.size(), 48u) << v.name;
  const RigCalibration cal = calibrate_rig(s.views, s.sizes, synthetic_options());
  EXPECT_EQ(cal.used_views, 14);
  /* the corner detector's noise on these images is ~0.17 px (sensor noise, anti-aliased edges) */
  EXPECT_LT(cal.rms_px, 0.25);
  EXPECT_GT(cal.rms_px, 0.05);
  for (int c = 1; c < 5; ++c) {
    SCOPED_TRACE(c);
    const RigCamera &est = cal.rig.cameras[size_t(c)], &tru = s.truth.cameras[size_t(c)];
    const RigCameraReport &r = cal.cameras[size_t(c)];
    /* tolerance = 4 sigma of the estimate + a floor for the rendering's own corner bias
     * (< 0.015 px on these images, i.e. ~0.01 mm / 0.002 deg at 0.5 m) */
    const Eigen::Vector3d dt = est.translation_mm - tru.translation_mm;
    for (int a = 0; a < 3; ++a) EXPECT_LT(std::abs(dt(a)), 4 * r.translation_sigma_mm(a) + 0.02) << "t axis " << a;
    const Eigen::AngleAxisd dr(est.rotation * tru.rotation.transpose());
    std::printf("camera %d: t error (%.3f, %.3f, %.3f) mm, 1 sigma (%.3f, %.3f, %.3f); rotation error %.3f deg; "
                "f error %.2f px\n",
                c, dt.x(), dt.y(), dt.z(), r.translation_sigma_mm.x(), r.translation_sigma_mm.y(),
                r.translation_sigma_mm.z(), dr.angle() * 180 / M_PI, est.camera.fx - tru.camera.fx);
    EXPECT_LT(dr.angle() * 180 / M_PI, 4 * r.rotation_sigma_deg.norm() + 0.005);
    EXPECT_LT(std::abs(est.camera.fx - tru.camera.fx), 4 * r.focal_sigma_px + 0.05);
    EXPECT_LT(std::abs(est.camera.cx - tru.camera.cx), 4 * r.centre_sigma_px + 0.05);
    EXPECT_LT(std::abs(est.camera.cy - tru.camera.cy), 4 * r.centre_sigma_px + 0.05);
    /* the uncertainties themselves are what 0.17 px corners give: tenths of a mm, < 0.2 deg */
    EXPECT_LT(r.translation_sigma_mm.maxCoeff(), 0.5);
    EXPECT_LT(r.rotation_sigma_deg.maxCoeff(), 0.2);
    /* the baseline is within a fraction of a mm of the truth */
    EXPECT_NEAR(est.centre_mm().norm(), tru.centre_mm().norm(), 0.3);
  }
  /* 001's sanity checks */
  for (const RigCheck &k : check_rig(cal.rig, 75)) {
    EXPECT_TRUE(k.rotation_ok) << k.camera;
    EXPECT_TRUE(k.baseline_ok) << k.camera;
  }
  const std::string report = format_rig_report(cal, 75);
  EXPECT_NE(report.find("PASS"), std::string::npos);
  EXPECT_EQ(report.find("FAIL"), std::string::npos) << report;
}

/* Corners of the default board poses (every second) projected through `truth`'s cameras, with
 * Gaussian noise of `noise_px` per coordinate. */
std::vector<std::vector<CalibrationView>> projected_views(const Rig &truth, double noise_px, uint32_t seed) {
  const BoardSpec board{8, 6, 20};
  const std::vector<cv::Point3f> object = board.object_points();
  const std::vector<RigBoardPose> all = default_board_poses(truth, 640, 480);
  std::vector<RigBoardPose> poses;
  for (size_t i = 0; i < all.size(); i += 2) poses.push_back(all[i]);
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, noise_px);
  std::vector<std::vector<CalibrationView>> views(truth.cameras.size());
  for (size_t c = 0; c < truth.cameras.size(); ++c) {
    const RigCamera &rc = truth.cameras[c];
    for (size_t k = 0; k < poses.size(); ++k) {
      CalibrationView v;
      v.name = "pose" + std::to_string(k);
      const Eigen::Isometry3d board_to_camera = rc.reference_to_camera() * poses[k].board_to_reference();
      for (const cv::Point3f &p : object) {
        const Eigen::Vector3d q(p.x - 0.5 * (board.cols - 1) * board.square_mm,
                                p.y - 0.5 * (board.rows - 1) * board.square_mm, 0);
        const auto px = rc.camera.project(board_to_camera * q);
        if (!px) continue;
        v.corners.emplace_back(float(px->x() + noise(rng)), float(px->y() + noise(rng)));
      }
      views[c].push_back(v);
    }
  }
  return views;
}

TEST(RigCalibration, ReportedSigmasMatchTheSpreadOverSeeds) {
  /* The tolerances of the tests above are multiples of the calibration's own 1-sigma figures;
   * here those figures are held against the spread of the estimates over independent noise
   * draws: every error divided by its reported sigma (4 cameras x 3 axes of t, 4 rotation
   * angles, 5 focal lengths, per seed) must have an RMS within 0.5-2 (1 for an honest sigma; a
   * one-sided |err| < 4 sigma would pass an inflated one). Projected corners with 0.17 px noise
   * (what the corner detector gives on the rendered views), the synthetic rig's cameras. */
  const Rig truth = synthetic_plus_rig();
  const int seeds = 4;
  double t2 = 0, f2 = 0, r2 = 0;
  int nt = 0, nf = 0, nr = 0;
  for (uint32_t seed = 31; seed < 31 + seeds; ++seed) {
    const RigCalibration cal =
        calibrate_rig(projected_views(truth, 0.17, seed), std::vector<cv::Size>(5, cv::Size(640, 480)), synthetic_options());
    for (int c = 0; c < 5; ++c) {
      const RigCamera &est = cal.rig.cameras[size_t(c)], &tru = truth.cameras[size_t(c)];
      const RigCameraReport &r = cal.cameras[size_t(c)];
      f2 += std::pow((est.camera.fx - tru.camera.fx) / r.focal_sigma_px, 2);
      ++nf;
      if (c == 0) continue; /* the reference: its pose is the frame */
      const Eigen::Vector3d dt = est.translation_mm - tru.translation_mm;
      for (int a = 0; a < 3; ++a, ++nt) t2 += std::pow(dt(a) / r.translation_sigma_mm(a), 2);
      /* rotation: the angle of the error against the norm of the per-axis sigmas (the RMS of
       * |error| is that norm for independent axes) */
      const Eigen::AngleAxisd dr(est.rotation * tru.rotation.transpose());
      r2 += std::pow(dr.angle() * 180 / M_PI / r.rotation_sigma_deg.norm(), 2);
      ++nr;
    }
  }
  const double zt = std::sqrt(t2 / nt), zf = std::sqrt(f2 / nf), zr = std::sqrt(r2 / nr);
  std::printf("RMS of error / reported sigma over %d seeds: translation %.2f (%d), focal %.2f (%d), rotation %.2f (%d)\n",
              seeds, zt, nt, zf, nf, zr, nr);
  for (const auto &[what, z] : {std::pair{"translation", zt}, std::pair{"focal length", zf}, std::pair{"rotation", zr}}) {
    EXPECT_GE(z, 0.5) << what << ": the reported sigma is more than twice the spread";
    EXPECT_LE(z, 2.0) << what << ": the reported sigma is less than half the spread";
  }
}

TEST(RigCalibration, FisheyeRigFromProjectedCorners) {
  /* the synthetic rig's poses, every camera a fisheye (equidistant, OpenCV's 4 coefficients) */
  Rig truth = synthetic_plus_rig();
  for (size_t c = 0; c < truth.cameras.size(); ++c) {
    CameraModel &m = truth.cameras[c].camera;
    m.lens = LensModel::Fisheye;
    m.dist = {};
    m.dist[0] = 0.08 - 0.01 * double(c);
    m.dist[1] = -0.02;
    m.dist[2] = 0.01;
    m.num_coefficients = 4;
  }
  const std::vector<std::vector<CalibrationView>> views = projected_views(truth, 0.15, 11);
  const size_t poses = views[0].size();
  ASSERT_GE(poses, 12u);
  for (const auto &camera : views)
    for (const CalibrationView &v : camera) ASSERT_EQ(v.corners.size(), 48u) << v.name << ": every corner in view";
  RigCalibrationOptions o = synthetic_options();
  o.camera.lens = LensModel::Fisheye;
  const RigCalibration cal = calibrate_rig(views, std::vector<cv::Size>(5, cv::Size(640, 480)), o);
  EXPECT_EQ(cal.used_views, int(poses));
  /* the corners' noise: 0.15 px per coordinate is 0.212 px per corner (OpenCV's RMS) */
  EXPECT_GT(cal.rms_px, 0.19);
  EXPECT_LT(cal.rms_px, 0.23) << format_rig_report(cal, 75);
  for (int c = 0; c < 5; ++c) {
    SCOPED_TRACE(c);
    const RigCamera &est = cal.rig.cameras[size_t(c)], &tru = truth.cameras[size_t(c)];
    const RigCameraReport &r = cal.cameras[size_t(c)];
    EXPECT_EQ(est.camera.lens, LensModel::Fisheye);
    EXPECT_LT(std::abs(est.camera.fx - tru.camera.fx), 4 * r.focal_sigma_px + 0.01);
    /* (k1 itself trades against f over this field of view: the poses and f are what is checked) */
    if (c == 0) continue;
    const Eigen::Vector3d dt = est.translation_mm - tru.translation_mm;
    for (int a = 0; a < 3; ++a) EXPECT_LT(std::abs(dt(a)), 4 * r.translation_sigma_mm(a) + 0.005) << "t axis " << a;
    const Eigen::AngleAxisd dr(est.rotation * tru.rotation.transpose());
    EXPECT_LT(dr.angle() * 180 / M_PI, 4 * r.rotation_sigma_deg.norm() + 0.001);
    EXPECT_LT(r.translation_sigma_mm.maxCoeff(), 0.5);
  }
  for (const RigCheck &k : check_rig(cal.rig, 75)) {
    EXPECT_TRUE(k.rotation_ok) << k.camera;
    EXPECT_TRUE(k.baseline_ok) << k.camera;
  }
}

TEST(RigCalibration, CorruptedViewIsRejectedAndNamed) {
  Synthetic s = synthetic();
  /* camera 3's corners of view 5 shifted by a fraction of a square: it cannot agree with the
   * other cameras' view of the same board */
  for (cv::Point2f &p : s.views[3][5].corners) p.x += 1.5f + 0.02f * p.y;
  const RigCalibration cal = calibrate_rig(s.views, s.sizes, synthetic_options());
  EXPECT_FALSE(cal.views[5].used);
  EXPECT_NE(cal.views[5].note.find("rejected"), std::string::npos) << cal.views[5].note;
  EXPECT_EQ(cal.used_views, 13);
  EXPECT_LT(cal.rms_px, 0.25);
  const std::string report = format_rig_report(cal, 75);
  EXPECT_NE(report.find(s.views[0][5].name + ": 5 cameras"), std::string::npos) << report;
}

TEST(RigCalibration, TooFewSharedViewsIsAOneLineError) {
  Synthetic s = synthetic();
  for (size_t v = 3; v < s.views[2].size(); ++v) s.views[2][v].corners.clear();
  try {
    calibrate_rig(s.views, s.sizes, synthetic_options());
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error &e) {
    EXPECT_NE(std::string(e.what()).find("camera 2"), std::string::npos) << e.what();
  }
}

TEST(RigCalibration, OpencvDocStereoPairAsATwoCameraRig) {
  const std::string dir = "/usr/share/doc/opencv-doc/examples/data";
  /* opencv-doc is one of setup.sh's test packages: its absence is a failure, not a skip */
  ASSERT_TRUE(test::file_exists(dir + "/left01.jpg") && test::file_exists(dir + "/right01.jpg"))
      << "Debian's opencv-doc package is not installed (" << dir << "/left01.jpg): ./setup.sh deps";
  const BoardSpec board{9, 6, 25};
  std::vector<std::vector<CalibrationView>> views(2);
  std::vector<cv::Size> sizes(2);
  for (int k = 1; k <= 14; ++k) {
    char left[32], right[32];
    std::snprintf(left, sizeof left, "/left%02d.jpg", k);
    std::snprintf(right, sizeof right, "/right%02d.jpg", k);
    if (!test::file_exists(dir + left)) continue; /* the series has no number 10 */
    for (int c = 0; c < 2; ++c) {
      const std::string path = dir + (c == 0 ? left : right);
      const cv::Mat gray = cv::imread(path, cv::IMREAD_GRAYSCALE);
      ASSERT_FALSE(gray.empty()) << path;
      sizes[size_t(c)] = gray.size();
      CalibrationView v;
      v.name = path.substr(path.rfind('/') + 1);
      if (const auto corners = find_checkerboard(gray, board)) v.corners = *corners;
      views[size_t(c)].push_back(v);
    }
  }
  ASSERT_EQ(views[0].size(), 13u);
  RigCalibrationOptions o;
  o.board = board;
  const RigCalibration cal = calibrate_rig(views, sizes, o);
  EXPECT_GE(cal.used_views, 12);
  EXPECT_LT(cal.rms_px, 0.3); /* measured 0.195 px */
  /* a side-by-side pair: the right camera ~3.3 squares to the side, hardly turned */
  const Eigen::Vector3d centre = cal.rig.cameras[1].centre_mm();
  const double squares = centre.norm() / board.square_mm;
  EXPECT_GT(squares, 3.0);
  EXPECT_LT(squares, 3.7);
  EXPECT_GT(std::abs(centre.x()), 0.98 * centre.norm()); /* along x */
  EXPECT_TRUE(check_rig(cal.rig, 0)[0].rotation_ok);
  EXPECT_LT(Eigen::AngleAxisd(cal.rig.cameras[1].rotation).angle() * 180 / M_PI, 2.0);
  /* the left camera against OpenCV's own calibration of the same photographs (opencv-doc's
   * left_intrinsics.yml, the calibration sample's output): required, not skipped when absent */
  ASSERT_TRUE(test::file_exists(dir + "/left_intrinsics.yml")) << dir << "/left_intrinsics.yml";
  cv::FileStorage fs(dir + "/left_intrinsics.yml", cv::FileStorage::READ);
  cv::Mat k;
  fs["camera_matrix"] >> k;
  ASSERT_EQ(k.rows, 3) << "left_intrinsics.yml has no 3x3 camera_matrix";
  ASSERT_EQ(k.cols, 3) << "left_intrinsics.yml has no 3x3 camera_matrix";
  EXPECT_NEAR(cal.rig.cameras[0].camera.fx, k.at<double>(0, 0), 0.01 * k.at<double>(0, 0));
  EXPECT_NEAR(cal.rig.cameras[0].camera.cx, k.at<double>(0, 2), 5);
  EXPECT_NEAR(cal.rig.cameras[0].camera.cy, k.at<double>(1, 2), 5);
}
