// SPDX-License-Identifier: LGPL-2.1-or-later
#include "rig_file.h"

#include "calib_file.h"
#include "model_files.h"

#include <laser3d/core/known_keys.h>

#include <opencv2/core.hpp>

#include <algorithm>
#include <string>
#include <vector>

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

}  // namespace

Rig load_rig(const std::string &path) {
  CalibReader file(path);
  const int format = file.integer("rig_format");
  if (format != kRigFileFormat)
    file.fail("rig_format", "version " + std::to_string(format) + " is not supported (this build reads version " +
                                std::to_string(kRigFileFormat) + ")");
  const int count = file.integer("camera_count");
  if (count < 2 || count > Rig::kMaxCameras)
    file.fail("camera_count", "must be in [2, " + std::to_string(Rig::kMaxCameras) + "], got " +
                                  std::to_string(count));
  /* Unknown keys first: a misspelt key would otherwise be reported as a missing one. */
  std::vector<std::string> allowed(std::begin(kRigKeys), std::end(kRigKeys));
  for (int i = 0; i < count; ++i)
    for (const char *k : kCameraKeys) allowed.push_back(camera_prefix(i) + k);
  for (const std::string &k : file.keys())
    if (std::find(allowed.begin(), allowed.end(), k) == allowed.end()) {
      std::string why = unknown_key_message(k, allowed);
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
    c.camera = read_camera_model(file, p);
    const cv::Mat r = file.matrix(p + "rotation", 3, 3);
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) c.rotation(a, b) = r.at<double>(a, b);
    if (!is_rotation_matrix(c.rotation))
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

void save_model_file(const Rig &rig, const std::string &path, const std::string &header) {
  rig.validate();
  CalibWriter writer(path);
  if (!header.empty()) writer.comment(header);
  writer.comment("Rig file (docs/formats.md): x_camera = R x_reference + t, t in mm; camera 0 is the reference.");
  cv::FileStorage &fs = writer.fs();
  fs << "rig_format" << kRigFileFormat << "camera_count" << rig.size();
  if (rig.calibration_rms_px >= 0) fs << "calibration_rms_px" << rig.calibration_rms_px;
  if (rig.calibration_views > 0) fs << "calibration_views" << rig.calibration_views;
  if (!rig.comment.empty()) fs << "comment" << rig.comment;
  for (int i = 0; i < rig.size(); ++i) {
    const RigCamera &c = rig.cameras[size_t(i)];
    const std::string p = camera_prefix(i);
    fs << p + "name" << c.name;
    write_camera_model(fs, c.camera, p);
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

}  // namespace laser3d
