// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "cone_model.h"

#include <laser3d/core/numeric.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

namespace laser3d {

ConeSensor ConeSensor::pirate_aligned() { return ConeSensor{}; }

ConeSensor ConeSensor::pirate_prototype() {
  ConeSensor s;
  s.phi_deg = 1.0;
  s.omega_deg = 0.1;
  s.tx_mm = 1.4;
  s.ty_mm = 0.8;
  return s;
}

Eigen::Matrix3d ConeSensor::rotation() const {
  return (Eigen::AngleAxisd(omega_deg * kDeg, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(phi_deg * kDeg, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d ConeSensor::translation() const { return {tx_mm, ty_mm, tz_mm}; }

Eigen::Vector3d ConeSensor::apex() const { return -(rotation().transpose() * translation()); }

Eigen::Vector3d ConeSensor::axis() const { return rotation().transpose().col(2); }

bool ConeSensor::aligned(double tolerance) const {
  return std::abs(tx_mm) <= tolerance && std::abs(ty_mm) <= tolerance &&
         std::abs(phi_deg) <= tolerance && std::abs(omega_deg) <= tolerance;
}

double ConeSensor::tan_alpha() const { return std::tan(half_angle_deg * kDeg); }

Eigen::Vector3d ConeSensor::generator(double theta) const {
  const double t = tan_alpha();
  return (rotation().transpose() * Eigen::Vector3d(t * std::cos(theta), t * std::sin(theta), 1.0))
      .normalized();
}

Eigen::Vector3d ConeSensor::to_projector(const Eigen::Vector3d &x) const {
  return rotation() * x + translation();
}

double ConeSensor::cone_residual(const Eigen::Vector3d &x) const {
  const Eigen::Vector3d p = to_projector(x);
  /* distance from the axis minus the cone radius at that height; behind the apex counts as
   * outside */
  const double radial = std::hypot(p.x(), p.y());
  if (p.z() <= 0) return radial - p.z() * tan_alpha() + 1e-300;
  return radial - p.z() * tan_alpha();
}

ConeIntersector::ConeIntersector(const ConeSensor &sensor)
    : rotation_(sensor.rotation()),
      translation_(sensor.translation()),
      tan2_alpha_(sensor.tan_alpha() * sensor.tan_alpha()) {}

std::optional<double> ConeIntersector::ray_parameter(const Eigen::Vector3d &d) const {
  /* P_p(s) = s a + b with a = R d, b = t; eq. 5 becomes A s^2 + 2 B s + C = 0. */
  const Eigen::Vector3d a = rotation_ * d, &b = translation_;
  const double k = tan2_alpha_;
  const double A = a.x() * a.x() + a.y() * a.y() - k * a.z() * a.z();
  const double B = a.x() * b.x() + a.y() * b.y() - k * a.z() * b.z();
  const double C = b.x() * b.x() + b.y() * b.y() - k * b.z() * b.z();
  double roots[2];
  int n = 0;
  const double scale = std::max({std::abs(A), std::abs(B), std::abs(C), 1e-300});
  if (std::abs(A) <= 1e-14 * scale) {
    if (B != 0) roots[n++] = -C / (2 * B);
  } else {
    const double disc = B * B - A * C;
    if (disc < 0) return std::nullopt;
    /* numerically stable pair */
    const double q = -(B + std::copysign(std::sqrt(disc), B));
    roots[n++] = q / A;
    if (q != 0) roots[n++] = C / q;
  }
  std::optional<double> best;
  for (int i = 0; i < n; ++i) {
    const double s = roots[i];
    if (!(s > 0)) continue;
    if ((s * a + b).z() <= 0) continue; /* the backward nappe is not lit */
    if (!best || s < *best) best = s;
  }
  return best;
}

std::optional<Eigen::Vector3d> ConeSensor::intersect_camera_ray(const Eigen::Vector3d &d) const {
  const auto s = ConeIntersector(*this).ray_parameter(d);
  if (!s) return std::nullopt;
  return Eigen::Vector3d(*s * d);
}

Eigen::Matrix3d rectification_rotation(double phi_deg, double omega_deg) {
  return (Eigen::AngleAxisd(omega_deg * kDeg, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(phi_deg * kDeg, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

PolarRays PolarRays::build(const PolarGrid &grid, int columns, const Intrinsics &k,
                           double rectify_phi_deg, double rectify_omega_deg) {
  PolarRays rays;
  rays.grid = grid;
  rays.intrinsics = k;
  rays.rectify_phi_deg = rectify_phi_deg;
  rays.rectify_omega_deg = rectify_omega_deg;
  const Eigen::Matrix3d undo = rectification_rotation(rectify_phi_deg, rectify_omega_deg).transpose();
  const Eigen::Vector3d centre_ray((grid.center_x - k.cx) / k.fx, (grid.center_y - k.cy) / k.fy, 1.0);
  rays.base.resize(size_t(std::max(columns, 0)));
  rays.slope.resize(size_t(std::max(columns, 0)));
  for (int j = 0; j < columns; ++j) {
    const double a = grid.angle_deg_at(j) * kDeg;
    rays.base[size_t(j)] = undo * centre_ray;
    rays.slope[size_t(j)] = undo * Eigen::Vector3d(std::cos(a) / k.fx, std::sin(a) / k.fy, 0.0);
  }
  return rays;
}

Eigen::Vector2d PolarRays::ideal_pixel(int column, double position) const {
  const double a = grid.angle_deg_at(column) * kDeg, r = radius_px(position);
  return Eigen::Vector2d(grid.center_x + r * std::cos(a), grid.center_y + r * std::sin(a));
}

RingImageRadii ring_image_radii(const ConeSensor &sensor, const Intrinsics &k,
                                const Eigen::Matrix3d &rectify, const Eigen::Vector2d &center,
                                double wall_radius_mm) {
  const Eigen::Matrix3d to_camera = sensor.rotation().transpose();
  const Eigen::Vector3d t = sensor.translation();
  const bool at_infinity = !std::isfinite(wall_radius_mm);
  const double tan_alpha = sensor.tan_alpha();
  RingImageRadii r{std::numeric_limits<double>::infinity(), 0};
  constexpr int kSteps = 720;
  for (int i = 0; i < kSteps; ++i) {
    const double a = 2 * M_PI * i / kSteps;
    /* eq. 3 inverted: X_c = R^T (X_p - t); a direction (the vanishing ring) ignores t */
    const Eigen::Vector3d d =
        rectify * (at_infinity
                       ? Eigen::Vector3d(to_camera * Eigen::Vector3d(tan_alpha * std::cos(a),
                                                                     tan_alpha * std::sin(a), 1))
                       : Eigen::Vector3d(to_camera * (Eigen::Vector3d(wall_radius_mm * std::cos(a),
                                                                      wall_radius_mm * std::sin(a),
                                                                      wall_radius_mm / tan_alpha) -
                                                      t)));
    double radius = std::numeric_limits<double>::infinity();
    if (d.z() > 0) {
      const Eigen::Vector2d u(k.fx * d.x() / d.z() + k.cx, k.fy * d.y() / d.z() + k.cy);
      radius = (u - center).norm();
    }
    r.min_px = std::min(r.min_px, radius);
    r.max_px = std::max(r.max_px, radius);
  }
  return r;
}

std::optional<AlignedPoint> triangulate_aligned(const ConeSensor &sensor, double r_c, double f_c) {
  /* eq. 6: r_p = f_c tan(alpha); eq. 10 with rho = r_c / f_c */
  const double rho = r_c / f_c;
  const double z = aligned_depth_normalized(rho, sensor.tan_alpha(), sensor.tz_mm);
  if (!std::isfinite(z)) return std::nullopt;
  return AlignedPoint{z * rho, z};
}

}  // namespace laser3d
