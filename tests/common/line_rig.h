/* An analytic line-laser rig for the line-scanner tests (000 geometry): a camera above and
 * behind a vertical laser sheet y = 0 over a belt z = 0, world frame as in line_models.h.
 * Profiles are made by projecting exact sheet points with laser3d::CameraModel, so the tests
 * know the answer to machine precision. Header-only; used by tests/unit and tests/elements. */
#pragma once

#include <laser3d/geometry/camera_model.h>
#include <laser3d/geometry/line_models.h>
#include <laser3d/gst/media.h>

#include <Eigen/Geometry>

#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <vector>

namespace laser3d::test {

struct LineRig {
  CameraModel camera;
  Eigen::Isometry3d camera_to_world = Eigen::Isometry3d::Identity();
  ProfileGeometry geometry = ProfileGeometry::Columns;

  /* Camera at (x_c, -back, up) mm looking at (x_c, 0, 0), no roll for geometry=columns (the
   * line runs across the image) and rolled by 90 deg about the optical axis for geometry=rows
   * (the line runs down the image). Barrel distortion like a cheap webcam. */
  static LineRig conveyor(ProfileGeometry geometry = ProfileGeometry::Columns, bool distortion = true,
                          double back = 200, double up = 250, double x_c = 5, int width = 640,
                          int height = 480, double f = 520) {
    LineRig rig;
    rig.geometry = geometry;
    rig.camera = CameraModel::ideal(width, height, f, (width - 1) * 0.5 + 3.2,
                                    (height - 1) * 0.5 - 2.1);
    rig.camera.fy = f * 1.002;
    if (distortion) rig.camera.dist = {-0.12, 0.05, 0.0005, -0.0003, 0, 0, 0, 0};
    const Eigen::Vector3d centre(x_c, -back, up), target(x_c, 0, 0);
    const Eigen::Vector3d z = (target - centre).normalized();
    Eigen::Vector3d x(1, 0, 0);
    Eigen::Vector3d y = z.cross(x);
    if (geometry == ProfileGeometry::Rows) {
      /* roll 90 deg: image x points along -(old y), image y along old x */
      const Eigen::Vector3d old_x = x, old_y = y;
      x = -old_y;
      y = old_x;
    }
    Eigen::Matrix3d r;
    r.col(0) = x;
    r.col(1) = y;
    r.col(2) = z;
    rig.camera_to_world.linear() = r;
    rig.camera_to_world.translation() = centre;
    return rig;
  }

  /* The true laser sheet y = 0 as a plane model (camera frame). */
  LaserPlaneModel plane_model() const {
    LaserPlaneModel m;
    /* world sheet n_w . X_w = 0 with X_w = R X_c + t:  (R^T n_w) . X_c = -n_w . t */
    const Eigen::Vector3d n_w = Eigen::Vector3d::UnitY();
    m.normal = camera_to_world.linear().transpose() * n_w;
    m.distance_mm = -n_w.dot(camera_to_world.translation());
    m.set_camera_to_world(camera_to_world);
    return m;
  }

  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d &world) const {
    return camera.project(camera_to_world.inverse() * world);
  }

  /* (along, across) of a world point. */
  std::optional<Eigen::Vector2d> along_across(const Eigen::Vector3d &world) const {
    const auto uv = project(world);
    if (!uv) return std::nullopt;
    return pixel_along_across(geometry, *uv);
  }

  /* The world point of the sheet surface z = height(x) seen by profile sample `index`: the x
   * where the projected along coordinate equals index, found by bracketing and bisection; of
   * several such points (behind a step of the surface) the one nearest to the camera, which
   * is the visible one. NaN when the sample sees no surface point in [x_min, x_max]. */
  Eigen::Vector3d sheet_point_for_sample(const std::function<double(double)> &height, double index,
                                         double x_min = -400, double x_max = 400) const {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    auto f = [&](double x) -> double {
      const auto aa = along_across(Eigen::Vector3d(x, 0, height(x)));
      return aa ? aa->x() - index : nan;
    };
    Eigen::Vector3d best(nan, nan, nan);
    double best_distance = std::numeric_limits<double>::infinity();
    double a = x_min, fa = f(a);
    for (double b = x_min + 2; b <= x_max; b += 2) {
      const double fb = f(b);
      if (std::isfinite(fa) && std::isfinite(fb) && (fa <= 0) != (fb <= 0)) {
        double lo = a, hi = b, flo = fa;
        for (int it = 0; it < 200 && hi - lo > 1e-12; ++it) {
          const double mid = 0.5 * (lo + hi), fm = f(mid);
          if ((fm <= 0) == (flo <= 0)) {
            lo = mid;
            flo = fm;
          } else {
            hi = mid;
          }
        }
        const double x = 0.5 * (lo + hi);
        const Eigen::Vector3d p(x, 0, height(x));
        const double distance = (p - camera_to_world.translation()).norm();
        /* a root on a jump of the surface (an edge) is not a surface point */
        if (std::abs(f(x)) < 1e-6 && distance < best_distance) {
          best = p;
          best_distance = distance;
        }
      }
      a = b;
      fa = fb;
    }
    return best;
  }

  int samples() const { return geometry == ProfileGeometry::Rows ? camera.height : camera.width; }
  int across_extent() const {
    return geometry == ProfileGeometry::Rows ? camera.width : camera.height;
  }

  /* One profile (positions, NaN = none) of the surface and the world points behind it. */
  std::vector<float> profile(const std::function<double(double)> &height,
                             std::vector<Eigen::Vector3d> *truth = nullptr) const {
    std::vector<float> positions(size_t(samples()), std::numeric_limits<float>::quiet_NaN());
    if (truth) truth->assign(positions.size(), Eigen::Vector3d::Constant(std::nan("")));
    for (int i = 0; i < samples(); ++i) {
      const Eigen::Vector3d p = sheet_point_for_sample(height, i);
      if (!p.allFinite()) continue;
      const auto aa = along_across(p);
      if (!aa || aa->y() < 0 || aa->y() > across_extent() - 1) continue;
      positions[size_t(i)] = float(aa->y());
      if (truth) (*truth)[size_t(i)] = p;
    }
    return positions;
  }

  /* ProfileInfo of this rig's profiles. */
  ProfileInfo profile_info(int fps_n = 30) const {
    ProfileInfo info;
    info.samples = samples();
    info.geometry = geometry;
    info.image_width = camera.width;
    info.image_height = camera.height;
    info.fps_n = fps_n;
    info.fps_d = 1;
    return info;
  }
};

}  // namespace laser3d::test
