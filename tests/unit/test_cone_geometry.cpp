// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* The cone sensor model (002 eq. 3-10): the exact ray-cone intersection against the aligned
 * closed form of eq. 10, points on the cone satisfy eq. 5, sensor files round-trip; the polar
 * ray map (profile sample -> camera ray, polarmap's rectification undone) and eq. 10 in the
 * projector-oriented frame, which is exact for a tilted cone whose apex is on the axis. */
#include <laser3d/calibration/calib_file.h>
#include <laser3d/calibration/model_files.h>
#include <laser3d/geometry/cone_model.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <random>

#include "test_util.h"

using laser3d::ConeSensor;

namespace {

TEST(ConeModel, ExactIntersectionMatchesEquation10WhenAligned) {
  const ConeSensor s = ConeSensor::pirate_aligned();
  const double f = 375.5;
  for (double r_c = 130; r_c < 330; r_c += 7.3) {
    const auto closed = laser3d::triangulate_aligned(s, r_c, f);
    ASSERT_TRUE(closed);
    for (double theta = 0; theta < 2 * M_PI; theta += 0.7) {
      const Eigen::Vector3d ray(r_c * std::cos(theta) / f, r_c * std::sin(theta) / f, 1.0);
      const auto p = s.intersect_camera_ray(ray);
      ASSERT_TRUE(p);
      EXPECT_NEAR(p->z(), closed->depth_mm, 1e-9);
      EXPECT_NEAR(std::hypot(p->x(), p->y()), closed->radius_mm, 1e-9);
    }
  }
}

TEST(ConeModel, IntersectionLiesOnTheConeWhenMisaligned) {
  const ConeSensor s = ConeSensor::pirate_prototype();
  for (double theta = 0; theta < 2 * M_PI; theta += 0.1) {
    const Eigen::Vector3d ray(0.5 * std::cos(theta), 0.45 * std::sin(theta), 1.0);
    const auto p = s.intersect_camera_ray(ray);
    ASSERT_TRUE(p);
    const Eigen::Vector3d q = s.to_projector(*p);
    EXPECT_NEAR(std::hypot(q.x(), q.y()), q.z() * s.tan_alpha(), 1e-9) << "eq. 5";
    EXPECT_GT(q.z(), 0);
    EXPECT_NEAR(s.cone_residual(*p), 0, 1e-9);
  }
  /* a ray along the cone axis never meets the lit cone */
  EXPECT_FALSE(s.intersect_camera_ray(s.axis()));
}

TEST(ConeModel, GeneratorsStartAtTheApexAndLieOnTheCone) {
  const ConeSensor s = ConeSensor::pirate_prototype();
  for (double theta = 0; theta < 2 * M_PI; theta += 0.3) {
    const Eigen::Vector3d p = s.apex() + 120.0 * s.generator(theta);
    EXPECT_NEAR(s.cone_residual(p), 0, 1e-9);
  }
  EXPECT_LT(s.cone_residual(Eigen::Vector3d::Zero()), 0) << "camera centre inside the cone";
  EXPECT_NEAR(s.apex().z(), -76.3, 0.1);
}

TEST(ConeModel, SensorFileRoundTripAndErrors) {
  laser3d::test::TempDir dir;
  /* every field, each a different value (a swapped key would show) */
  const ConeSensor s{17.43, 1.41, -0.82, 76.31, 1.07, -0.13};
  laser3d::save_model_file(s, dir.file("sensor.yaml"));
  const ConeSensor r = laser3d::load_cone_sensor(dir.file("sensor.yaml"));
  EXPECT_EQ(r.half_angle_deg, s.half_angle_deg);
  EXPECT_EQ(r.tz_mm, s.tz_mm);
  EXPECT_EQ(r.tx_mm, s.tx_mm);
  EXPECT_EQ(r.ty_mm, s.ty_mm);
  EXPECT_EQ(r.phi_deg, s.phi_deg);
  EXPECT_EQ(r.omega_deg, s.omega_deg);
  FILE *f = fopen(dir.file("bad.yaml").c_str(), "w");
  fputs("%YAML:1.0\n---\ncone_half_angle_deg: 17.4\n", f);
  fclose(f);
  try {
    laser3d::load_cone_sensor(dir.file("bad.yaml"));
    ADD_FAILURE() << "missing base distance must fail";
  } catch (const laser3d::CalibrationError &e) {
    EXPECT_EQ(e.key(), "base_distance_tz_mm");
  }
}

TEST(ConeModel, IntersectorAgreesWithTheSensorAndNeverReturnsTheBackNappe) {
  const ConeSensor s = ConeSensor::pirate_prototype();
  const laser3d::ConeIntersector cone(s);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-0.9, 0.9);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d d(u(rng), u(rng), 1.0);
    const auto p = s.intersect_camera_ray(d);
    const auto t = cone.ray_parameter(d);
    ASSERT_EQ(bool(p), bool(t));
    if (!p) continue;
    EXPECT_NEAR((*t * d - *p).norm(), 0, 1e-12);
    EXPECT_GT(s.to_projector(*p).z(), 0) << "forward nappe only";
    /* the first crossing: nothing on the ray before it is on the cone */
    EXPECT_LT(s.cone_residual(0.5 * *p), 0) << "half way the point is still inside the cone";
  }
}

TEST(ConeModel, Equation10InTheProjectorFrameIsExactForATiltedConeOnTheAxis) {
  /* t_x = t_y = 0: rotating the rays by R_c^p makes the sensor aligned (eq. 7) */
  ConeSensor s = ConeSensor::pirate_aligned();
  s.phi_deg = 2.5;
  s.omega_deg = -1.5;
  const Eigen::Matrix3d r = s.rotation();
  for (double theta = 0; theta < 2 * M_PI; theta += 0.05) {
    const Eigen::Vector3d d(0.5 * std::cos(theta), 0.48 * std::sin(theta), 1.0);
    const Eigen::Vector3d a = r * d;
    const double rho = std::hypot(a.x(), a.y()) / a.z();
    const double depth = laser3d::aligned_depth_normalized(rho, s.tan_alpha(), s.tz_mm);
    const Eigen::Vector3d eq10 = (depth / a.z()) * d;
    const auto exact = s.intersect_camera_ray(d);
    ASSERT_TRUE(exact);
    EXPECT_NEAR((eq10 - *exact).norm(), 0, 1e-9);
  }
  /* inside r_p there is no intersection: NaN, as triangulate_aligned's nullopt */
  EXPECT_TRUE(std::isnan(laser3d::aligned_depth_normalized(0.2, s.tan_alpha(), s.tz_mm)));
  EXPECT_FALSE(laser3d::triangulate_aligned(s, 0.2 * 375.5, 375.5));
}

TEST(ConeModel, PolarRaysUndoPolarmapsRectification) {
  /* polarmap: u = c + r (cos a, sin a) is a pixel of the rectified ideal image, d_r = K^-1 (u, 1),
   * and the camera-frame ray is d_c = R^T d_r with R = R_y(omega) R_x(phi) */
  laser3d::PolarGrid grid;
  grid.center_x = 322.0;
  grid.center_y = 240.5;
  grid.radius_start = 100;
  grid.radius_step = 0.75;
  grid.angle_start_deg = -10;
  grid.angle_step_deg = 0.5;
  const laser3d::Intrinsics k{375.5, 376.0, 321.8, 241.3};
  const double phi = 1.0, omega = 0.1;
  const laser3d::PolarRays rays = laser3d::PolarRays::build(grid, 720, k, phi, omega);
  ASSERT_EQ(rays.columns(), 720);
  const Eigen::Matrix3d r = laser3d::rectification_rotation(phi, omega);
  EXPECT_NEAR((r - ConeSensor{17.4, 0, 0, 76.3, phi, omega}.rotation()).norm(), 0, 1e-15)
      << "the sensor's R_c^p convention";
  for (int j : {0, 1, 179, 360, 719}) {
    for (double position : {0.0, 37.25, 255.0}) {
      const Eigen::Vector3d d_c = rays.ray(j, position);
      const Eigen::Vector3d d_r = r * d_c;
      const Eigen::Vector2d u(k.fx * d_r.x() / d_r.z() + k.cx, k.fy * d_r.y() / d_r.z() + k.cy);
      const double a = (grid.angle_start_deg + j * grid.angle_step_deg) * M_PI / 180;
      const double radius = grid.radius_start + position * grid.radius_step;
      EXPECT_NEAR(u.x(), grid.center_x + radius * std::cos(a), 1e-9);
      EXPECT_NEAR(u.y(), grid.center_y + radius * std::sin(a), 1e-9);
      EXPECT_NEAR((rays.ideal_pixel(j, position) - u).norm(), 0, 1e-9);
    }
  }
}

}  // namespace
