// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* conetriangulate's per-frame kernel (ext/triangulate/cone_kernels.h) against the library:
 * the branch-free exact loop equals ConeSensor::intersect_camera_ray sample by sample, the
 * aligned loop equals 002 eq. 10 (laser3d::triangulate_aligned), the two agree whenever
 * t_x = t_y = 0 (also tilted) and differ by a known amount otherwise; NaN samples, flags,
 * strengths, rectified grids and distorted input; and against points built on the cone by hand
 * (eq. 3-4 written out, each misalignment alone) and the closed form of a translated cone, which
 * share nothing with ConeSensor::rotation()/translation(). */
#include <laser3d/core/numeric.h>
#include <laser3d/geometry/camera_model.h>
#include <laser3d/geometry/cone_model.h>
#include <laser3d/gst/media.h>

#include <gtest/gtest.h>

#include "cone_kernels.h"

#include <cmath>
#include <random>

using namespace laser3d;

namespace {


PolarGrid grid_640x480() {
  PolarGrid g;
  g.center_x = 321.8;
  g.center_y = 241.3;
  g.radius_start = 20;
  g.radius_step = 1.0;
  g.angle_start_deg = 0;
  g.angle_step_deg = 0.5;
  return g;
}

const Intrinsics kCamera{375.5, 375.5, 321.8, 241.3};

/* A profile whose ring sits at image radius r(j) = 200 + 40 sin(3 a_j) px (outside r_p = f tan(alpha) = 117.7 px, inside the frame), some samples NaN. */
std::vector<ProfileSample> make_profile(const PolarGrid &g, int n) {
  std::vector<ProfileSample> p(static_cast<size_t>(n));
  for (int j = 0; j < n; ++j) {
    const double a = g.angle_deg_at(j) * kDeg;
    const double radius = 200 + 40 * std::sin(3 * a);
    p[size_t(j)] = ProfileSample{float((radius - g.radius_start) / g.radius_step), float(10 + j % 7), 2.0f,
                                 j % 3 == 0 ? uint32_t(kFlagInterpolated) : 0u};
    if (j % 50 == 7) p[size_t(j)].position = NAN;
  }
  return p;
}

TEST(ConeKernels, ExactLoopEqualsTheLibraryIntersection) {
  const PolarGrid g = grid_640x480();
  for (const ConeSensor &sensor : {ConeSensor::pirate_aligned(), ConeSensor::pirate_prototype(),
                                   ConeSensor{20.0, -3.0, 2.0, 60.0, -4.0, 6.0}}) {
    const PolarRays rays = PolarRays::build(g, 720, kCamera, 0.0, 0.0);
    const triangulate::ConeTables tables = triangulate::ConeTables::build(rays, sensor);
    const std::vector<ProfileSample> in = make_profile(g, 720);
    std::vector<CloudPoint> out(720);
    triangulate::Scratch scratch;
    const int finite = triangulate::triangulate_profile(tables, triangulate::ConeModelKind::Exact, in.data(),
                                                        out.data(), scratch);
    int expected = 0;
    for (int j = 0; j < 720; ++j) {
      const ProfileSample &s = in[size_t(j)];
      const CloudPoint &p = out[size_t(j)];
      EXPECT_EQ(p.flags, s.flags);
      if (std::isnan(s.position)) {
        EXPECT_TRUE(std::isnan(p.x) && std::isnan(p.y) && std::isnan(p.z));
        EXPECT_EQ(p.strength, 0.0f);
        continue;
      }
      const auto truth = sensor.intersect_camera_ray(rays.ray(j, s.position));
      if (!truth) {
        EXPECT_TRUE(std::isnan(p.x)) << "no intersection in the library: none in the kernel";
        continue;
      }
      ++expected;
      /* float output of mm-sized values: ~1e-5 mm */
      EXPECT_NEAR(p.x, truth->x(), 2e-5 * std::max(1.0, std::abs(truth->x())));
      EXPECT_NEAR(p.y, truth->y(), 2e-5 * std::max(1.0, std::abs(truth->y())));
      EXPECT_NEAR(p.z, truth->z(), 2e-5 * std::max(1.0, std::abs(truth->z())));
      EXPECT_EQ(p.strength, s.strength);
    }
    EXPECT_EQ(finite, expected);
    EXPECT_GT(expected, 600);
  }
}

TEST(ConeKernels, AlignedLoopIsEquation10) {
  const PolarGrid g = grid_640x480();
  const ConeSensor sensor = ConeSensor::pirate_aligned();
  /* polar centre at the principal point: the profile radius is r_c of eq. 8 */
  const PolarRays rays = PolarRays::build(g, 720, kCamera, 0.0, 0.0);
  const triangulate::ConeTables tables = triangulate::ConeTables::build(rays, sensor);
  const std::vector<ProfileSample> in = make_profile(g, 720);
  std::vector<CloudPoint> out(720);
  triangulate::Scratch scratch;
  triangulate::triangulate_profile(tables, triangulate::ConeModelKind::Aligned, in.data(), out.data(), scratch);
  for (int j = 0; j < 720; ++j) {
    if (std::isnan(in[size_t(j)].position)) continue;
    const double r_c = g.radius_at(in[size_t(j)].position);
    const auto eq10 = triangulate_aligned(sensor, r_c, kCamera.fx);
    ASSERT_TRUE(eq10);
    const CloudPoint &p = out[size_t(j)];
    EXPECT_NEAR(p.z, eq10->depth_mm, 2e-5 * eq10->depth_mm);                       /* Z_c */
    EXPECT_NEAR(std::hypot(p.x, p.y), eq10->radius_mm, 2e-5 * eq10->radius_mm);   /* R_c */
    const double a = g.angle_deg_at(j) * kDeg;
    EXPECT_NEAR(std::atan2(p.y, p.x), std::remainder(a, 2 * M_PI), 1e-5);
  }
}

TEST(ConeKernels, AlignedAndExactAgreeUnlessTheApexIsOffTheAxis) {
  const PolarGrid g = grid_640x480();
  const std::vector<ProfileSample> in = make_profile(g, 720);
  auto max_difference = [&](const ConeSensor &sensor) {
    const PolarRays rays = PolarRays::build(g, 720, kCamera, 0.0, 0.0);
    const triangulate::ConeTables tables = triangulate::ConeTables::build(rays, sensor);
    std::vector<CloudPoint> exact(720), aligned(720);
    triangulate::Scratch scratch;
    triangulate::triangulate_profile(tables, triangulate::ConeModelKind::Exact, in.data(), exact.data(), scratch);
    triangulate::triangulate_profile(tables, triangulate::ConeModelKind::Aligned, in.data(), aligned.data(), scratch);
    double worst = 0;
    for (int j = 0; j < 720; ++j) {
      if (std::isnan(exact[size_t(j)].x)) continue;
      worst = std::max(worst, std::sqrt(std::pow(exact[size_t(j)].x - aligned[size_t(j)].x, 2) +
                                        std::pow(exact[size_t(j)].y - aligned[size_t(j)].y, 2) +
                                        std::pow(exact[size_t(j)].z - aligned[size_t(j)].z, 2)));
    }
    return worst;
  };
  ConeSensor tilted = ConeSensor::pirate_aligned();
  tilted.phi_deg = 1.0;
  tilted.omega_deg = 0.1;
  EXPECT_LT(max_difference(ConeSensor::pirate_aligned()), 1e-3);
  EXPECT_LT(max_difference(tilted), 1e-3) << "a tilt alone is a rotation of the rays";
  /* Table I's t_x = 1.4, t_y = 0.8 mm: ignoring them costs millimetres (t / tan(alpha) in depth) */
  const double offset_error = max_difference(ConeSensor::pirate_prototype());
  EXPECT_GT(offset_error, 1.0);
  EXPECT_LT(offset_error, 20.0);
}

TEST(ConeKernels, RectifiedGridGivesTheSamePoints) {
  /* a ring measured in a rectified polar image (polarmap rectify-phi/omega) triangulates to the
   * points of the same pixels measured unrectified */
  const ConeSensor sensor = ConeSensor::pirate_prototype();
  const PolarGrid g = grid_640x480();
  const PolarRays plain = PolarRays::build(g, 720, kCamera, 0.0, 0.0);
  const PolarRays rectified = PolarRays::build(g, 720, kCamera, sensor.phi_deg, sensor.omega_deg);
  const triangulate::ConeTables tables = triangulate::ConeTables::build(rectified, sensor);
  std::vector<ProfileSample> in(720);
  std::vector<Eigen::Vector3d> camera_rays(720);
  const Eigen::Matrix3d r = rectification_rotation(sensor.phi_deg, sensor.omega_deg);
  for (int j = 0; j < 720; ++j) {
    /* an arbitrary camera ray, expressed as a sample of the rectified grid */
    const Eigen::Vector3d d = plain.ray(j, 150.0 + 20 * std::cos(j * 0.02));
    const Eigen::Vector3d dr = r * d;
    const Eigen::Vector2d u(kCamera.fx * dr.x() / dr.z() + kCamera.cx, kCamera.fy * dr.y() / dr.z() + kCamera.cy);
    const double radius = (u - Eigen::Vector2d(g.center_x, g.center_y)).norm();
    const double angle = std::atan2(u.y() - g.center_y, u.x() - g.center_x);
    const int column = int(std::lround(std::fmod(angle / kDeg + 360.0, 360.0) / g.angle_step_deg)) % 720;
    /* use the exact column angle: move the pixel onto it */
    const double a = g.angle_deg_at(column) * kDeg;
    in[size_t(column)] = ProfileSample{float((radius - g.radius_start) / g.radius_step), 1, 1, 0};
    const Eigen::Vector2d on_column(g.center_x + radius * std::cos(a), g.center_y + radius * std::sin(a));
    const Eigen::Vector3d back = r.transpose() * Eigen::Vector3d((on_column.x() - kCamera.cx) / kCamera.fx,
                                                                 (on_column.y() - kCamera.cy) / kCamera.fy, 1.0);
    camera_rays[size_t(column)] = back;
  }
  std::vector<CloudPoint> out(720);
  triangulate::Scratch scratch;
  triangulate::triangulate_profile(tables, triangulate::ConeModelKind::Exact, in.data(), out.data(), scratch);
  int checked = 0;
  for (int j = 0; j < 720; ++j) {
    if (in[size_t(j)].strength == 0) continue;
    const auto truth = sensor.intersect_camera_ray(camera_rays[size_t(j)]);
    ASSERT_TRUE(truth);
    EXPECT_NEAR(out[size_t(j)].x, truth->x(), 1e-3);
    EXPECT_NEAR(out[size_t(j)].y, truth->y(), 1e-3);
    EXPECT_NEAR(out[size_t(j)].z, truth->z(), 1e-3);
    ++checked;
  }
  EXPECT_GT(checked, 600);
}

TEST(ConeKernels, DistortedInputThroughExplicitRays) {
  /* triangulate_rays (distorted-image profiles, rays undistorted by CameraModel) gives the
   * points of the undistorted path for the same physical rays */
  const ConeSensor sensor = ConeSensor::pirate_prototype();
  CameraModel camera = CameraModel::ideal(640, 480, 375.5, 321.8, 241.3);
  camera.dist = {-0.24, 0.06, 0.0005, -0.0004, 0, 0, 0, 0};
  std::vector<ProfileSample> in(360);
  std::vector<Eigen::Vector3d> rays(360);
  for (int j = 0; j < 360; ++j) {
    const double a = j * kDeg;
    const Eigen::Vector2d pixel(321.8 + 160 * std::cos(a), 241.3 + 150 * std::sin(a));
    const auto ray = camera.ray(pixel);
    ASSERT_TRUE(ray);
    rays[size_t(j)] = *ray;
    in[size_t(j)] = ProfileSample{float(j), 5, 1, 0};
  }
  in[17].position = NAN;
  std::vector<CloudPoint> out(360);
  const int finite = triangulate::triangulate_rays(sensor, rays, in.data(), out.data());
  EXPECT_EQ(finite, 359);
  EXPECT_TRUE(std::isnan(out[17].x));
  for (int j = 0; j < 360; ++j) {
    if (j == 17) continue;
    const auto truth = sensor.intersect_camera_ray(rays[size_t(j)]);
    ASSERT_TRUE(truth);
    EXPECT_NEAR(out[size_t(j)].z, truth->z(), 1e-4 * truth->z());
    EXPECT_NEAR(sensor.cone_residual(Eigen::Vector3d(out[size_t(j)].x, out[size_t(j)].y, out[size_t(j)].z)), 0, 1e-4);
  }
}

/* ---- references computed by hand, independent of ConeSensor::rotation()/apex() and of
 * ConeIntersector (issue 17: the renderer, the triangulator and characterize_cone share them) */

/* 002 eq. 3 written out: X_p = R_y(omega) R_x(phi) X_c + t with the elementary rotations as
 * matrices of cosines and sines; its inverse X_c = R^T (X_p - t). */
Eigen::Matrix3d hand_rotation(double phi_deg, double omega_deg) {
  const double p = phi_deg * M_PI / 180, o = omega_deg * M_PI / 180;
  Eigen::Matrix3d rx, ry;
  rx << 1, 0, 0, 0, std::cos(p), -std::sin(p), 0, std::sin(p), std::cos(p);
  ry << std::cos(o), 0, std::sin(o), 0, 1, 0, -std::sin(o), 0, std::cos(o);
  return ry * rx;
}

/* The point of the cone (eq. 4: X_p = h (tan a cos t, tan a sin t, 1)) at height h and angle t,
 * in the camera frame. */
Eigen::Vector3d hand_cone_point(double alpha_deg, double tx, double ty, double tz, double phi_deg,
                                double omega_deg, double theta, double h) {
  const double k = std::tan(alpha_deg * M_PI / 180);
  const Eigen::Vector3d xp(h * k * std::cos(theta), h * k * std::sin(theta), h);
  return hand_rotation(phi_deg, omega_deg).transpose() * (xp - Eigen::Vector3d(tx, ty, tz));
}

TEST(ConeKernels, MisalignedPointsBuiltByHandAreRecovered) {
  /* each misalignment alone, then all together: points built on the cone by eq. 3-4 written out
   * above, their camera rays triangulated by the exact kernels, the same points expected back */
  struct Case {
    double alpha, tx, ty, tz, phi, omega;
  };
  const Case cases[] = {{17.4, 1.4, 0, 76.3, 0, 0},   {17.4, 0, 0.8, 76.3, 0, 0},  {17.4, 0, 0, 76.3, 1.0, 0},
                        {17.4, 0, 0, 76.3, 0, 0.1},   {17.4, 1.4, 0.8, 76.3, 1.0, 0.1},
                        {20.0, -3.0, 2.0, 60.0, -4.0, 6.0}};
  for (const Case &c : cases) {
    SCOPED_TRACE(testing::Message() << "t " << c.tx << "/" << c.ty << " phi " << c.phi << " omega " << c.omega);
    const ConeSensor sensor{c.alpha, c.tx, c.ty, c.tz, c.phi, c.omega};
    std::vector<Eigen::Vector3d> points, rays;
    for (int j = 0; j < 72; ++j) {
      /* h from 150 to 400 mm past the apex: a pipe wall 50-130 mm from the axis */
      const Eigen::Vector3d x = hand_cone_point(c.alpha, c.tx, c.ty, c.tz, c.phi, c.omega, j * 5.0 * M_PI / 180,
                                                150 + 3.5 * j);
      ASSERT_GT(x.z(), 0);
      points.push_back(x);
      rays.push_back(x / x.z()); /* the camera sees it along (x/z, y/z, 1) */
    }
    std::vector<ProfileSample> in(points.size(), ProfileSample{0, 1, 1, 0});
    std::vector<CloudPoint> out(points.size());
    ASSERT_EQ(triangulate::triangulate_rays(sensor, rays, in.data(), out.data()), int(points.size()));
    for (size_t j = 0; j < points.size(); ++j) {
      EXPECT_NEAR(out[j].x, points[j].x(), 1e-5 * points[j].norm()) << j;
      EXPECT_NEAR(out[j].y, points[j].y(), 1e-5 * points[j].norm()) << j;
      EXPECT_NEAR(out[j].z, points[j].z(), 1e-5 * points[j].norm()) << j;
    }
  }
}

TEST(ConeKernels, TranslationAloneByTheClosedForm) {
  /* t = (t_x, 0, t_z), no rotation, a ray d = (u, 0, 1) in the x-z plane: X_p = (s u + t_x, 0,
   * s + t_z) on the +x generator X_p = Z_p tan(alpha) gives s = (t_z tan a - t_x) / (u - tan a),
   * on the -x generator -X_p = Z_p tan(alpha): s = (t_z tan a + t_x) / (-u - tan a). Numbers
   * for 002 Table I (alpha 17.4 deg, t_z 76.3 mm) with t_x 1.4 mm: u = 0.5 gives s = 120.625 mm,
   * i.e. the point (60.31, 0, 120.63) mm; t_x moves the +x side's point inward and the -x
   * side's outward, which is what "t_x" means. */
  const double k = std::tan(17.4 * M_PI / 180);
  const ConeSensor sensor{17.4, 1.4, 0, 76.3, 0, 0};
  const double s_plus = (76.3 * k - 1.4) / (0.5 - k), s_minus = (76.3 * k + 1.4) / (0.5 - k);
  EXPECT_NEAR(s_plus, 120.625, 0.001) << "the hand computation itself";
  const std::vector<Eigen::Vector3d> rays{{0.5, 0, 1}, {-0.5, 0, 1}, {0, 0.5, 1}};
  std::vector<ProfileSample> in(3, ProfileSample{0, 1, 1, 0});
  std::vector<CloudPoint> out(3);
  ASSERT_EQ(triangulate::triangulate_rays(sensor, rays, in.data(), out.data()), 3);
  EXPECT_NEAR(out[0].z, s_plus, 1e-3);
  EXPECT_NEAR(out[0].x, 0.5 * s_plus, 1e-3);
  EXPECT_NEAR(out[1].z, s_minus, 1e-3);
  EXPECT_NEAR(out[1].x, -0.5 * s_minus, 1e-3);
  /* along y: (s u)^2 + t_x^2 = (s + t_z)^2 tan^2 a, the positive root */
  const double a = 0.25 - k * k, b = -2 * 76.3 * k * k, cc = 1.4 * 1.4 - 76.3 * 76.3 * k * k;
  const double s_y = (-b + std::sqrt(b * b - 4 * a * cc)) / (2 * a);
  EXPECT_NEAR(out[2].z, s_y, 1e-3);
  EXPECT_NEAR(out[2].y, 0.5 * s_y, 1e-3);
  EXPECT_NEAR(out[2].x, 0, 1e-9);
}

}  // namespace
