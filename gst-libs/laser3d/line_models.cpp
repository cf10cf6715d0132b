#include "line_models.h"

#include "calib_file.h"
#include "meta.h"

#include <Eigen/Dense>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <sstream>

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

void check_model_key(const CalibReader &file, const char *expected) {
  const std::string model = file.text("model");
  if (model != expected)
    file.fail("model", std::string("expected \"") + expected + "\", got \"" + model + "\"");
}

}  // namespace

Eigen::Vector2d rescale_pixel(const Eigen::Vector2d &uv, int from_width, int from_height,
                              int to_width, int to_height) {
  if (from_width == to_width && from_height == to_height) return uv;
  const double sx = double(to_width) / from_width, sy = double(to_height) / from_height;
  return Eigen::Vector2d((uv.x() + 0.5) * sx - 0.5, (uv.y() + 0.5) * sy - 0.5);
}

double evaluate_polynomial(const std::vector<double> &c, double x) {
  double y = 0;
  for (size_t k = c.size(); k-- > 0;) y = y * x + c[k];
  return y;
}

/* ---- polynomial model (000 eq. 1-3) ---------------------------------------------------- */

LinePolynomialModel::Offsets LinePolynomialModel::offsets(const Eigen::Vector2d &aa) const {
  const double y_offset = aa.x() - reference_along_px;
  const double reference = reference_across_px + reference_slope * y_offset;
  return Offsets{aa.y() - reference, y_offset};
}

Eigen::Vector3d LinePolynomialModel::world_point(const Offsets &o) const {
  const double z = evaluate_polynomial(height_mm, o.x_offset);          /* eq. 1 */
  const double ratio = evaluate_polynomial(ratio_mm_per_px, o.x_offset); /* eq. 3 */
  const double x = line_origin_x_mm + ratio * o.y_offset;              /* eq. 2 */
  return Eigen::Vector3d(x, 0.0, z);
}

bool LinePolynomialModel::in_range(double x_offset, double margin) const {
  if (!x_offset_range_px) return true;
  const double lo = x_offset_range_px->first, hi = x_offset_range_px->second;
  const double pad = margin * (hi - lo);
  return x_offset >= lo - pad && x_offset <= hi + pad;
}

LinePolynomialModel LinePolynomialModel::read(const CalibReader &file) {
  check_model_key(file, "polynomial");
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

LinePolynomialModel LinePolynomialModel::load(const std::string &path) {
  return read(CalibReader(path));
}

void LinePolynomialModel::save(const std::string &path, const std::string &comment) const {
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
  fs << "image_width" << image_width << "image_height" << image_height;
  fs << "profile_geometry" << to_string(geometry);
  fs << "undistorted" << (undistorted ? 1 : 0);
  fs << "reference_across_px" << reference_across_px << "reference_slope" << reference_slope
     << "reference_along_px" << reference_along_px;
  fs << "height_coefficients_mm" << row_vector(height_mm);
  fs << "ratio_coefficients_mm_per_px" << row_vector(ratio_mm_per_px);
  fs << "line_origin_x_mm" << line_origin_x_mm;
  if (x_offset_range_px)
    fs << "x_offset_range_px"
       << row_vector({x_offset_range_px->first, x_offset_range_px->second});
  w.commit();
}

/* ---- laser-plane model ------------------------------------------------------------------ */

Eigen::Isometry3d LaserPlaneModel::camera_to_world() const {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = rotation;
  pose.translation() = translation_mm;
  return pose;
}

void LaserPlaneModel::set_camera_to_world(const Eigen::Isometry3d &pose) {
  rotation = pose.linear();
  translation_mm = pose.translation();
}

std::optional<Eigen::Vector3d> LaserPlaneModel::intersect_ray(const Eigen::Vector3d &ray) const {
  /* n . (s r) = d  ->  s = d / (n . r) */
  const double denominator = normal.dot(ray);
  if (std::abs(denominator) < 1e-12 * ray.norm()) return std::nullopt;
  const double s = distance_mm / denominator;
  if (!(s > 0)) return std::nullopt;
  return Eigen::Vector3d(s * ray);
}

Eigen::Hyperplane<double, 3> LaserPlaneModel::world_plane() const {
  Eigen::Hyperplane<double, 3> plane(normal, -distance_mm);
  plane.transform(rotation, Eigen::Isometry);
  plane.offset() -= plane.normal().dot(translation_mm);
  return plane;
}

LaserPlaneModel LaserPlaneModel::read(const CalibReader &file) {
  check_model_key(file, "plane");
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
  if (file.has("camera_matrix")) m.camera = CameraModel::load(file.path());
  return m;
}

LaserPlaneModel LaserPlaneModel::load(const std::string &path) { return read(CalibReader(path)); }

void LaserPlaneModel::save(const std::string &path, const std::string &comment) const {
  CalibWriter w(path);
  w.comment(comment.empty() ? "gst-laser3d laser-plane model: sheet n . X = d (camera frame, "
                              "mm); X_world = R X_camera + t (world: x along the laser line, y "
                              "along the belt motion, z up from the belt)"
                            : comment);
  cv::FileStorage &fs = w.fs();
  fs << "model" << "plane";
  fs << "laser_plane_normal" << column(normal);
  fs << "laser_plane_distance_mm" << distance_mm;
  cv::Mat r(3, 3, CV_64F);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r.at<double>(i, j) = rotation(i, j);
  fs << "camera_to_world_rotation" << r;
  fs << "camera_to_world_translation_mm" << column(translation_mm);
  fs << "laser_plane_rms_mm" << rms_mm << "laser_plane_points" << fit_points;
  w.commit();
}

/* ---- either model ----------------------------------------------------------------------- */

LineModel LineModel::load(const std::string &calibration_file, const std::string &camera_file) {
  CalibReader file(calibration_file);
  const std::string model = file.text("model");
  LineModel m;
  if (model == "polynomial") {
    m.kind = LineModelKind::Polynomial;
    m.polynomial = LinePolynomialModel::read(file);
  } else if (model == "plane") {
    m.kind = LineModelKind::Plane;
    m.plane = LaserPlaneModel::read(file);
  } else {
    file.fail("model", "must be \"polynomial\" or \"plane\", got \"" + model + "\"");
  }
  if (!camera_file.empty()) {
    m.camera = CameraModel::load(camera_file);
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

int LineModel::calibrated_width() const {
  if (kind == LineModelKind::Polynomial) return polynomial.image_width;
  return camera ? camera->width : 0;
}

int LineModel::calibrated_height() const {
  if (kind == LineModelKind::Polynomial) return polynomial.image_height;
  return camera ? camera->height : 0;
}

std::optional<Eigen::Vector3d> LineModel::world_point(const Eigen::Vector2d &pixel,
                                                      ProfileGeometry geometry,
                                                      bool already_undistorted) const {
  if (kind == LineModelKind::Plane) {
    std::optional<Eigen::Vector3d> ray;
    if (already_undistorted) {
      const Eigen::Vector2d n = camera->pixel_to_distorted(pixel); /* K^-1 only */
      ray = Eigen::Vector3d(n.x(), n.y(), 1.0);
    } else {
      ray = camera->ray(pixel);
    }
    if (!ray) return std::nullopt;
    const auto camera_point = plane.intersect_ray(*ray);
    if (!camera_point) return std::nullopt;
    return Eigen::Vector3d(plane.rotation * *camera_point + plane.translation_mm);
  }
  /* Polynomial: bring the pixel into the image the offsets were calibrated in. */
  Eigen::Vector2d model_pixel = pixel;
  if (polynomial.undistorted && !already_undistorted) {
    const auto n = camera->pixel_to_normalized(pixel);
    if (!n) return std::nullopt;
    model_pixel = camera->normalized_to_pixel(*n);
  } else if (!polynomial.undistorted && already_undistorted && camera) {
    model_pixel = camera->normalized_to_pixel(camera->distort(camera->pixel_to_distorted(pixel)));
  }
  const auto o = polynomial.offsets(pixel_along_across(geometry, model_pixel));
  if (!polynomial.in_range(o.x_offset)) return std::nullopt;
  return polynomial.world_point(o);
}

double travel_from_time(double speed_mm_per_s, GstClockTime pts, GstClockTime start) {
  if (!GST_CLOCK_TIME_IS_VALID(pts) || !GST_CLOCK_TIME_IS_VALID(start)) return 0.0;
  /* signed difference: a buffer stamped before `start` lies behind the scan origin */
  const double dt = (double(pts) - double(start)) / double(GST_SECOND);
  return speed_mm_per_s * dt; /* 000 eq. 4 */
}

/* ---- height maps ------------------------------------------------------------------------ */

uint16_t HeightMapGrid::value_of_z(double z) const {
  const double v = std::round((z - z_offset_mm) / z_scale_mm);
  if (!(v >= 1)) return 1; /* also NaN-safe: callers skip NaN before */
  if (v > 65535) return 65535;
  return uint16_t(v);
}

void HeightMapGrid::set_caps_fields(GstStructure *s) const {
  gst_structure_set(s, "heightmap-pixel-size", G_TYPE_DOUBLE, pixel_mm, "heightmap-x-first",
                    G_TYPE_DOUBLE, x_first_mm, "heightmap-y-first", G_TYPE_DOUBLE, y_first_mm,
                    "heightmap-z-offset", G_TYPE_DOUBLE, z_offset_mm, "heightmap-z-scale",
                    G_TYPE_DOUBLE, z_scale_mm, nullptr);
}

std::optional<HeightMapGrid> HeightMapGrid::from_caps_fields(const GstStructure *s,
                                                             std::string *why) {
  HeightMapGrid g;
  if (!gst_structure_get_int(s, "width", &g.width) ||
      !gst_structure_get_int(s, "height", &g.height) ||
      !gst_structure_get_double(s, "heightmap-pixel-size", &g.pixel_mm) ||
      !gst_structure_get_double(s, "heightmap-x-first", &g.x_first_mm) ||
      !gst_structure_get_double(s, "heightmap-y-first", &g.y_first_mm) ||
      !gst_structure_get_double(s, "heightmap-z-offset", &g.z_offset_mm) ||
      !gst_structure_get_double(s, "heightmap-z-scale", &g.z_scale_mm) || !(g.pixel_mm > 0) ||
      !(g.z_scale_mm > 0)) {
    if (why) *why = "caps lack the heightmap-* fields (not the output of heightmap)";
    return std::nullopt;
  }
  return g;
}

void HeightMapGrid::save(const std::string &path, const std::string &image_name) const {
  CalibWriter w(path);
  w.comment("gst-laser3d height map (scan frame, mm): column c at x = x_first_mm + c * "
            "pixel_size_mm, row r at y = y_first_mm - r * pixel_size_mm (viewed from above, y "
            "up), z = z_offset_mm + value * z_scale_mm, value 0 = no data");
  cv::FileStorage &fs = w.fs();
  if (!image_name.empty()) fs << "image" << image_name;
  fs << "width" << width << "height" << height << "pixel_size_mm" << pixel_mm << "x_first_mm"
     << x_first_mm << "y_first_mm" << y_first_mm << "z_offset_mm" << z_offset_mm << "z_scale_mm"
     << z_scale_mm << "no_data_value" << 0 << "frame" << "scan";
  w.commit();
}

void HeightMapGrid::save_image(const std::string &path, const std::vector<uint16_t> &values) const {
  if (values.size() != size_t(width) * size_t(height))
    throw CalibrationError(CalibrationError::Kind::WriteFailed, path, "",
                           "the map has " + std::to_string(values.size()) + " values for a " +
                               std::to_string(width) + "x" + std::to_string(height) + " grid");
  std::vector<uchar> png;
  try {
    const cv::Mat map(height, width, CV_16UC1, const_cast<uint16_t *>(values.data()));
    cv::imencode(".png", map, png);
  } catch (const cv::Exception &e) {
    throw CalibrationError(CalibrationError::Kind::WriteFailed, path, "", e.err);
  }
  std::string error;
  if (!write_file_atomically(
          path, [&](FILE *f) { return std::fwrite(png.data(), 1, png.size(), f) == png.size(); },
          &error))
    throw CalibrationError(CalibrationError::Kind::WriteFailed, path, "", error);
}

HeightMapGrid HeightMapGrid::load(const std::string &path) {
  CalibReader file(path);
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

/* ---- encoder position meta -------------------------------------------------------------- */

void register_scan_position_meta() {
  static gsize once = 0;
  if (g_once_init_enter(&once)) {
    static const gchar *no_tags[] = {nullptr};
    gst_meta_register_custom(kScanPositionMeta, no_tags, nullptr, nullptr, nullptr);
    g_once_init_leave(&once, 1);
  }
}

void attach_scan_position(GstBuffer *buffer, double position_mm) {
  register_scan_position_meta();
  GstCustomMeta *meta = gst_buffer_add_custom_meta(buffer, kScanPositionMeta);
  if (meta)
    gst_structure_set(gst_custom_meta_get_structure(meta), "position-mm", G_TYPE_DOUBLE,
                      position_mm, nullptr);
}

std::optional<double> find_scan_position(GstBuffer *buffer) {
  register_scan_position_meta();
  const GstStructure *s = find_structure_meta(buffer, kScanPositionMeta);
  double position = 0;
  if (!s || !gst_structure_get_double(s, "position-mm", &position) || !std::isfinite(position))
    return std::nullopt;
  return position;
}

}  // namespace laser3d
