#include "line_models.h"

#include <Eigen/Dense>

#include <cmath>
#include <sstream>

namespace laser3d {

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

/* ---- either model ----------------------------------------------------------------------- */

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

/* ---- height maps ------------------------------------------------------------------------ */

uint16_t HeightMapGrid::value_of_z(double z) const {
  const double v = std::round((z - z_offset_mm) / z_scale_mm);
  if (!(v >= 1)) return 1; /* also NaN-safe: callers skip NaN before */
  if (v > 65535) return 65535;
  return uint16_t(v);
}

}  // namespace laser3d
