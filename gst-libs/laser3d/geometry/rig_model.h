// SPDX-License-Identifier: LGPL-2.1-or-later
/* gst-laser3d: the multi-camera rig (001).
 *
 * A rig is N cameras; camera 0 is the reference. Every camera has its intrinsics (CameraModel:
 * pinhole + OpenCV distortion or fisheye, at its calibrated image size) and its pose relative to
 * the reference, in OpenCV's stereo convention (cv::stereoCalibrate's R, T):
 *
 *     x_camera = R x_reference + t        (mm; R a rotation matrix, t in mm)
 *
 * so the camera centre in the reference frame is C = -R^T t. The reference has R = I, t = 0.
 * Frames are OpenCV's: x right, y down, z along the optical axis.
 *
 * The model knows no file format: calibration/rig_file.h reads and writes the rig file.
 */
#pragma once

#include <laser3d/geometry/camera_model.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace laser3d {

struct RigCamera {
  std::string name;                                         /* "centre", "left", ... */
  CameraModel camera;                                       /* at its calibrated size */
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();   /* R: reference -> camera */
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero(); /* t */
  double reprojection_rms_px = -1;                          /* < 0: unknown */

  /* Camera centre in the reference frame, C = -R^T t (mm). */
  Eigen::Vector3d centre_mm() const { return -rotation.transpose() * translation_mm; }
  /* x_camera = reference_to_camera() * x_reference. */
  Eigen::Isometry3d reference_to_camera() const;
};

struct Rig {
  std::vector<RigCamera> cameras; /* [0] = reference */
  double calibration_rms_px = -1; /* < 0: unknown */
  int calibration_views = 0;
  std::string comment;

  static constexpr int kMaxCameras = 16;

  /* Consistency (at least 2 cameras, reference at the identity, rotations orthonormal);
   * throws std::invalid_argument with a one-line reason. */
  void validate() const;

  int size() const { return int(cameras.size()); }
  /* Distance of camera i's centre from the reference centre, mm. */
  double baseline_mm(int i) const { return cameras.at(size_t(i)).centre_mm().norm(); }
};

/* R^T R = I within `tolerance` (largest element of the difference) and det R = +1. */
bool is_rotation_matrix(const Eigen::Matrix3d &r, double tolerance = 1e-6);

/* 001's sanity checks of a calibrated rig (section 4.1.2): every camera's translation close to
 * the nominal baseline and mostly along one axis, and a rotation of less than about 10 deg
 * (diagonal elements > 0.98, off-diagonal magnitudes < 0.17). The translation is checked on the
 * camera centre C = -R^T t: 001 checked t itself, which for a toed-in camera has a component
 * B sin(toe) along its optical axis (7.8 mm for 75 mm at 6 deg) while C stays on one axis. */
struct RigCheck {
  int camera = 0;
  double baseline_mm = 0;        /* |C| */
  int main_axis = 0;             /* axis of the largest |C| component (0 x, 1 y, 2 z) */
  double off_axis_mm = 0;        /* largest |C| component along the other axes */
  double min_diagonal = 1;       /* min(r11, r22, r33) */
  double max_off_diagonal = 0;   /* max |r_ij|, i != j */
  double angle_deg = 0;          /* rotation angle */
  bool baseline_ok = true;       /* within `baseline_tolerance` of the nominal (if given) */
  bool rotation_ok = true;       /* diagonal > 0.98 and off-diagonal < 0.17 */
};
/* nominal_baseline_mm <= 0: the baseline is reported, not checked. `tolerance` is relative
 * (0.1 = +-10 %), the off-axis components must stay below tolerance * nominal too. */
std::vector<RigCheck> check_rig(const Rig &rig, double nominal_baseline_mm, double tolerance = 0.1);

}  // namespace laser3d
