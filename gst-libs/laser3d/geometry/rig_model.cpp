// SPDX-License-Identifier: LGPL-2.1-or-later
#include "rig_model.h"

#include <laser3d/core/numeric.h>

#include <Eigen/Dense>

#include <cmath>
#include <stdexcept>

namespace laser3d {

bool is_rotation_matrix(const Eigen::Matrix3d &r, double tolerance) {
  return (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= tolerance &&
         r.determinant() > 0;
}

Eigen::Isometry3d RigCamera::reference_to_camera() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = rotation;
  t.translation() = translation_mm;
  return t;
}

void Rig::validate() const {
  if (cameras.size() < 2 || cameras.size() > size_t(kMaxCameras))
    throw std::invalid_argument("a rig needs 2 to " + std::to_string(kMaxCameras) + " cameras, got " +
                                std::to_string(cameras.size()));
  for (size_t i = 0; i < cameras.size(); ++i) {
    const RigCamera &c = cameras[i];
    const std::string who = "rig camera " + std::to_string(i) + " (" + c.name + ")";
    if (!c.rotation.allFinite() || !c.translation_mm.allFinite())
      throw std::invalid_argument(who + ": non-finite pose");
    if (!is_rotation_matrix(c.rotation))
      throw std::invalid_argument(who + ": rotation is not a rotation matrix");
    if (i == 0 && ((c.rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-9 ||
                   c.translation_mm.norm() > 1e-9))
      throw std::invalid_argument(who + ": the reference camera must have the identity pose");
    if (i > 0 && c.centre_mm().norm() < 1e-6)
      throw std::invalid_argument(who + ": same centre as the reference (no baseline)");
    if (c.camera.width < 1 || c.camera.height < 1 || !(c.camera.fx > 0) || !(c.camera.fy > 0))
      throw std::invalid_argument(who + ": bad intrinsics");
  }
}

std::vector<RigCheck> check_rig(const Rig &rig, double nominal_baseline_mm, double tolerance) {
  std::vector<RigCheck> checks;
  for (int i = 1; i < rig.size(); ++i) {
    const RigCamera &c = rig.cameras[size_t(i)];
    RigCheck k;
    k.camera = i;
    /* the camera centre, not t: with toe-in, t = -R C has a component B sin(toe) along z (7.8 mm
     * at 6 deg), while the centre of a '+' camera lies along one axis whatever its angle */
    const Eigen::Vector3d t = c.centre_mm();
    k.baseline_mm = t.norm();
    t.cwiseAbs().maxCoeff(&k.main_axis);
    for (int a = 0; a < 3; ++a)
      if (a != k.main_axis) k.off_axis_mm = std::max(k.off_axis_mm, std::abs(t(a)));
    k.min_diagonal = c.rotation.diagonal().minCoeff();
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        if (a != b) k.max_off_diagonal = std::max(k.max_off_diagonal, std::abs(c.rotation(a, b)));
    k.angle_deg = Eigen::AngleAxisd(c.rotation).angle() / kDeg;
    k.rotation_ok = k.min_diagonal > 0.98 && k.max_off_diagonal < 0.17;
    if (nominal_baseline_mm > 0)
      k.baseline_ok = std::abs(k.baseline_mm - nominal_baseline_mm) <= tolerance * nominal_baseline_mm &&
                      k.off_axis_mm <= tolerance * nominal_baseline_mm;
    checks.push_back(k);
  }
  return checks;
}

}  // namespace laser3d
