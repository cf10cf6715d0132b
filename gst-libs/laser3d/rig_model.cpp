// SPDX-License-Identifier: LGPL-2.1-or-later
#include "rig_model.h"

#include "calib_file.h"

#include <opencv2/core.hpp>

#include <Eigen/Dense>

#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

namespace laser3d {

namespace {

std::string camera_prefix(int i) { return "camera_" + std::to_string(i) + "_"; }

/* The keys a camera may have, without the prefix. */
const char *const kCameraKeys[] = {"name",          "image_width",     "image_height",
                                   "camera_matrix", "distortion_coefficients",
                                   "fisheye_model", "rotation",        "translation_mm",
                                   "reprojection_rms_px"};
const char *const kRigKeys[] = {"rig_format", "camera_count", "calibration_rms_px",
                                "calibration_views", "comment"};

/* Largest deviation of R^T R from I, and det R. */
double orthonormality_error(const Eigen::Matrix3d &r) {
  return (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
}

}  // namespace

Eigen::Isometry3d RigCamera::reference_to_camera() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = rotation;
  t.translation() = translation_mm;
  return t;
}

Rig Rig::load(const std::string &path) {
  CalibReader file(path);
  const int format = file.integer("rig_format");
  if (format != kFormat)
    file.fail("rig_format", "version " + std::to_string(format) +
                                " is not supported (this build reads version 1)");
  const int count = file.integer("camera_count");
  if (count < 2 || count > kMaxCameras)
    file.fail("camera_count", "must be in [2, " + std::to_string(kMaxCameras) + "], got " +
                                  std::to_string(count));
  /* Unknown keys first: a misspelt key would otherwise be reported as a missing one. */
  std::set<std::string> allowed(std::begin(kRigKeys), std::end(kRigKeys));
  for (int i = 0; i < count; ++i)
    for (const char *k : kCameraKeys) allowed.insert(camera_prefix(i) + k);
  for (const std::string &k : file.keys())
    if (!allowed.count(k)) {
      std::string why = "unknown key";
      if (k.rfind("camera_", 0) == 0)
        why += " (camera_count is " + std::to_string(count) + ", cameras are camera_0_ .. camera_" +
               std::to_string(count - 1) + "_)";
      file.fail(k, why);
    }

  Rig rig;
  rig.calibration_rms_px = file.real_or("calibration_rms_px", -1);
  rig.calibration_views = file.integer_or("calibration_views", 0);
  rig.comment = file.text_or("comment", "");
  for (int i = 0; i < count; ++i) {
    const std::string p = camera_prefix(i);
    RigCamera c;
    c.name = file.text_or(p + "name", i == 0 ? "reference" : "camera " + std::to_string(i));
    c.camera = CameraModel::load_from(file, p);
    const cv::Mat r = file.matrix(p + "rotation", 3, 3);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) c.rotation(a, b) = r.at<double>(a, b);
    if (orthonormality_error(c.rotation) > 1e-6 || c.rotation.determinant() < 0)
      file.fail(p + "rotation", "not a rotation matrix (R^T R != I or det R != +1)");
    const std::vector<double> t = file.vector(p + "translation_mm", {3});
    c.translation_mm = Eigen::Vector3d(t[0], t[1], t[2]);
    c.reprojection_rms_px = file.real_or(p + "reprojection_rms_px", -1);
    if (i == 0) {
      if ((c.rotation - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-9)
        file.fail(p + "rotation", "the reference camera (camera 0) must have R = I");
      if (c.translation_mm.norm() > 1e-9)
        file.fail(p + "translation_mm", "the reference camera (camera 0) must have t = 0");
    }
    rig.cameras.push_back(std::move(c));
  }
  return rig;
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
    if (orthonormality_error(c.rotation) > 1e-6 || c.rotation.determinant() < 0)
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

void Rig::save(const std::string &path, const std::string &header) const {
  validate();
  CalibWriter writer(path);
  if (!header.empty()) writer.comment(header);
  writer.comment("Rig file (docs/formats.md): x_camera = R x_reference + t, t in mm; camera 0 is the reference.");
  cv::FileStorage &fs = writer.fs();
  fs << "rig_format" << kFormat << "camera_count" << int(cameras.size());
  if (calibration_rms_px >= 0) fs << "calibration_rms_px" << calibration_rms_px;
  if (calibration_views > 0) fs << "calibration_views" << calibration_views;
  if (!comment.empty()) fs << "comment" << comment;
  for (size_t i = 0; i < cameras.size(); ++i) {
    const RigCamera &c = cameras[i];
    const std::string p = camera_prefix(int(i));
    fs << p + "name" << c.name;
    c.camera.write_to(fs, p);
    cv::Mat r(3, 3, CV_64F), t(3, 1, CV_64F);
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) r.at<double>(a, b) = c.rotation(a, b);
      t.at<double>(a) = c.translation_mm(a);
    }
    fs << p + "rotation" << r << p + "translation_mm" << t;
    if (c.reprojection_rms_px >= 0) fs << p + "reprojection_rms_px" << c.reprojection_rms_px;
  }
  writer.commit();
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
    k.angle_deg = Eigen::AngleAxisd(c.rotation).angle() * 180.0 / M_PI;
    k.rotation_ok = k.min_diagonal > 0.98 && k.max_off_diagonal < 0.17;
    if (nominal_baseline_mm > 0)
      k.baseline_ok = std::abs(k.baseline_mm - nominal_baseline_mm) <= tolerance * nominal_baseline_mm &&
                      k.off_axis_mm <= tolerance * nominal_baseline_mm;
    checks.push_back(k);
  }
  return checks;
}

}  // namespace laser3d
