// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* Camera model against OpenCV: projectPoints, undistortPoints and cv::fisheye on random points
 * must agree to 1e-6 px; scaling 1280x960 -> 640x480 keeps every 3D point on the same place of
 * the sensor. */
#include <laser3d/calibration/calib_file.h>
#include <laser3d/calibration/model_files.h>
#include <laser3d/geometry/camera_model.h>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include <random>

#include "test_util.h"

using laser3d::CameraModel;
using laser3d::LensModel;

namespace {

CameraModel webcam(int ncoef) {
  CameraModel m;
  m.width = 1280;
  m.height = 960;
  m.fx = 751.0;
  m.fy = 749.2;
  m.cx = 641.3;
  m.cy = 478.9;
  m.dist = {-0.31, 0.12, 0.0011, -0.0007, -0.021, 0.0, 0.0, 0.0};
  if (ncoef == 8) m.dist = {-0.28, 0.09, 0.0011, -0.0007, -0.015, 0.02, -0.01, 0.004};
  if (ncoef == 4) m.dist[4] = 0;
  m.num_coefficients = ncoef;
  return m;
}

CameraModel fisheye() {
  CameraModel m;
  m.width = 1280;
  m.height = 960;
  m.fx = 420.0;
  m.fy = 421.5;
  m.cx = 639.0;
  m.cy = 481.0;
  m.lens = LensModel::Fisheye;
  m.dist = {-0.013, 0.021, -0.011, 0.0024, 0, 0, 0, 0};
  m.num_coefficients = 4;
  return m;
}

cv::Mat camera_matrix(const CameraModel &m) {
  return (cv::Mat_<double>(3, 3) << m.fx, 0, m.cx, 0, m.fy, m.cy, 0, 0, 1);
}

cv::Mat coefficients(const CameraModel &m) {
  const int n = m.lens == LensModel::Fisheye ? 4 : m.num_coefficients;
  cv::Mat d(1, n, CV_64F);
  for (int i = 0; i < n; ++i) d.at<double>(i) = m.dist[size_t(i)];
  return d;
}

/* Random points in front of the camera whose projections stay inside the image. */
std::vector<cv::Point3d> random_points(const CameraModel &m, int n, double max_angle) {
  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> a(-max_angle, max_angle), depth(100, 3000);
  std::vector<cv::Point3d> pts;
  while (int(pts.size()) < n) {
    const double z = depth(rng);
    const double x = std::tan(a(rng)) * z, y = std::tan(a(rng)) * z * double(m.height) / m.width;
    auto p = m.project({x, y, z});
    if (p && p->x() >= 0 && p->y() >= 0 && p->x() < m.width && p->y() < m.height)
      pts.emplace_back(x, y, z);
  }
  return pts;
}

class PinholeVsOpenCV : public ::testing::TestWithParam<int> {};

TEST_P(PinholeVsOpenCV, ProjectMatchesProjectPoints) {
  const CameraModel m = webcam(GetParam());
  const auto pts = random_points(m, 2000, 0.6);
  std::vector<cv::Point2d> ref;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), camera_matrix(m),
                    coefficients(m), ref);
  double worst = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    const auto p = m.project({pts[i].x, pts[i].y, pts[i].z});
    ASSERT_TRUE(p);
    worst = std::max(worst, std::hypot(p->x() - ref[i].x, p->y() - ref[i].y));
  }
  EXPECT_LT(worst, 1e-6) << "worst projection difference, px";
}

TEST_P(PinholeVsOpenCV, UndistortMatchesUndistortPoints) {
  const CameraModel m = webcam(GetParam());
  const auto pts = random_points(m, 2000, 0.6);
  std::vector<cv::Point2d> pixels;
  for (const auto &q : pts) {
    const auto p = m.project({q.x, q.y, q.z});
    pixels.emplace_back(p->x(), p->y());
  }
  std::vector<cv::Point2d> ref;
  /* OpenCV's default stops after 5 iterations; ask it to converge. */
  cv::undistortPoints(pixels, ref, camera_matrix(m), coefficients(m), cv::noArray(),
                      camera_matrix(m),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-14));
  double worst_cv = 0, worst_truth = 0;
  for (size_t i = 0; i < pixels.size(); ++i) {
    const auto n = m.pixel_to_normalized({pixels[i].x, pixels[i].y});
    ASSERT_TRUE(n);
    const double u = m.fx * n->x() + m.cx, v = m.fy * n->y() + m.cy;
    worst_cv = std::max(worst_cv, std::hypot(u - ref[i].x, v - ref[i].y));
    const double tu = m.fx * pts[i].x / pts[i].z + m.cx, tv = m.fy * pts[i].y / pts[i].z + m.cy;
    worst_truth = std::max(worst_truth, std::hypot(u - tu, v - tv));
  }
  EXPECT_LT(worst_cv, 1e-6) << "against cv::undistortPoints, px";
  EXPECT_LT(worst_truth, 1e-8) << "against the ideal projection of the 3D point, px";
}

INSTANTIATE_TEST_SUITE_P(Coefficients, PinholeVsOpenCV, ::testing::Values(4, 5, 8));

TEST(FisheyeVsOpenCV, ProjectAndUndistort) {
  const CameraModel m = fisheye();
  const auto pts = random_points(m, 2000, 1.1);
  std::vector<cv::Point2d> ref;
  cv::fisheye::projectPoints(pts, ref, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), camera_matrix(m),
                             coefficients(m));
  double worst = 0;
  std::vector<cv::Point2d> pixels;
  for (size_t i = 0; i < pts.size(); ++i) {
    const auto p = m.project({pts[i].x, pts[i].y, pts[i].z});
    ASSERT_TRUE(p);
    worst = std::max(worst, std::hypot(p->x() - ref[i].x, p->y() - ref[i].y));
    pixels.emplace_back(p->x(), p->y());
  }
  EXPECT_LT(worst, 1e-6) << "against cv::fisheye::projectPoints, px";

  std::vector<cv::Point2d> und;
  cv::fisheye::undistortPoints(pixels, und, camera_matrix(m), coefficients(m), cv::noArray(),
                               camera_matrix(m),
                               cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                                200, 1e-15));
  double worst_u = 0;
  for (size_t i = 0; i < pixels.size(); ++i) {
    const auto n = m.pixel_to_normalized({pixels[i].x, pixels[i].y});
    ASSERT_TRUE(n);
    worst_u = std::max(worst_u, std::hypot(m.fx * n->x() + m.cx - und[i].x,
                                           m.fy * n->y() + m.cy - und[i].y));
  }
  EXPECT_LT(worst_u, 1e-6) << "against cv::fisheye::undistortPoints, px";
}

TEST(CameraScaling, HalfResolutionKeepsSensorPositions) {
  /* 002 calibrates at 1280x960 and runs at 640x480 (2x2 binning): a 3D point lands on pixel
   * centre coordinates p_half = (p_full + 0.5) / 2 - 0.5. */
  const CameraModel full = webcam(5);
  const CameraModel half = full.scaled_to(640, 480);
  EXPECT_EQ(half.width, 640);
  EXPECT_EQ(half.height, 480);
  EXPECT_DOUBLE_EQ(half.fx, full.fx / 2);
  EXPECT_DOUBLE_EQ(half.fy, full.fy / 2);
  EXPECT_DOUBLE_EQ(half.cx, (full.cx + 0.5) / 2 - 0.5);
  for (int i = 0; i < 8; ++i) EXPECT_EQ(half.dist[size_t(i)], full.dist[size_t(i)]);
  for (const auto &q : random_points(full, 500, 0.6)) {
    const auto pf = full.project({q.x, q.y, q.z});
    const auto ph = half.project({q.x, q.y, q.z});
    ASSERT_TRUE(pf && ph);
    EXPECT_NEAR(ph->x(), (pf->x() + 0.5) / 2 - 0.5, 1e-9);
    EXPECT_NEAR(ph->y(), (pf->y() + 0.5) / 2 - 0.5, 1e-9);
  }
}

TEST(CameraFile, RoundTripYamlAndXml) {
  laser3d::test::TempDir dir;
  for (const char *name : {"cam.yaml", "cam.xml"}) {
    for (const CameraModel &m : {webcam(5), webcam(8), fisheye()}) {
      laser3d::save_model_file(m, dir.file(name));
      const CameraModel r = laser3d::load_camera_model(dir.file(name));
      EXPECT_EQ(r.width, m.width);
      EXPECT_EQ(r.height, m.height);
      EXPECT_EQ(r.lens, m.lens);
      EXPECT_EQ(r.fx, m.fx) << name;
      EXPECT_EQ(r.fy, m.fy) << name;
      EXPECT_EQ(r.cx, m.cx) << name;
      EXPECT_EQ(r.cy, m.cy) << name;
      EXPECT_EQ(r.num_coefficients, m.num_coefficients) << name;
      for (int i = 0; i < 8; ++i) EXPECT_EQ(r.dist[size_t(i)], m.dist[size_t(i)]) << name;
    }
  }
}

TEST(CameraFile, ReadsOpenCVTutorialOutput) {
  /* Written the way OpenCV's camera_calibration tutorial program writes it. */
  laser3d::test::TempDir dir;
  const std::string path = dir.file("out_camera_data.yml");
  FILE *f = fopen(path.c_str(), "w");
  ASSERT_TRUE(f);
  fputs("%YAML:1.0\n---\ncalibration_time: \"Mon 14 Dec 2026\"\nnr_of_frames: 25\n"
        "image_width: 1280\nimage_height: 960\nboard_width: 9\nboard_height: 6\n"
        "square_size: 25.\nflags: 0\nfisheye_model: 0\n"
        "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
        "   data: [ 751., 0., 641.3, 0., 749.2, 478.9, 0., 0., 1. ]\n"
        "distortion_coefficients: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n"
        "   data: [ -0.31, 0.12, 0.0011, -0.0007, -0.021 ]\n"
        "avg_reprojection_error: 0.21\n", f);
  fclose(f);
  const CameraModel m = laser3d::load_camera_model(path);
  EXPECT_EQ(m.width, 1280);
  EXPECT_DOUBLE_EQ(m.fx, 751.0);
  EXPECT_DOUBLE_EQ(m.dist[4], -0.021);
  EXPECT_EQ(m.num_coefficients, 5);
  EXPECT_EQ(m.lens, LensModel::Pinhole);
}

}  // namespace
