// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: the cone-laser sensor of 002 (PIRATE), shared by the renderer (laserscenesrc)
 * and the triangulation (conetriangulate, calibration tools).
 *
 * Frames (002 section II): camera frame Psi_c with OpenCV axes (x right, y down, z along the
 * optical axis), millimetres. The projector frame Psi_p is related by eq. 3:
 *     X_p = R_c^p X_c + t_c^p,    R_c^p = R_y(omega) R_x(phi),    t_c^p = [t_x, t_y, t_z]^T
 * so the aligned sensor (eq. 7) is R = I, t = [0, 0, t_z]: the cone apex (the virtual image of
 * the projector in the mirror) sits t_z behind the camera centre on the optical axis.
 * The cone (eq. 4-5): X_p^2 + Y_p^2 - Z_p^2 tan^2(alpha) = 0, Z_p > 0, alpha = half fan angle.
 *
 * Table I gives "projector fan angle 34.8 deg"; it is the full angle (seeds README): alpha =
 * 17.4 deg reproduces the document's 46.8 mm and 194 deg.
 *
 * Sensor files (cv::FileStorage YAML/XML, units in the key names: cone_half_angle_deg,
 * base_distance_tz_mm, apex_offset_tx_mm, apex_offset_ty_mm, axis_tilt_phi_deg,
 * axis_tilt_omega_deg) are read and written by calibration/model_files.h.
 */
#pragma once

#include <laser3d/core/profile_geometry.h>

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace laser3d {

struct ConeSensor {
  double half_angle_deg = 17.4; /* alpha */
  double tx_mm = 0, ty_mm = 0;  /* translational misalignment */
  double tz_mm = 76.3;          /* triangulation base distance */
  double phi_deg = 0;           /* rotation about the camera x axis */
  double omega_deg = 0;         /* rotation about the camera y axis */

  /* 002 Table I, aligned (the calibrated misalignment is left out). */
  static ConeSensor pirate_aligned();
  /* 002 Table I with its misalignment: phi 1.0, omega 0.1 deg, t_x 1.4, t_y 0.8 mm. */
  static ConeSensor pirate_prototype();

  Eigen::Matrix3d rotation() const;    /* R_c^p */
  Eigen::Vector3d translation() const; /* t_c^p */
  Eigen::Vector3d apex() const;        /* cone apex in the camera frame: -R^T t */
  Eigen::Vector3d axis() const;        /* unit cone axis in the camera frame: R^T e_z */
  bool aligned(double tolerance = 1e-12) const;
  double tan_alpha() const;

  /* Unit direction (camera frame) of the cone generator at projector angle theta (eq. 4). */
  Eigen::Vector3d generator(double theta_rad) const;
  /* Camera-frame point -> projector frame (eq. 3). */
  Eigen::Vector3d to_projector(const Eigen::Vector3d &camera_point) const;
  /* Signed implicit function of eq. 5 scaled to a distance: > 0 outside the cone. */
  double cone_residual(const Eigen::Vector3d &camera_point) const;

  /* The exact intersection of the camera ray X = s d (s > 0) with the forward nappe
   * (Z_p > 0) of the cone: the first crossing, which is the physical one because the camera
   * centre lies inside the cone (002 II.C, Fig. 3b). nullopt if the ray never meets it. */
  std::optional<Eigen::Vector3d> intersect_camera_ray(const Eigen::Vector3d &direction) const;
};

/* The exact ray-cone intersection with R, t and tan^2(alpha) computed once, for per-sample
 * loops (ConeSensor::intersect_camera_ray uses it). ray_parameter() returns s such that s d
 * lies on the forward nappe (first crossing, s > 0), or nullopt. */
class ConeIntersector {
 public:
  explicit ConeIntersector(const ConeSensor &sensor);
  std::optional<double> ray_parameter(const Eigen::Vector3d &direction) const;
  const Eigen::Matrix3d &rotation() const { return rotation_; }
  const Eigen::Vector3d &translation() const { return translation_; }
  double tan2_alpha() const { return tan2_alpha_; }

 private:
  Eigen::Matrix3d rotation_;
  Eigen::Vector3d translation_;
  double tan2_alpha_;
};

/* 002 eq. 10 divided by f_c: with rho = r_c / f_c (the normalised image radius),
 * Z_c = tan(alpha) t_z / (rho - tan(alpha)) (r_p = f_c tan(alpha), d_r = r_c - r_p) and
 * R_c = Z_c rho. NaN when d_r <= 0 (no intersection). The one copy of the closed form: the
 * aligned triangulation below and conetriangulate's kernel both use it. */
inline double aligned_depth_normalized(double rho, double tan_alpha, double tz_mm) {
  const double d_r = rho - tan_alpha;
  const double depth = tan_alpha * tz_mm / d_r; /* unconditional: keeps callers' loops branch-free */
  return d_r > 0 ? depth : std::numeric_limits<double>::quiet_NaN();
}

/* The rectifying rotation polarmap applies to viewing rays (002 II.E), R_y(omega) R_x(phi) as
 * R_c^p: a rectified ray is d_r = R d_c, so the camera-frame ray is d_c = R^T d_r. */
Eigen::Matrix3d rectification_rotation(double phi_deg, double omega_deg);

/* Viewing rays of a polar profile (polarmap's grid, media.h): sample j at fractional row p has
 * radius r = radius_start + p * radius_step px around (center_x, center_y) of the undistorted
 * image, angle a_j = angle_start + j * angle_step (image convention), ideal pixel
 * u = center + r (cos a_j, sin a_j), ray K^-1 (u, 1), and the rectification undone:
 *   ray_j(r) = R^T K^-1 (u, 1) = base[j] + r * slope[j]      (camera frame, not normalised).
 * Linear in r, which lets per-frame kernels evaluate it with two multiply-adds per axis. */
struct PolarRays {
  PolarGrid grid;
  Intrinsics intrinsics;
  double rectify_phi_deg = 0, rectify_omega_deg = 0;
  std::vector<Eigen::Vector3d> base, slope; /* per column */

  static PolarRays build(const PolarGrid &grid, int columns, const Intrinsics &intrinsics,
                         double rectify_phi_deg, double rectify_omega_deg);
  int columns() const { return int(base.size()); }
  double radius_px(double position) const { return grid.radius_at(position); }
  double angle_deg(int column) const { return grid.angle_deg_at(column); }
  /* Ideal (undistorted, unrectified-grid) pixel of sample (column, position). */
  Eigen::Vector2d ideal_pixel(int column, double position) const;
  Eigen::Vector3d ray(int column, double position) const {
    return base[size_t(column)] + radius_px(position) * slope[size_t(column)];
  }
};

/* Where the laser ring of a wall at distance `wall_radius_mm` from the cone axis images, as
 * the smallest and largest distance from `center` (px) over the projector angle: the lit point
 * X_p = (R cos t, R sin t, R / tan(alpha)) (eq. 4-5) taken to the camera frame (eq. 3), turned by
 * `rectify` (polarmap's R, identity for none) and projected with the pinhole K of the
 * undistorted image. An infinite radius gives the cone's vanishing ring (the generator
 * directions; for the aligned sensor its radius is f tan(alpha), 002 eq. 6): every ring lies
 * outside it, and the undiffracted centre spot inside. A wall whose lit point is not in front
 * of the camera (Z <= 0: too close for this t_z) gives max = +inf. Sampled at 0.5 deg. */
struct RingImageRadii {
  double min_px, max_px;
};
RingImageRadii ring_image_radii(const ConeSensor &sensor, const Intrinsics &intrinsics,
                                const Eigen::Matrix3d &rectify, const Eigen::Vector2d &center,
                                double wall_radius_mm);

/* 002 eq. 9-10, aligned sensor: from the ring radius r_c (px from the principal point in the
 * undistorted image) and the focal length f_c (px): r_p = f_c tan(alpha), d_r = r_c - r_p,
 * Z_c = r_p t_z / d_r, R_c = Z_c r_c / f_c. nullopt when d_r <= 0 (no intersection). */
struct AlignedPoint {
  double radius_mm; /* R_c */
  double depth_mm;  /* Z_c */
};
std::optional<AlignedPoint> triangulate_aligned(const ConeSensor &sensor, double r_c_px,
                                                double f_c_px);

}  // namespace laser3d
