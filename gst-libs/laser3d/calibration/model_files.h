// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: the files of the geometry models (cv::FileStorage YAML/XML, the OpenCV
 * calibration-sample family), read and written with calib_file.h's precise errors and atomic
 * writer. The models themselves (geometry/) know no file format.
 *
 *   camera       image_width, image_height, camera_matrix (3x3), distortion_coefficients (4, 5
 *                or 8; 4 for fisheye), fisheye_model (0/1, optional): geometry/camera_model.h
 *   cone sensor  cone_half_angle_deg, base_distance_tz_mm, apex_offset_tx_mm,
 *                apex_offset_ty_mm, axis_tilt_phi_deg, axis_tilt_omega_deg: geometry/cone_model.h
 *   line models  `model: "polynomial"` or `model: "plane"` and their keys:
 *                geometry/line_models.h
 *   height map   the sidecar of a heightmap PNG: geometry/line_models.h (HeightMapGrid)
 *   rig          the cameras' keys with a prefix camera_<i>_ and their poses: rig_file.h
 *
 * Loaders throw CalibrationError naming the file and the key; writers replace the file
 * atomically (`comment` goes on top of the file; empty: a description of the model).
 */
#pragma once

#include <laser3d/calibration/calib_file.h>
#include <laser3d/geometry/camera_model.h>
#include <laser3d/geometry/cone_model.h>
#include <laser3d/geometry/line_models.h>

#include <string>

namespace laser3d {

CameraModel load_camera_model(const std::string &path);
/* The camera keys, with a prefix, from an open file (e.g. "camera_2_image_width" in a rig file,
 * rig_file.h) and into an open FileStorage. */
CameraModel read_camera_model(const CalibReader &file, const std::string &prefix = "");
void write_camera_model(cv::FileStorage &fs, const CameraModel &camera, const std::string &prefix = "");
void save_model_file(const CameraModel &camera, const std::string &path,
                     const std::string &comment = "");

ConeSensor load_cone_sensor(const std::string &path);
void save_model_file(const ConeSensor &sensor, const std::string &path,
                     const std::string &comment = "");

LinePolynomialModel load_line_polynomial(const std::string &path);
/* Reads the keys from an open file (its path names the errors). */
LinePolynomialModel read_line_polynomial(const CalibReader &file);
void save_model_file(const LinePolynomialModel &model, const std::string &path,
                     const std::string &comment = "");

LaserPlaneModel load_laser_plane(const std::string &path);
LaserPlaneModel read_laser_plane(const CalibReader &file);
void save_model_file(const LaserPlaneModel &model, const std::string &path,
                     const std::string &comment = "");

/* Either line model by the file's `model` key, plus the camera that undistorts profile
 * positions: calibration file (required) and camera file (optional: the polynomial model needs
 * it when `undistorted: 1`; the plane model needs it unless the file embeds the camera). */
LineModel load_line_model(const std::string &calibration_file, const std::string &camera_file);

/* The height-map sidecar (same keys with units: pixel_size_mm, x_first_mm, ...). */
void save_height_map_grid(const HeightMapGrid &grid, const std::string &path,
                          const std::string &image_name = "");
/* The map's counts (width x height, row 0 first) as a 16-bit grey PNG, written atomically;
 * throws CalibrationError (WriteFailed). */
void save_height_map_image(const HeightMapGrid &grid, const std::string &path,
                           const std::vector<uint16_t> &values);
HeightMapGrid load_height_map_grid(const std::string &path);

}  // namespace laser3d
