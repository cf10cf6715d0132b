// SPDX-License-Identifier: LGPL-2.1-or-later
/* gst-laser3d: the rig file (docs/formats.md, "Rig file") of a multi-camera rig
 * (geometry/rig_model.h).
 *
 * An OpenCV FileStorage (YAML or XML) of top-level keys, the camera files' keys
 * (model_files.h) with a prefix `camera_<i>_`:
 *
 *   rig_format: 1
 *   camera_count: 5
 *   camera_0_name: "centre"                      optional
 *   camera_0_image_width / camera_0_image_height
 *   camera_0_camera_matrix                       3x3
 *   camera_0_distortion_coefficients             4, 5 or 8 (4 with fisheye_model 1)
 *   camera_0_fisheye_model                       optional, 0/1
 *   camera_0_rotation                            3x3, reference -> camera
 *   camera_0_translation_mm                      3x1
 *   camera_0_reprojection_rms_px                 optional, written by laser3d-calibrate-rig
 *   calibration_rms_px, calibration_views, comment    optional
 *
 * Reading refuses unknown keys (a misspelt key must not silently keep a default), missing keys,
 * a rotation that is not orthonormal with determinant +1, and a reference camera whose pose is
 * not the identity; every error is one CalibrationError naming the file and the key.
 */
#pragma once

#include <laser3d/geometry/rig_model.h>

#include <string>

namespace laser3d {

inline constexpr int kRigFileFormat = 1; /* rig_format */

/* Throws CalibrationError naming the file and the key. */
Rig load_rig(const std::string &path);
/* Written atomically (temporary file + rename) after Rig::validate() (which throws
 * std::invalid_argument); `header` goes on top as a comment. */
void save_model_file(const Rig &rig, const std::string &path, const std::string &header = "");

}  // namespace laser3d
