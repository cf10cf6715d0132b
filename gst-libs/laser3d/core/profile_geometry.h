/* gst-laser3d: what a profile's positions refer to, in plain C++ (no GStreamer, no Eigen):
 * the profile geometry (one sample per polar angle, image row or image column), the polar
 * sampling grid of polarmap's output and the pinhole intrinsics of an undistorted image.
 * The caps fields that carry them are in gst/media.h; docs/formats.md specifies them.
 */
#pragma once

#include <optional>

namespace laser3d {

enum class ProfileGeometry { Polar, Rows, Columns };
const char *to_string(ProfileGeometry g);
std::optional<ProfileGeometry> profile_geometry_from_string(const char *s);

/* Polar sampling grid of a polarmap output image: column j is the angle
 * angle_start + j * angle_step (degrees, image convention: x right, y down, so positive angles
 * turn clockwise on screen), row i is the radius radius_start + i * radius_step (px of the
 * undistorted image) around (center_x, center_y). */
struct PolarGrid {
  double center_x = 0, center_y = 0;
  double radius_start = 0, radius_step = 1;
  double angle_start_deg = 0, angle_step_deg = 0.5;
  double radius_at(double row) const { return radius_start + row * radius_step; }
  double angle_deg_at(double column) const { return angle_start_deg + column * angle_step_deg; }
};

/* Pinhole intrinsics of the (undistorted) image the positions refer to. */
struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

/* What polarmap's output image is (its caps fields: gst/media.h set_polar_fields). */
struct PolarImageInfo {
  PolarGrid grid;
  bool undistorted = false;
  std::optional<Intrinsics> intrinsics;
  double rectify_phi_deg = 0, rectify_omega_deg = 0;
};

}  // namespace laser3d
