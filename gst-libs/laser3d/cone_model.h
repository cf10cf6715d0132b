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
 * Sensor files (cv::FileStorage YAML/XML, units in the key names):
 *   cone_half_angle_deg, base_distance_tz_mm, apex_offset_tx_mm, apex_offset_ty_mm,
 *   axis_tilt_phi_deg, axis_tilt_omega_deg
 */
#pragma once

#include <Eigen/Core>

#include <optional>
#include <string>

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

  static ConeSensor load(const std::string &path); /* throws CalibrationError */
  void save(const std::string &path, const std::string &comment = "") const;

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
