// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* linescan kernels: the per-sample lookup table that turns profile positions into world points
 * at a few nanoseconds per sample.
 *
 * For a fixed profile geometry, sample i always looks along the same image column (or row), so
 * the whole chain "pixel -> undistortion -> model (000 eq. 1-3, or ray/plane intersection) ->
 * world point" is a smooth function of the one remaining variable, the position p. SampleLut
 * tabulates it per sample at nodes p_k = k * step with values and derivatives and evaluates a
 * cubic Hermite interpolant between nodes: exact at the nodes, O(step^4) in between. Measured
 * against the exact plane model with distortion over the scanner's volume (tests/unit/
 * test_line_models.cpp): 4e-5 mm at 8 px (the float32 floor), 1.2e-4 mm at 16 px, 1.4e-3 mm
 * at 32 px; linetriangulate uses 8 px of the calibrated image (about 1 MB at 640x480). Intervals where the
 * exact map fails at a node (no ray, behind the camera, outside the calibrated range) fall back
 * to the exact map per sample, so the table never invents a point the model would not give.
 */
#pragma once

#include <laser3d/core/profile_geometry.h>
#include <laser3d/core/records.h>

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

namespace laser3d::linescan {

class SampleLut {
 public:
  /* The exact map: (sample index, position px) -> world point, nullopt = no point. */
  using ExactMap = std::function<std::optional<Eigen::Vector3d>(int index, double position)>;

  /* Tabulates `samples` samples over positions [0, extent - 1] (px of the stream), nodes every
   * `step` px, with one node of margin on each side. */
  void build(int samples, int extent, double step, ExactMap exact);
  bool empty() const { return samples_ == 0; }
  int samples() const { return samples_; }
  size_t table_bytes() const { return nodes_.size() * sizeof(Node) + valid_.size(); }

  /* World point of one sample (NaN vector when none). */
  Eigen::Vector3f evaluate(int index, float position) const;

  /* A whole profile: out[i] = world point of in[i] + offset (mm), strength and flags copied;
   * NaN where the sample has no position or no point. n must equal samples(). Samples flagged
   * with `drop_flags` become NaN too. A sample at a located stripe end (kFlagEdgeLow /
   * kFlagEdgeHigh) is placed at the end, its sub-sample offset along the profile. */
  void map_profile(const ProfileSample *in, CloudPoint *out, int n, const Eigen::Vector3f &offset,
                   uint32_t drop_flags) const;

 private:
  struct Node {
    float value[3]; /* world point at the node, mm */
    float slope[3]; /* derivative x step (mm per interval) */
  };
  Eigen::Vector3f exact_point(int index, float position) const;
  Eigen::Vector3f edge_point(const ProfileSample *in, int i, int n, const Eigen::Vector3f &p,
                             const Eigen::Vector3f &offset) const;

  int samples_ = 0;
  int nodes_per_sample_ = 0;
  float first_position_ = 0, step_ = 1, inverse_step_ = 1;
  std::vector<Node> nodes_;     /* samples_ x nodes_per_sample_ */
  std::vector<uint8_t> valid_;  /* samples_ x (nodes_per_sample_ - 1) intervals */
  ExactMap exact_;
};

}  // namespace laser3d::linescan
