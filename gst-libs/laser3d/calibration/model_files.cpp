// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "model_files.h"

#include "calib_file.h"
#include "false_colour.h"

#include <laser3d/core/atomic_file.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <string>
#include <vector>

namespace laser3d {

namespace {

std::vector<double> read_coefficients(const CalibReader &file, const std::string &key) {
  /* degree 0..8: a constant up to what a calibration can still determine */
  const std::vector<double> c = file.vector(key, {1, 2, 3, 4, 5, 6, 7, 8, 9});
  return c;
}

cv::Mat column(const Eigen::Vector3d &v) {
  return (cv::Mat_<double>(3, 1) << v.x(), v.y(), v.z());
}

cv::Mat row_vector(const std::vector<double> &v) {
  cv::Mat m(1, int(v.size()), CV_64F);
  for (size_t i = 0; i < v.size(); ++i) m.at<double>(int(i)) = v[i];
  return m;
}

ProfileGeometry read_geometry(const CalibReader &file) {
  const std::string g = file.text("profile_geometry");
  if (g == "rows") return ProfileGeometry::Rows;
  if (g == "columns") return ProfileGeometry::Columns;
  file.fail("profile_geometry", "must be \"rows\" or \"columns\", got \"" + g + "\"");
}

/* The keys of each file kind: anything else is refused (CalibReader::only), so a misspelt key
 * never silently keeps its default. */
const std::vector<std::string> kCameraKeys = {"image_width", "image_height", "camera_matrix",
                                              "distortion_coefficients", "fisheye_model"};
/* What OpenCV's calibration samples (samples/cpp/calibration.cpp, the camera_calibration
 * tutorial) write beside the intrinsics: known, informative, not read. */
const std::vector<std::string> kOpenCvSampleKeys = {
    "calibration_time", "nframes", "nr_of_frames", "board_width", "board_height", "square_size",
    "grid_width", "aspectRatio", "fix_aspect_ratio", "flags", "avg_reprojection_error",
    "per_view_reprojection_errors", "extrinsic_parameters", "image_points", "grid_points"};
const std::vector<std::string> kConeSensorKeys = {
    "cone_half_angle_deg", "base_distance_tz_mm", "apex_offset_tx_mm", "apex_offset_ty_mm",
    "axis_tilt_phi_deg",   "axis_tilt_omega_deg"};
const std::vector<std::string> kLinePolynomialKeys = {
    "model", "image_width", "image_height", "profile_geometry", "undistorted",
    "reference_across_px", "reference_slope", "reference_along_px", "height_coefficients_mm",
    "ratio_coefficients_mm_per_px", "line_origin_x_mm", "x_offset_range_px"};
const std::vector<std::string> kLaserPlaneKeys = {
    "model", "laser_plane_normal", "laser_plane_distance_mm", "camera_to_world_rotation",
    "camera_to_world_translation_mm", "laser_plane_rms_mm", "laser_plane_points"};
const std::vector<std::string> kHeightMapKeys = {
    "image", "width", "height", "pixel_size_mm", "x_first_mm", "y_first_mm", "z_offset_mm",
    "z_scale_mm", "no_data_value", "frame"};

std::vector<std::string> joined(std::vector<std::string> a, const std::vector<std::string> &b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

void check_model_key(const CalibReader &file, const char *expected) {
  const std::string model = file.text("model");
  if (model != expected)
    file.fail("model", std::string("expected \"") + expected + "\", got \"" + model + "\"");
}

}  // namespace

/* ---- camera ------------------------------------------------------------------------------ */

CameraModel load_camera_model(const std::string &path) {
  const CalibReader file(path);
  file.only(joined(kCameraKeys, kOpenCvSampleKeys));
  return read_camera_model(file);
}

CameraModel read_camera_model(const CalibReader &file, const std::string &prefix) {
  const auto key = [&](const char *name) { return prefix + name; };
  CameraModel m;
  m.width = file.integer(key("image_width"));
  m.height = file.integer(key("image_height"));
  if (m.width < 1 || m.width > 65535) file.fail(key("image_width"), "must be in [1, 65535]");
  if (m.height < 1 || m.height > 65535) file.fail(key("image_height"), "must be in [1, 65535]");
  const cv::Mat k = file.matrix(key("camera_matrix"), 3, 3);
  m.fx = k.at<double>(0, 0);
  m.fy = k.at<double>(1, 1);
  m.cx = k.at<double>(0, 2);
  m.cy = k.at<double>(1, 2);
  if (!(m.fx > 0) || !(m.fy > 0)) file.fail(key("camera_matrix"), "focal lengths must be positive");
  if (std::abs(k.at<double>(0, 1)) > 1e-9)
    file.fail(key("camera_matrix"), "non-zero skew is not supported (OpenCV's models ignore it)");
  if (k.at<double>(1, 0) != 0 || k.at<double>(2, 0) != 0 || k.at<double>(2, 1) != 0 ||
      k.at<double>(2, 2) != 1)
    file.fail(key("camera_matrix"), "expected [fx 0 cx; 0 fy cy; 0 0 1]");
  const int fisheye = file.integer_or(key("fisheye_model"), 0);
  if (fisheye != 0 && fisheye != 1) file.fail(key("fisheye_model"), "must be 0 or 1");
  m.lens = fisheye ? LensModel::Fisheye : LensModel::Pinhole;
  const std::vector<double> d =
      m.lens == LensModel::Fisheye ? file.vector(key("distortion_coefficients"), {4})
                                   : file.vector(key("distortion_coefficients"), {4, 5, 8});
  m.dist.fill(0);
  for (size_t i = 0; i < d.size(); ++i) m.dist[i] = d[i];
  m.num_coefficients = int(d.size());
  return m;
}

void write_camera_model(cv::FileStorage &fs, const CameraModel &m, const std::string &prefix) {
  fs << prefix + "image_width" << m.width << prefix + "image_height" << m.height;
  const cv::Mat k = (cv::Mat_<double>(3, 3) << m.fx, 0, m.cx, 0, m.fy, m.cy, 0, 0, 1);
  fs << prefix + "camera_matrix" << k;
  const int n = m.lens == LensModel::Fisheye ? 4 : m.num_coefficients;
  cv::Mat d(n, 1, CV_64F);
  for (int i = 0; i < n; ++i) d.at<double>(i) = m.dist[size_t(i)];
  fs << prefix + "distortion_coefficients" << d;
  fs << prefix + "fisheye_model" << (m.lens == LensModel::Fisheye ? 1 : 0);
}

void save_model_file(const CameraModel &m, const std::string &path, const std::string &comment) {
  CalibWriter writer(path);
  if (!comment.empty()) writer.comment(comment);
  write_camera_model(writer.fs(), m);
  writer.commit();
}

/* ---- cone sensor ------------------------------------------------------------------------- */

ConeSensor load_cone_sensor(const std::string &path) {
  CalibReader file(path);
  file.only(kConeSensorKeys);
  ConeSensor s;
  s.half_angle_deg = file.real("cone_half_angle_deg");
  if (!(s.half_angle_deg > 0 && s.half_angle_deg < 89))
    file.fail("cone_half_angle_deg", "must be in (0, 89) degrees");
  s.tz_mm = file.real("base_distance_tz_mm");
  s.tx_mm = file.real_or("apex_offset_tx_mm", 0.0);
  s.ty_mm = file.real_or("apex_offset_ty_mm", 0.0);
  s.phi_deg = file.real_or("axis_tilt_phi_deg", 0.0);
  s.omega_deg = file.real_or("axis_tilt_omega_deg", 0.0);
  if (std::abs(s.phi_deg) > 45) file.fail("axis_tilt_phi_deg", "must be within +-45 degrees");
  if (std::abs(s.omega_deg) > 45)
    file.fail("axis_tilt_omega_deg", "must be within +-45 degrees");
  /* The camera centre must lie inside the cone (one-to-one reconstruction, 002 II.C). */
  if (s.cone_residual(Eigen::Vector3d::Zero()) >= 0)
    file.fail("base_distance_tz_mm",
              "the camera centre is not inside the cone (t_z must be > 0 and the offsets small)");
  return s;
}

void save_model_file(const ConeSensor &s, const std::string &path, const std::string &comment) {
  CalibWriter w(path);
  w.comment(comment.empty() ? "gst-laser3d cone-laser sensor (002 eq. 3-7; X_p = R_y(omega) "
                              "R_x(phi) X_c + [t_x, t_y, t_z])"
                            : comment);
  w.fs() << "cone_half_angle_deg" << s.half_angle_deg << "base_distance_tz_mm" << s.tz_mm
         << "apex_offset_tx_mm" << s.tx_mm << "apex_offset_ty_mm" << s.ty_mm << "axis_tilt_phi_deg"
         << s.phi_deg << "axis_tilt_omega_deg" << s.omega_deg;
  w.commit();
}

/* ---- line-laser models (000) ------------------------------------------------------------ */

LinePolynomialModel read_line_polynomial(const CalibReader &file) {
  check_model_key(file, "polynomial"); /* a plane file is named as one, not by its keys */
  file.only(kLinePolynomialKeys);
  LinePolynomialModel m;
  m.image_width = file.integer("image_width");
  m.image_height = file.integer("image_height");
  if (m.image_width < 1 || m.image_width > 65535) file.fail("image_width", "must be in [1, 65535]");
  if (m.image_height < 1 || m.image_height > 65535)
    file.fail("image_height", "must be in [1, 65535]");
  m.geometry = read_geometry(file);
  const int undistorted = file.integer_or("undistorted", 0);
  if (undistorted != 0 && undistorted != 1) file.fail("undistorted", "must be 0 or 1");
  m.undistorted = undistorted == 1;
  m.reference_across_px = file.real("reference_across_px");
  m.reference_slope = file.real_or("reference_slope", 0.0);
  if (std::abs(m.reference_slope) > 10)
    file.fail("reference_slope", "must be within +-10 (the reference line runs along the image)");
  m.reference_along_px = file.real("reference_along_px");
  m.height_mm = read_coefficients(file, "height_coefficients_mm");
  m.ratio_mm_per_px = read_coefficients(file, "ratio_coefficients_mm_per_px");
  m.line_origin_x_mm = file.real_or("line_origin_x_mm", 0.0);
  if (file.has("x_offset_range_px")) {
    const std::vector<double> r = file.vector("x_offset_range_px", {2});
    if (!(r[0] < r[1])) file.fail("x_offset_range_px", "expected [min, max] with min < max");
    m.x_offset_range_px = std::make_pair(r[0], r[1]);
  }
  return m;
}

LinePolynomialModel load_line_polynomial(const std::string &path) {
  return read_line_polynomial(CalibReader(path));
}

void save_model_file(const LinePolynomialModel &m, const std::string &path, const std::string &comment) {
  CalibWriter w(path);
  w.comment(comment.empty()
                ? "gst-laser3d line-laser polynomial model (000 eq. 1-3): x_offset = across - "
                  "(reference_across_px + reference_slope * y_offset), y_offset = along - "
                  "reference_along_px; z = sum height_coefficients_mm[k] x_offset^k; x = "
                  "line_origin_x_mm + (sum ratio_coefficients_mm_per_px[k] x_offset^k) * "
                  "y_offset; y = 0 (the laser sheet)"
                : comment);
  cv::FileStorage &fs = w.fs();
  fs << "model" << "polynomial";
  fs << "image_width" << m.image_width << "image_height" << m.image_height;
  fs << "profile_geometry" << to_string(m.geometry);
  fs << "undistorted" << (m.undistorted ? 1 : 0);
  fs << "reference_across_px" << m.reference_across_px << "reference_slope" << m.reference_slope
     << "reference_along_px" << m.reference_along_px;
  fs << "height_coefficients_mm" << row_vector(m.height_mm);
  fs << "ratio_coefficients_mm_per_px" << row_vector(m.ratio_mm_per_px);
  fs << "line_origin_x_mm" << m.line_origin_x_mm;
  if (m.x_offset_range_px)
    fs << "x_offset_range_px"
       << row_vector({m.x_offset_range_px->first, m.x_offset_range_px->second});
  w.commit();
}

LaserPlaneModel read_laser_plane(const CalibReader &file) {
  /* the camera may be embedded (its keys beside the plane's) */
  check_model_key(file, "plane");
  file.only(joined(kLaserPlaneKeys, kCameraKeys));
  LaserPlaneModel m;
  const cv::Mat n = file.matrix("laser_plane_normal", 3, 1);
  m.normal = Eigen::Vector3d(n.at<double>(0), n.at<double>(1), n.at<double>(2));
  const double length = m.normal.norm();
  if (std::abs(length - 1.0) > 1e-6)
    file.fail("laser_plane_normal", "must be a unit vector (length " + std::to_string(length) + ")");
  m.normal /= length;
  m.distance_mm = file.real("laser_plane_distance_mm");
  if (std::abs(m.distance_mm) < 1e-6)
    file.fail("laser_plane_distance_mm", "the laser plane passes through the camera centre");
  const cv::Mat r = file.matrix("camera_to_world_rotation", 3, 3);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m.rotation(i, j) = r.at<double>(i, j);
  if (!(m.rotation.transpose() * m.rotation).isApprox(Eigen::Matrix3d::Identity(), 1e-6) ||
      m.rotation.determinant() < 0)
    file.fail("camera_to_world_rotation", "must be a rotation matrix (orthonormal, det +1)");
  const cv::Mat t = file.matrix("camera_to_world_translation_mm", 3, 1);
  m.translation_mm = Eigen::Vector3d(t.at<double>(0), t.at<double>(1), t.at<double>(2));
  m.rms_mm = file.real_or("laser_plane_rms_mm", 0.0);
  m.fit_points = file.integer_or("laser_plane_points", 0);
  if (file.has("camera_matrix")) m.camera = read_camera_model(file);
  return m;
}

LaserPlaneModel load_laser_plane(const std::string &path) { return read_laser_plane(CalibReader(path)); }

void save_model_file(const LaserPlaneModel &m, const std::string &path, const std::string &comment) {
  CalibWriter w(path);
  w.comment(comment.empty() ? "gst-laser3d laser-plane model: sheet n . X = d (camera frame, "
                              "mm); X_world = R X_camera + t (world: x along the laser line, y "
                              "along the belt motion, z up from the belt)"
                            : comment);
  cv::FileStorage &fs = w.fs();
  fs << "model" << "plane";
  fs << "laser_plane_normal" << column(m.normal);
  fs << "laser_plane_distance_mm" << m.distance_mm;
  cv::Mat r(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.at<double>(i, j) = m.rotation(i, j);
  fs << "camera_to_world_rotation" << r;
  fs << "camera_to_world_translation_mm" << column(m.translation_mm);
  fs << "laser_plane_rms_mm" << m.rms_mm << "laser_plane_points" << m.fit_points;
  w.commit();
}

LineModel load_line_model(const std::string &calibration_file, const std::string &camera_file) {
  CalibReader file(calibration_file);
  const std::string model = file.text("model");
  LineModel m;
  if (model == "polynomial") {
    m.kind = LineModelKind::Polynomial;
    m.polynomial = read_line_polynomial(file);
  } else if (model == "plane") {
    m.kind = LineModelKind::Plane;
    m.plane = read_laser_plane(file);
  } else {
    file.fail("model", "must be \"polynomial\" or \"plane\", got \"" + model + "\"");
  }
  if (!camera_file.empty()) {
    m.camera = load_camera_model(camera_file);
  } else if (m.kind == LineModelKind::Plane) {
    if (!m.plane.camera)
      throw CalibrationError(CalibrationError::Kind::MissingKey, calibration_file, "camera_matrix",
                             "the plane model needs the camera: set camera-file, or put the "
                             "camera keys into this file");
    m.camera = m.plane.camera;
  }
  if (m.kind == LineModelKind::Polynomial && m.polynomial.undistorted && !m.camera)
    throw CalibrationError(CalibrationError::Kind::MissingKey, calibration_file, "undistorted",
                           "the model was calibrated on undistorted positions: set camera-file "
                           "to the camera used for the calibration");
  /* Polynomial offsets are pixels of the calibrated size: keep the camera at that size. */
  if (m.kind == LineModelKind::Polynomial && m.camera &&
      (m.camera->width != m.polynomial.image_width ||
       m.camera->height != m.polynomial.image_height))
    m.camera = m.camera->scaled_to(m.polynomial.image_width, m.polynomial.image_height);
  return m;
}

/* ---- height maps ------------------------------------------------------------------------ */

void save_height_map_grid(const HeightMapGrid &g, const std::string &path, const std::string &image_name) {
  CalibWriter w(path);
  w.comment("gst-laser3d height map (scan frame, mm): column c at x = x_first_mm + c * "
            "pixel_size_mm, row r at y = y_first_mm - r * pixel_size_mm (viewed from above, y "
            "up), z = z_offset_mm + value * z_scale_mm, value 0 = no data");
  cv::FileStorage &fs = w.fs();
  if (!image_name.empty()) fs << "image" << image_name;
  fs << "width" << g.width << "height" << g.height << "pixel_size_mm" << g.pixel_mm << "x_first_mm"
     << g.x_first_mm << "y_first_mm" << g.y_first_mm << "z_offset_mm" << g.z_offset_mm << "z_scale_mm"
     << g.z_scale_mm << "no_data_value" << 0 << "frame" << "scan";
  w.commit();
}

void save_height_map_image(const HeightMapGrid &grid, const std::string &path,
                           const std::vector<uint16_t> &values) {
  if (values.size() != size_t(grid.width) * size_t(grid.height))
    throw CalibrationError(CalibrationError::Kind::WriteFailed, path, "",
                           "the map has " + std::to_string(values.size()) + " values for a " +
                               std::to_string(grid.width) + "x" + std::to_string(grid.height) +
                               " grid");
  const cv::Mat map(grid.height, grid.width, CV_16UC1, const_cast<uint16_t *>(values.data()));
  save_png_atomically(map, path);
}

HeightMapGrid load_height_map_grid(const std::string &path) {
  CalibReader file(path);
  file.only(kHeightMapKeys);
  HeightMapGrid g;
  g.width = file.integer("width");
  g.height = file.integer("height");
  if (g.width < 1) file.fail("width", "must be positive");
  if (g.height < 1) file.fail("height", "must be positive");
  g.pixel_mm = file.real("pixel_size_mm");
  if (!(g.pixel_mm > 0)) file.fail("pixel_size_mm", "must be positive");
  g.x_first_mm = file.real("x_first_mm");
  g.y_first_mm = file.real("y_first_mm");
  g.z_offset_mm = file.real("z_offset_mm");
  g.z_scale_mm = file.real("z_scale_mm");
  if (!(g.z_scale_mm > 0)) file.fail("z_scale_mm", "must be positive");
  return g;
}

}  // namespace laser3d
