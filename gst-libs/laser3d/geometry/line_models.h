/* gst-laser3d: the line-laser conveyor scanner of 000 (linetriangulate, calibration tools,
 * heightmap).
 *
 * Frames (millimetres):
 *   camera frame  OpenCV axes: x right, y down, z along the optical axis.
 *   world frame   fixed to the scanner, the same axes as laserscenesrc scene=conveyor: x across
 *                 the belt along the laser line, y along the belt motion, z up from the belt
 *                 surface (z = 0). The polynomial model puts every point on the laser sheet
 *                 y = 0 (000's set-up: the sheet is perpendicular to the motion).
 *   scan frame    moves with the belt and coincides with the world frame at the start of the
 *                 scan, so the cloud shows the objects where they stood at the first frame:
 *                     p_scan = p_world - direction * position + origin
 *                 position = belt travel since the start (000 eq. 4: velocity x time, or an
 *                 encoder), direction = unit vector along which the belt carries the objects.
 *
 * Image terms. Profile sample i with sub-pixel position p (laserpeak) is the pixel
 *   geometry=columns (one sample per column, the line runs across the image): (u, v) = (i, p)
 *   geometry=rows    (one sample per row, the line runs down the image):      (u, v) = (p, i)
 * "along" is the image coordinate along the laser line (the sample index) and "across" the one
 * perpendicular to it (the position). 000's offsets (Fig. 3-4) are, in the (optionally
 * undistorted) image:
 *   x_offset = across - (reference_across + reference_slope * (along - reference_along))
 *              the triangulation displacement of the stripe from the reference line, the stripe
 *              on the empty belt (z = 0), so x_offset = 0 on the belt;
 *   y_offset = along - reference_along
 *              the position along the line from the reference point.
 * 000 names the motion X (its eq. 4 step), the direction along the line Y and the height Z; in
 * our world frame 000's Y is x, 000's X is y, 000's Z is z.
 */
#pragma once

#include <laser3d/core/profile_geometry.h>
#include <laser3d/geometry/camera_model.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace laser3d {

/* Image pixel (u, v) of profile sample `index` at `position` (see the header comment). */
inline Eigen::Vector2d profile_sample_pixel(ProfileGeometry geometry, double index,
                                            double position) {
  return geometry == ProfileGeometry::Rows ? Eigen::Vector2d(position, index)
                                           : Eigen::Vector2d(index, position);
}
/* (along, across) of an image pixel: the inverse of profile_sample_pixel. */
inline Eigen::Vector2d pixel_along_across(ProfileGeometry geometry, const Eigen::Vector2d &uv) {
  return geometry == ProfileGeometry::Rows ? Eigen::Vector2d(uv.y(), uv.x())
                                           : Eigen::Vector2d(uv.x(), uv.y());
}

/* Pixel coordinates of a stream of size (width, height) expressed at a calibrated size: the
 * whole sensor area is scaled (same rule as CameraModel::scaled_to). */
Eigen::Vector2d rescale_pixel(const Eigen::Vector2d &uv, int from_width, int from_height,
                              int to_width, int to_height);

/* A polynomial sum c_k x^k, evaluated by Horner's rule. */
double evaluate_polynomial(const std::vector<double> &coefficients, double x);

/* 000 eq. 1-3: Z = f(x_offset), ratio = f(x_offset), Y = ratio * y_offset, with f polynomials
 * (quadratic in 000) and the offsets measured from the calibrated reference line.
 *
 * File (cv::FileStorage YAML/XML, the camera file's family):
 *   model: "polynomial"
 *   image_width, image_height        stream size the offsets were measured at, px
 *   profile_geometry: "rows"|"columns"
 *   undistorted: 0|1                 offsets measured in the undistorted image (camera file)
 *   reference_across_px, reference_slope, reference_along_px    the reference line
 *   height_coefficients_mm           [c0 .. cn]: Z = sum c_k x_offset^k       (eq. 1)
 *   ratio_coefficients_mm_per_px     [r0 .. rn]: ratio = sum r_k x_offset^k   (eq. 3)
 *   line_origin_x_mm                 x = line_origin_x_mm + ratio * y_offset  (eq. 2)
 *   x_offset_range_px                optional [min, max] of the calibration data
 */
struct LinePolynomialModel {
  int image_width = 640, image_height = 480;
  ProfileGeometry geometry = ProfileGeometry::Columns;
  bool undistorted = false;
  double reference_across_px = 0, reference_slope = 0, reference_along_px = 0;
  std::vector<double> height_mm{0, 0, 0};
  std::vector<double> ratio_mm_per_px{0, 0, 0};
  double line_origin_x_mm = 0;
  std::optional<std::pair<double, double>> x_offset_range_px;

  struct Offsets {
    double x_offset, y_offset;
  };
  /* (along, across) in the model's image -> 000's offsets. */
  Offsets offsets(const Eigen::Vector2d &along_across) const;
  /* 000 eq. 1-3: world point (x, 0, z) from the offsets. */
  Eigen::Vector3d world_point(const Offsets &o) const;
  /* True when x_offset lies in the calibrated range widened by `margin` of its span on each
   * side (or no range is known). Polynomials extrapolate badly. */
  bool in_range(double x_offset, double margin = 0.1) const;
};

/* The camera + laser-plane model (Horus / SLStudio): the viewing ray of each (undistorted)
 * sample is intersected with the laser plane n . X = d (camera frame), and the point is moved
 * into the world frame: X_world = R X_camera + t.
 *
 * File:
 *   model: "plane"
 *   laser_plane_normal               3x1 unit normal n, camera frame
 *   laser_plane_distance_mm          d (n . X = d for points X of the sheet)
 *   camera_to_world_rotation         3x3 R
 *   camera_to_world_translation_mm   3x1 t
 *   optional camera keys (image_width, image_height, camera_matrix, distortion_coefficients,
 *   fisheye_model): the camera, when no separate camera file is given
 *   optional laser_plane_rms_mm, laser_plane_points: the fit's quality (informative)
 */
struct LaserPlaneModel {
  Eigen::Vector3d normal{0, 0, -1}; /* camera frame, unit */
  double distance_mm = -100;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();    /* camera -> world */
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();  /* camera -> world */
  std::optional<CameraModel> camera;                          /* embedded camera, if any */
  double rms_mm = 0;
  int fit_points = 0;

  Eigen::Isometry3d camera_to_world() const;
  void set_camera_to_world(const Eigen::Isometry3d &pose);
  /* Ray X = s r (s > 0, camera frame) against the plane; nullopt when parallel or behind. */
  std::optional<Eigen::Vector3d> intersect_ray(const Eigen::Vector3d &ray) const;
  /* The sheet in the world frame: n_w . X = d_w. */
  Eigen::Hyperplane<double, 3> world_plane() const;
};

enum class LineModelKind { Polynomial, Plane };

/* Either model, loaded from one file by its `model` key (calibration/model_files.h:
 * load_line_model), plus the camera used to undistort profile positions. */
class LineModel {
 public:
  LineModelKind kind = LineModelKind::Polynomial;
  LinePolynomialModel polynomial;
  LaserPlaneModel plane;
  std::optional<CameraModel> camera; /* at the calibrated resolution */

  /* The calibrated size the model's pixels refer to. */
  int calibrated_width() const;
  int calibrated_height() const;

  /* World point of a raw image pixel (px of the calibrated size; distorted, as the camera sees
   * it). `already_undistorted`: the pixel is in the ideal pinhole image (profile caps said
   * undistorted=true). nullopt when the pixel maps to no point (no ray, behind the camera,
   * outside the polynomial's calibrated range). */
  std::optional<Eigen::Vector3d> world_point(const Eigen::Vector2d &pixel, ProfileGeometry geometry,
                                             bool already_undistorted) const;
};

struct ScanMotion {
  Eigen::Vector3d direction{0, 1, 0}; /* unit, world frame */
  Eigen::Vector3d origin{0, 0, 0};    /* added to every scan point, mm */
  /* The world -> scan offset for a belt travel (mm): p_scan = p_world + offset(travel). */
  Eigen::Vector3d offset(double travel_mm) const { return origin - direction * travel_mm; }
};

/* A height map: the scan resampled to a regular grid seen from above (+z), x to the right,
 * y up, stored as 16-bit counts (heightmap; laser3d-bud-tops reads it back):
 *   column c covers x in x_first +- pixel/2 around x = x_first_mm + c * pixel_mm
 *   row r    covers y around y = y_first_mm - r * pixel_mm   (row 0 = the largest y)
 *   z = z_offset_mm + value * z_scale_mm, value 0 = no data
 * Carried in the video caps as heightmap-pixel-size, heightmap-x-first, heightmap-y-first,
 * heightmap-z-offset, heightmap-z-scale (double, mm: gst/line_scan.h) and in a sidecar YAML
 * (same keys with underscores and units: pixel_size_mm, x_first_mm, ...:
 * calibration/model_files.h). */
struct HeightMapGrid {
  int width = 0, height = 0;
  double pixel_mm = 0.5;
  double x_first_mm = 0, y_first_mm = 0;
  double z_offset_mm = -10, z_scale_mm = 0.01;

  double x_of_column(double c) const { return x_first_mm + c * pixel_mm; }
  double y_of_row(double r) const { return y_first_mm - r * pixel_mm; }
  double column_of_x(double x) const { return (x - x_first_mm) / pixel_mm; }
  double row_of_y(double y) const { return (y_first_mm - y) / pixel_mm; }
  double z_of_value(uint16_t v) const { return z_offset_mm + v * z_scale_mm; }
  /* Counts for a height: rounded, clamped to [1, 65535] (0 is reserved for no data). */
  uint16_t value_of_z(double z) const;
};

}  // namespace laser3d
