// SPDX-License-Identifier: LGPL-2.1-or-later
#include "rig_stereo.h"

#include <chrono>
#include <stdexcept>

namespace multiviewstereo {

RigStereo::RigStereo(const laser3d::Rig &rig, const std::vector<int> &cameras, const SweepSettings &settings,
                     const std::vector<StreamLayout> &layouts) {
  if (cameras.size() < 2) throw std::invalid_argument("multiviewstereo: at least two cameras are needed");
  if (layouts.size() != cameras.size()) throw std::invalid_argument("multiviewstereo: one layout per camera");
  if (cameras[0] != 0) throw std::invalid_argument("multiviewstereo: the first camera must be the reference (0)");
  for (int c : cameras)
    if (c < 0 || c >= rig.size())
      throw std::invalid_argument("multiviewstereo: camera " + std::to_string(c) + " is not in the rig (" +
                                  std::to_string(rig.size()) + " cameras)");
  const laser3d::CameraModel &ref = rig.cameras[0].camera;
  virtual_ = laser3d::CameraModel::ideal(ref.width, ref.height, ref.fx, ref.cx, ref.cy);
  virtual_.fy = ref.fy;
  SweepGeometry g;
  g.width = ref.width;
  g.height = ref.height;
  g.fx = ref.fx;
  g.fy = ref.fy;
  g.cx = ref.cx;
  g.cy = ref.cy;
  for (int c : cameras) g.centres.push_back(rig.cameras[size_t(c)].centre_mm());
  sweep_ = std::make_unique<PlaneSweep>(g, settings);
  for (size_t i = 0; i < cameras.size(); ++i) {
    const laser3d::RigCamera &rc = rig.cameras[size_t(cameras[i])];
    luts_.push_back(build_view_lut(rc.camera, rc.rotation, g.fx, g.fy, g.cx, g.cy, sweep_->window(int(i)),
                                   layouts[i].luma, layouts[i].stride));
    images_.emplace_back(size_t(luts_.back().window.width) * size_t(luts_.back().window.height));
  }
}

RigStereo::~RigStereo() = default;

size_t RigStereo::bytes() const {
  size_t b = sweep_bytes_ + scratch_.size() * sizeof(uint16_t);
  for (const ViewLut &l : luts_) b += l.table.bytes() + (l.first.size() + l.last.size()) * sizeof(int32_t);
  for (const auto &im : images_) b += im.size() * sizeof(float);
  return b;
}

void RigStereo::compute(const std::vector<const uint8_t *> &planes, SweepOutput *out, SweepStats *stats, int threads,
                        StereoTiming *timing) {
  if (planes.size() != luts_.size()) throw std::invalid_argument("multiviewstereo: one plane per camera");
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<SweepInput> inputs;
  for (size_t i = 0; i < luts_.size(); ++i) {
    resample_view(luts_[i], planes[i], images_[i].data(), &scratch_);
    SweepInput in;
    in.pixels = images_[i].data();
    in.stride = size_t(luts_[i].window.width);
    in.first = luts_[i].first.data();
    in.last = luts_[i].last.data();
    inputs.push_back(in);
  }
  const auto t1 = std::chrono::steady_clock::now();
  SweepStats local;
  sweep_->compute(inputs, out, &local, threads);
  const auto t2 = std::chrono::steady_clock::now();
  sweep_bytes_ = local.bytes;
  if (stats) *stats = local;
  if (timing) {
    timing->resample_us = std::chrono::duration<double, std::micro>(t1 - t0).count();
    timing->sweep_us = std::chrono::duration<double, std::micro>(t2 - t1).count();
  }
}

}  // namespace multiviewstereo
