#include "camera_model.h"

#include <Eigen/Dense>

#include <cmath>
#include <sstream>

namespace laser3d {

namespace {

/* Radial-tangential model and its Jacobian d(distorted)/d(ideal). */
Eigen::Vector2d distort_pinhole(const std::array<double, 8> &k, const Eigen::Vector2d &p,
                                Eigen::Matrix2d *jacobian) {
  const double x = p.x(), y = p.y();
  const double k1 = k[0], k2 = k[1], p1 = k[2], p2 = k[3], k3 = k[4], k4 = k[5], k5 = k[6],
               k6 = k[7];
  const double r2 = x * x + y * y, r4 = r2 * r2, r6 = r4 * r2;
  const double num = 1 + k1 * r2 + k2 * r4 + k3 * r6;
  const double den = 1 + k4 * r2 + k5 * r4 + k6 * r6;
  const double radial = num / den;
  const Eigen::Vector2d d(x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x),
                          y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y);
  if (jacobian) {
    const double dnum = k1 + 2 * k2 * r2 + 3 * k3 * r4; /* d num / d r2 */
    const double dden = k4 + 2 * k5 * r2 + 3 * k6 * r4;
    const double dradial = (dnum * den - num * dden) / (den * den); /* d radial / d r2 */
    const double drx = dradial * 2 * x, dry = dradial * 2 * y;
    (*jacobian)(0, 0) = radial + x * drx + 2 * p1 * y + 6 * p2 * x;
    (*jacobian)(0, 1) = x * dry + 2 * p1 * x + 2 * p2 * y;
    (*jacobian)(1, 0) = y * drx + 2 * p1 * x + 2 * p2 * y;
    (*jacobian)(1, 1) = radial + y * dry + 6 * p1 * y + 2 * p2 * x;
  }
  return d;
}

/* Equidistant fisheye: theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8). */
double fisheye_theta_d(const std::array<double, 8> &k, double theta, double *derivative) {
  const double t2 = theta * theta, t4 = t2 * t2, t6 = t4 * t2, t8 = t4 * t4;
  if (derivative)
    *derivative = 1 + 3 * k[0] * t2 + 5 * k[1] * t4 + 7 * k[2] * t6 + 9 * k[3] * t8;
  return theta * (1 + k[0] * t2 + k[1] * t4 + k[2] * t6 + k[3] * t8);
}

}  // namespace

CameraModel CameraModel::ideal(int width, int height, double f, double cx, double cy) {
  CameraModel m;
  m.width = width;
  m.height = height;
  m.fx = m.fy = f;
  m.cx = cx;
  m.cy = cy;
  m.dist.fill(0);
  return m;
}

CameraModel CameraModel::scaled_to(int new_width, int new_height) const {
  CameraModel m = *this;
  const double sx = double(new_width) / width, sy = double(new_height) / height;
  m.width = new_width;
  m.height = new_height;
  m.fx = fx * sx;
  m.fy = fy * sy;
  m.cx = (cx + 0.5) * sx - 0.5;
  m.cy = (cy + 0.5) * sy - 0.5;
  return m;
}

bool CameraModel::has_distortion() const {
  for (double c : dist)
    if (c != 0) return true;
  return false;
}

Eigen::Vector2d CameraModel::distort(const Eigen::Vector2d &p) const {
  if (lens == LensModel::Pinhole) return distort_pinhole(dist, p, nullptr);
  const double r = p.norm();
  if (r < 1e-300) return p;
  const double theta = std::atan(r);
  return p * (fisheye_theta_d(dist, theta, nullptr) / r);
}

std::optional<Eigen::Vector2d> CameraModel::undistort(const Eigen::Vector2d &d) const {
  if (!has_distortion()) return d;
  if (lens == LensModel::Fisheye) {
    const double theta_d = d.norm();
    if (theta_d < 1e-300) return d;
    /* Newton on theta, started at theta_d (the distortion is a small perturbation). */
    double theta = theta_d;
    double previous_step = HUGE_VAL;
    for (int i = 0; i < 50; ++i) {
      double slope = 0;
      const double f = fisheye_theta_d(dist, theta, &slope) - theta_d;
      if (!(slope > 0)) return std::nullopt;
      const double step = std::abs(f / slope);
      theta -= f / slope;
      /* Quadratic convergence ends at rounding level: stop when the step is at machine
       * precision or stops shrinking (it then only dithers by an ulp). */
      if (step <= 4e-16 * std::max(1.0, theta) || step >= previous_step) break;
      previous_step = step;
    }
    double slope = 0;
    if (!(theta >= 0) || theta >= M_PI / 2 ||
        std::abs(fisheye_theta_d(dist, theta, &slope) - theta_d) > 1e-12 || !(slope > 0))
      return std::nullopt;
    return d * (std::tan(theta) / theta_d);
  }
  /* Pinhole: Newton with the analytic Jacobian. Converges in a few steps inside the model's
   * monotonic range; a solution with a folded Jacobian (det <= 0) is not the physical one. */
  Eigen::Vector2d x = d;
  Eigen::Matrix2d j;
  double previous_step = HUGE_VAL;
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector2d f = distort_pinhole(dist, x, &j) - d;
    const double det = j.determinant();
    if (!(std::abs(det) > 1e-12)) return std::nullopt;
    const Eigen::Vector2d step = j.inverse() * f;
    x -= step;
    if (!x.allFinite()) return std::nullopt;
    /* see the fisheye branch: stop at rounding level or when the step stops shrinking */
    const double step_norm = step.norm();
    if (step_norm <= 4e-16 * std::max(1.0, x.norm()) || step_norm >= previous_step) break;
    previous_step = step_norm;
  }
  const Eigen::Vector2d residual = distort_pinhole(dist, x, &j) - d;
  if (residual.norm() > 1e-12 * std::max(1.0, d.norm()) || !(j.determinant() > 0))
    return std::nullopt;
  return x;
}

std::optional<Eigen::Vector2d> CameraModel::project(const Eigen::Vector3d &point) const {
  if (!(point.z() > 0)) return std::nullopt;
  const Eigen::Vector2d ideal(point.x() / point.z(), point.y() / point.z());
  return normalized_to_pixel(distort(ideal));
}

Eigen::Vector2d CameraModel::normalized_to_pixel(const Eigen::Vector2d &d) const {
  return Eigen::Vector2d(fx * d.x() + cx, fy * d.y() + cy);
}

Eigen::Vector2d CameraModel::pixel_to_distorted(const Eigen::Vector2d &pixel) const {
  return Eigen::Vector2d((pixel.x() - cx) / fx, (pixel.y() - cy) / fy);
}

std::optional<Eigen::Vector2d> CameraModel::pixel_to_normalized(
    const Eigen::Vector2d &pixel) const {
  return undistort(pixel_to_distorted(pixel));
}

std::optional<Eigen::Vector3d> CameraModel::ray(const Eigen::Vector2d &pixel) const {
  const auto n = pixel_to_normalized(pixel);
  if (!n) return std::nullopt;
  return Eigen::Vector3d(n->x(), n->y(), 1.0);
}

}  // namespace laser3d
