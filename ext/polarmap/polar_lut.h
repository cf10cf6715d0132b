// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* polarmap geometry and LUT builder: one fused map
 *
 *   output (column j, row i)
 *     -> polar sample: theta = angle_start + j * angle_step (deg), r = radius_start + i * radius_step
 *     -> undistorted, rectified pixel u = c + r (cos theta, sin theta)     (002 eq. 18-19 inverted;
 *        image convention: x right, y down, so positive angles turn clockwise on screen)
 *     -> viewing ray in the rectified frame d_r = K^-1 [u; 1]   (K = the scaled camera's
 *        fx, fy, cx, cy: the undistorted image is an ideal pinhole image with the same K)
 *     -> viewing ray in the camera frame d_c = R^T d_r, R = R_c^p = R_y(omega) R_x(phi)
 *        (laser3d::ConeSensor's convention, 002 eq. 3, 6). The rectified frame is the
 *        projector-aligned frame: d_r = R d_c, so the output image plane is parallel to the
 *        projector plane (002 II.E). To go back, conetriangulate computes d_c = R^T K^-1 [u; 1].
 *     -> lens distortion of (d_c.x / d_c.z, d_c.y / d_c.z) (CameraModel::distort: pinhole
 *        5/8-coefficient or fisheye), then the camera matrix -> source pixel (OpenCV pixel
 *        centres),
 *   all in double precision, quantised once (polar_kernels.h gives the fixed-point format).
 *   Without a camera file the chain is the identity from u to the source pixel (a pure polar
 *   unwrap of the image as it is).
 */
#pragma once

#include "polar_kernels.h"

#include <laser3d/core/profile_geometry.h>
#include <laser3d/core/records.h>
#include <laser3d/geometry/camera_model.h>
#include <laser3d/geometry/cone_model.h>

#include <Eigen/Core>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace polarmap {

/* What the properties ask for. Negative centre / radius-min / radius-max, zero step and zero
 * radial samples mean "auto" (the band from the sensor below when there is one). */
struct PolarSettings {
  std::optional<laser3d::CameraModel> camera; /* as calibrated; scaled to the stream here */
  double center_x = -1, center_y = -1;        /* px of the undistorted image; < 0 = auto */
  double radius_min = -1;                     /* px; < 0 = auto (the band, else 0) */
  double radius_max = -1;                     /* px; < 0 = auto */
  int radial_samples = 0;                     /* <= 0 = auto (the band: 1 px rows, else 256) */
  /* The cone sensor (sensor-file): the radii left on auto come from its geometry and the
   * pipes the user names (band_from_sensor()). Needs the camera. */
  std::optional<laser3d::ConeSensor> sensor;
  double pipe_diameter_min_mm = 0; /* 0 = the nearest wall the image shows */
  double pipe_diameter_max_mm = 0; /* 0 = no limit: down to the vanishing ring */
  double radius_step = 0; /* px; 0 = auto */
  int angles = 720;
  double angle_start_deg = 0;
  Interpolation interpolation = Interpolation::Bilinear;
  double rectify_phi_deg = 0, rectify_omega_deg = 0;
  /* Traversal order of the table: 0 = output rows (radii) one after the other; N > 0 = blocks
   * of N angles, every radius of a block before the next block (measured in the benchmark). */
  int tile_angles = 0;
};

/* The band from the sensor (band_from_sensor() below). kBandMarginPx holds a stripe of up to
 * 2.5 px FWHM whole (laserpeak cuts a stripe within 1.5 FWHM of a band edge). */
inline constexpr double kBandMarginPx = 6.0;
inline constexpr double kMaxBandMagnification = 8.0;
struct Band {
  double radius_min_px = 0, radius_max_px = 0;
  double vanishing_min_px = 0; /* the vanishing ring's innermost radius */
};

/* Everything the output caps say, resolved for one source size. */
struct PolarGeometry {
  int src_width = 0, src_height = 0;
  int out_width = 0, out_height = 0; /* angles x radial samples */
  laser3d::PolarImageInfo info;      /* grid, undistorted flag, K, rectification */
  std::optional<laser3d::CameraModel> camera; /* scaled to the source size */
  Eigen::Matrix3d rectify = Eigen::Matrix3d::Identity(); /* R = R_c^p */
  double max_radius = 0; /* farthest source pixel from the centre, undistorted px */
  std::optional<Band> band; /* the band from the sensor, when there is one */

  bool same_output(const PolarGeometry &o) const;
};

/* The band of radii where the laser ring of a pipe with an inner diameter in
 * [pipe_diameter_min_mm, pipe_diameter_max_mm] can image (ConeSensor geometry, 002 eq. 3-6),
 * in px of the undistorted (rectified) image around the polar centre:
 *   min = the innermost point of the ring of the largest pipe (of the vanishing ring f tan(alpha)
 *         when there is no largest) - kBandMarginPx: every ring lies outside the vanishing ring,
 *         the undiffracted centre spot inside it;
 *   max = the outermost point of the ring of the smallest pipe + kBandMarginPx, or, when there is
 *         no smallest, the nearest wall the image shows: the farthest source pixel, but not
 *         beyond the radius where one undistorted px spans less than 1 / kMaxBandMagnification
 *         source px radially (a fisheye's undistorted plane grows as tan(theta)); never beyond
 *         the farthest source pixel.
 * The nearest wall point of a pipe that is off the sensor's axis is nearer than half its
 * diameter: name a smaller pipe-diameter-min for it. */
/* nullopt with *why when the sensor sees no wall of those pipes in this image. `g` holds the
 * scaled camera, the rectification, the centre and max_radius. */
std::optional<Band> band_from_sensor(const PolarGeometry &g, const PolarSettings &settings,
                                     std::string *why);

/* The radial rule (also in docs/elements/polarmap.md):
 *   radius-max and radius-step given: rows = floor((max - min) / step) + 1;
 *   radius-max given:                 step = (max - min) / (radial-samples - 1);
 *   radius-step given:                max  = min + (radial-samples - 1) * step;
 *   neither:                          step = 1 px, or less if radial-samples rows of 1 px would
 *                                     pass the farthest source pixel (then they end there).
 * Errors (nullopt and a one-line *why): radius-max (or min) beyond the farthest source pixel,
 * radius-max < radius-min, rectification without a camera file. */
std::optional<PolarGeometry> resolve_geometry(const PolarSettings &settings, int src_width,
                                              int src_height, std::string *why);

/* The exact (double precision) source pixel of output sample (column, row), or nullopt when
 * the ray points backwards (rectification of more than 90 deg). */
std::optional<Eigen::Vector2d> source_position(const PolarGeometry &g, double column, double row);
/* The same for a pixel u of the undistorted, rectified image. */
std::optional<Eigen::Vector2d> source_of_output_pixel(const PolarGeometry &g, const Eigen::Vector2d &u);

struct PolarLut {
  PolarGeometry geometry;
  RemapTable table;
  std::vector<laser3d::ColumnRange> valid; /* per output column: first/last inside row */
  double max_position_error = 0; /* of the quantised table against source_position(), px */
};

/* Builds the table for a luma layout / stride; `threads` > 1 splits the (double precision)
 * work over rows. */
std::shared_ptr<const PolarLut> build_lut(const PolarGeometry &geometry, const PolarSettings &settings,
                                          LumaLayout luma, size_t stride, int threads = 1);

}  // namespace polarmap
