// SPDX-License-Identifier: LGPL-2.1-or-later
/* multiviewstereo: one precomputed LUT per camera that resamples its image into the virtual
 * camera of the plane sweep (plane_sweep.h): the reference camera's orientation and pinhole
 * matrix K_v (the reference's own fx, fy, cx, cy), the camera's own centre. The chain per
 * virtual pixel (x, y), in double precision, quantised once:
 *
 *   d_ref = K_v^-1 [x y 1]^T  ->  d_cam = R d_ref  (rig_model.h: x_cam = R x_ref + t)
 *   ->  OpenCV distortion of (d_cam.x / d_cam.z, d_cam.y / d_cam.z) (CameraModel::distort)
 *   ->  camera matrix  ->  source pixel,
 *
 * applied with polarmap's fixed-point remap (polar_kernels.h: 1/256 px, bilinear, luma read in
 * place from GRAY8, GRAY16_LE, YUY2, UYVY, I420, NV12). Samples whose source pixel does not
 * undistort back to the same ray (a polynomial lens model folding over far outside its field)
 * are outside. The reference itself goes through the same chain with R = I (undistortion).
 */
#pragma once

#include "plane_sweep.h"

#include <polar_kernels.h>

#include <laser3d/geometry/camera_model.h>

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace multiviewstereo {

struct ViewLut {
  ViewWindow window;           /* virtual pixels covered (plane_sweep's window of the view) */
  polarmap::RemapTable table;  /* output = the window, row-major */
  std::vector<int32_t> first, last; /* per window row: the longest run of inside samples */
  double max_position_error = 0;    /* of the quantised table, px */
  size_t inside = 0;
};

/* `camera` is the camera's model at the stream size, `rotation` its R (reference -> camera),
 * `fx..cy` the virtual pinhole. */
ViewLut build_view_lut(const laser3d::CameraModel &camera, const Eigen::Matrix3d &rotation, double fx, double fy,
                       double cx, double cy, const ViewWindow &window, polarmap::LumaLayout luma, size_t stride);

/* Resamples one frame's luma plane into `out` (window.width x window.height floats, DN on the
 * 8-bit scale: GRAY16 values are divided by 257). `scratch` is reused between calls. */
void resample_view(const ViewLut &lut, const uint8_t *plane, float *out, std::vector<uint16_t> *scratch);

}  // namespace multiviewstereo
