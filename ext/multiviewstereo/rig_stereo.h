// SPDX-License-Identifier: LGPL-2.1-or-later
/* multiviewstereo: a calibrated rig (rig_model.h) bound to a stream: one view LUT per camera
 * (view_remap.h) and the plane sweep (plane_sweep.h) over the chosen cameras. GStreamer-free;
 * the element, the tests and the benchmark all go through it.
 */
#pragma once

#include "plane_sweep.h"
#include "view_remap.h"

#include <laser3d/geometry/rig_model.h>

#include <cstdint>
#include <memory>
#include <vector>

namespace multiviewstereo {

struct StreamLayout {
  polarmap::LumaLayout luma = polarmap::LumaLayout::Gray8;
  size_t stride = 0; /* bytes per luma row */
};

struct StereoTiming {
  double resample_us = 0, sweep_us = 0;
};

class RigStereo {
 public:
  /* `rig` at the stream size (CameraModel::scaled_to); `cameras` lists the rig cameras to use,
   * the reference (0) first; `layouts` one per entry of `cameras`. Throws
   * std::invalid_argument (plane_sweep.h's reasons). */
  RigStereo(const laser3d::Rig &rig, const std::vector<int> &cameras, const SweepSettings &settings,
            const std::vector<StreamLayout> &layouts);
  ~RigStereo();

  const PlaneSweep &sweep() const { return *sweep_; }
  /* The virtual reference camera the depth map is on: the reference's fx, fy, cx, cy, no
   * distortion. */
  const laser3d::CameraModel &virtual_camera() const { return virtual_; }
  /* Lookup tables + resampled images + the sweep's working memory, bytes. */
  size_t bytes() const;

  /* planes[i]: the luma plane of cameras[i] (layouts[i]). */
  void compute(const std::vector<const uint8_t *> &planes, SweepOutput *out, SweepStats *stats = nullptr,
               int threads = 1, StereoTiming *timing = nullptr);

 private:
  laser3d::CameraModel virtual_;
  std::unique_ptr<PlaneSweep> sweep_;
  std::vector<ViewLut> luts_;
  std::vector<std::vector<float>> images_;
  std::vector<uint16_t> scratch_;
  size_t sweep_bytes_ = 0;
};

}  // namespace multiviewstereo
