// SPDX-License-Identifier: LGPL-2.1-or-later
/* gst-laser3d: calibration of an N-camera rig from checkerboard views taken at the same
 * instants (001 sections 3.5-3.6 and 4.1.2).
 *
 *  1. Every camera's intrinsics from its own views (calibration.h: cv::calibrateCamera or
 *     cv::fisheye::calibrate, bad views rejected).
 *  2. Every camera's pose relative to the reference (camera 0) from the views both saw:
 *     cv::stereoCalibrate (cv::fisheye::stereoCalibrate) with the intrinsics fixed, OpenCV's
 *     convention x_camera = R x_reference + t (rig_model.h).
 *  3. A joint refinement of all camera poses, all board poses and (refine_intrinsics) every
 *     camera's intrinsics together: Levenberg-Marquardt over the reprojection error of every
 *     corner in every camera that saw it. The board poses tie the cameras together, which
 *     constrains each camera's focal length and distortion better than its own views alone.
 *     The Jacobian is block sparse (a corner depends on its board's 6, its camera's 6 pose and
 *     its camera's 8-9 intrinsic parameters), so the normal equations are assembled block by
 *     block from numerical derivatives of CameraModel::project (the model every element uses). A view
 *     whose RMS exceeds both `reject_above_px` and `reject_factor` x the median is dropped and
 *     the refinement repeated, worst first. The pose uncertainties are the square roots of the
 *     diagonal of sigma^2 (J^T J)^-1, sigma^2 = residual sum of squares / (observations -
 *     parameters).
 *  4. 001's sanity checks (rig_model.h check_rig): translations near the nominal baseline along
 *     one axis, rotation diagonals above 0.98.
 */
#pragma once

#include <laser3d/calibration/calibration.h>
#include <laser3d/geometry/rig_model.h>

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace laser3d {

struct RigCalibrationOptions {
  BoardSpec board{8, 6, 20.0};             /* 001: 9 x 7 squares of 20 mm */
  CameraCalibrationOptions camera;         /* intrinsics: lens model and view rejection */
  double reject_above_px = 1.0;            /* joint refinement: a view is bad only above this... */
  double reject_factor = 3.0;              /* ...and above this multiple of the median view RMS */
  int min_views = 4;                       /* views every non-reference camera must share with 0 */
  int max_iterations = 100;
  bool refine_intrinsics = true;           /* the joint refinement adjusts the intrinsics too */
  std::vector<std::string> names;          /* camera names for the rig file (optional) */
};

/* A view of the joint refinement. */
struct RigViewReport {
  std::string name;
  bool used = false;
  int cameras = 0;                  /* cameras that found the board */
  double rms_px = 0;                /* over all its cameras' corners, final poses */
  std::vector<double> camera_rms_px; /* per camera (NaN: board not found there) */
  std::string note;                 /* why it was not used */
};

struct RigCameraReport {
  CameraCalibration intrinsics;     /* step 1, with its per-view report */
  double stereo_rms_px = 0;         /* step 2: cv::stereoCalibrate's RMS (camera 0: 0) */
  int stereo_views = 0;
  double joint_rms_px = 0;          /* step 3: this camera's corners in the used views */
  int joint_views = 0;
  Eigen::Vector3d rotation_sigma_deg = Eigen::Vector3d::Zero();    /* 1 sigma, rotation vector */
  Eigen::Vector3d translation_sigma_mm = Eigen::Vector3d::Zero();  /* 1 sigma */
  double focal_sigma_px = 0, centre_sigma_px = 0;                   /* 1 sigma (fx; max of cx, cy) */
};

struct RigCalibration {
  Rig rig;                          /* the result: intrinsics + refined poses */
  std::vector<RigCameraReport> cameras;
  std::vector<RigViewReport> views;
  double rms_px = 0;                /* joint, all used corners */
  int used_views = 0;
  int iterations = 0;
};

/* views[c][v]: camera c's view v (same instant for every camera; corners empty when the board
 * was not found). Throws std::runtime_error with a one-line reason (too few views, a camera
 * sharing too few views with the reference, OpenCV failure). */
RigCalibration calibrate_rig(const std::vector<std::vector<CalibrationView>> &views,
                             const std::vector<cv::Size> &image_sizes, const RigCalibrationOptions &options);

/* A readable multi-line report: per camera (intrinsics, stereo and joint RMS, pose and its
 * uncertainty, 001's checks), per view. `nominal_baseline_mm` <= 0: baselines not checked. */
std::string format_rig_report(const RigCalibration &calibration, double nominal_baseline_mm);

}  // namespace laser3d
