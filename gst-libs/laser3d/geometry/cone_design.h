/* gst-laser3d: design calculator of the cone-laser sensor, 002 section II.F-G (eq. 13-17).
 *
 * An aligned sensor (eq. 7) on the axis of a round pipe: the ring lies at depth
 * Z_c = R / tan(alpha) - t_z and images at r_c = f_c R / Z_c (eq. 9 solved for r_c); its inverse,
 * the radius imaged at r_c, is R = r_c t_z tan(alpha) / (r_c - f_c tan(alpha)), which at
 * r_c = N / 2 is eq. 16. Resolutions are the derivatives of eq. 10 (eq. 13, 14) times the
 * sampling error.
 *
 * Pixel convention (OpenCV): the image spans [-0.5, W - 0.5] x [-0.5, H - 0.5]; a principal point
 * at the centre ((W - 1) / 2, (H - 1) / 2) is W / 2 and H / 2 px from the edges, so eq. 15's
 * half field of view is atan(N / (2 f_c)).
 */
#pragma once

#include <optional>

namespace laser3d {

struct ConeDesign {
  double focal_px = 375.5;      /* f_c, Table I (640x480) */
  double half_angle_deg = 17.4; /* alpha: Table I's 34.8 deg fan read as the full angle */
  double tz_mm = 76.3;          /* t_z */
  int image_width = 640, image_height = 480;
  double cx = -1, cy = -1;      /* principal point, px; < 0 = image centre */

  static ConeDesign pirate() { return ConeDesign{}; } /* 002 Table I */
  double tan_alpha() const;
  double principal_x() const;
  double principal_y() const;
};

/* eq. 15: v = 2 atan(N / (2 f_c)), deg. */
double field_of_view_deg(double pixels, double focal_px);
/* eq. 16: smallest radius whose ring fits in a field of view v (deg); nullopt when
 * alpha >= v / 2 (no lower limit). */
std::optional<double> min_radius_mm(const ConeDesign &d, double fov_deg);
/* eq. 16 with the vertical (full circle in the frame) or horizontal (the ring touches the
 * sides; only arcs above and below are lost) field of view. */
std::optional<double> min_full_circle_radius_mm(const ConeDesign &d);
std::optional<double> min_radius_horizontal_mm(const ConeDesign &d);
/* eq. 17: Z_c,min = R_c,min / tan(alpha) - t_z. */
double min_depth_mm(const ConeDesign &d, double min_radius_mm);

/* eq. 13 and 14: absolute errors of R_c and Z_c for a sampling error noise_px at r_c. */
double radial_resolution_mm(const ConeDesign &d, double r_c_px, double noise_px);
double axial_resolution_mm(const ConeDesign &d, double r_c_px, double noise_px);

/* Ring of a pipe of radius R around the aligned sensor: depth (eq. 9) and image radius;
 * nullopt when the cone does not reach the wall in front of the camera (Z_c <= 0). */
std::optional<double> ring_depth_mm(const ConeDesign &d, double pipe_radius_mm);
std::optional<double> ring_radius_px(const ConeDesign &d, double pipe_radius_mm);
/* Inverse: the pipe radius whose ring images at r_c (eq. 10; eq. 16 at r_c = N / 2). */
std::optional<double> pipe_radius_for_ring_mm(const ConeDesign &d, double r_c_px);
/* eq. 13 and 14 as functions of the pipe radius (through eq. 10). */
std::optional<double> radial_resolution_at_radius_mm(const ConeDesign &d, double pipe_radius_mm,
                                                     double noise_px);
std::optional<double> axial_resolution_at_radius_mm(const ConeDesign &d, double pipe_radius_mm,
                                                    double noise_px);

/* Degrees of the ring of a pipe of radius R (sensor on the pipe axis) that image inside the
 * frame; 0 when the ring misses it, 360 for a full circle. Sampled at 0.001 deg. */
double visible_arc_deg(const ConeDesign &d, double pipe_radius_mm);

}  // namespace laser3d
