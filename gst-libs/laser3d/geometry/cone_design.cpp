#include "cone_design.h"

#include <laser3d/core/numeric.h>

#include <algorithm>
#include <cmath>

namespace laser3d {

double ConeDesign::tan_alpha() const { return std::tan(half_angle_deg * kDeg); }
double ConeDesign::principal_x() const { return cx >= 0 ? cx : (image_width - 1) / 2.0; }
double ConeDesign::principal_y() const { return cy >= 0 ? cy : (image_height - 1) / 2.0; }

double field_of_view_deg(double pixels, double focal_px) {
  return 2 * std::atan(pixels / (2 * focal_px)) / kDeg; /* eq. 15 */
}

std::optional<double> min_radius_mm(const ConeDesign &d, double fov_deg) {
  const double t = d.tan_alpha(), h = std::tan(fov_deg / 2 * kDeg);
  if (!(h > t)) return std::nullopt;
  return t * h / (h - t) * d.tz_mm; /* eq. 16 */
}

std::optional<double> min_full_circle_radius_mm(const ConeDesign &d) {
  /* the ring must fit between the nearest edges of the frame */
  const double half = std::min({d.principal_x() + 0.5, d.image_width - 0.5 - d.principal_x(),
                                d.principal_y() + 0.5, d.image_height - 0.5 - d.principal_y()});
  return min_radius_mm(d, field_of_view_deg(2 * half, d.focal_px));
}

std::optional<double> min_radius_horizontal_mm(const ConeDesign &d) {
  const double half = std::min(d.principal_x() + 0.5, d.image_width - 0.5 - d.principal_x());
  return min_radius_mm(d, field_of_view_deg(2 * half, d.focal_px));
}

double min_depth_mm(const ConeDesign &d, double r_min) {
  return r_min / d.tan_alpha() - d.tz_mm; /* eq. 17 */
}

double radial_resolution_mm(const ConeDesign &d, double r_c, double noise) {
  const double t = d.tan_alpha(), den = r_c - d.focal_px * t;
  return std::abs(d.focal_px * d.tz_mm * t * t / (den * den)) * noise; /* eq. 13 */
}

double axial_resolution_mm(const ConeDesign &d, double r_c, double noise) {
  const double t = d.tan_alpha(), den = r_c - d.focal_px * t;
  return std::abs(d.focal_px * d.tz_mm * t / (den * den)) * noise; /* eq. 14 */
}

std::optional<double> ring_depth_mm(const ConeDesign &d, double radius) {
  const double z = radius / d.tan_alpha() - d.tz_mm; /* the generator reaches R at Z_c + t_z */
  if (!(z > 0)) return std::nullopt;
  return z;
}

std::optional<double> ring_radius_px(const ConeDesign &d, double radius) {
  const auto z = ring_depth_mm(d, radius);
  if (!z) return std::nullopt;
  return d.focal_px * radius / *z; /* eq. 9, r_c = f_c R_c / Z_c */
}

std::optional<double> pipe_radius_for_ring_mm(const ConeDesign &d, double r_c) {
  const double t = d.tan_alpha(), den = r_c - d.focal_px * t; /* radial disparity d_r */
  if (!(den > 0)) return std::nullopt;
  return r_c * d.tz_mm * t / den; /* eq. 10: Z_c = r_p t_z / d_r, R_c = Z_c r_c / f_c */
}

std::optional<double> radial_resolution_at_radius_mm(const ConeDesign &d, double radius,
                                                     double noise) {
  const auto r_c = ring_radius_px(d, radius);
  if (!r_c) return std::nullopt;
  return radial_resolution_mm(d, *r_c, noise);
}

std::optional<double> axial_resolution_at_radius_mm(const ConeDesign &d, double radius,
                                                    double noise) {
  const auto r_c = ring_radius_px(d, radius);
  if (!r_c) return std::nullopt;
  return axial_resolution_mm(d, *r_c, noise);
}

double visible_arc_deg(const ConeDesign &d, double radius) {
  const auto r_c = ring_radius_px(d, radius);
  if (!r_c) return 0;
  const double u0 = d.principal_x(), v0 = d.principal_y();
  const double left = -0.5, right = d.image_width - 0.5, top = -0.5,
               bottom = d.image_height - 0.5;
  constexpr int kSteps = 360000;
  int inside = 0;
  for (int i = 0; i < kSteps; ++i) {
    const double a = (i + 0.5) * (2 * M_PI / kSteps);
    const double u = u0 + *r_c * std::cos(a), v = v0 + *r_c * std::sin(a);
    inside += u >= left && u <= right && v >= top && v <= bottom;
  }
  return inside * (360.0 / kSteps);
}

}  // namespace laser3d
