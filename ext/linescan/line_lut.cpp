// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "line_lut.h"

#include <cmath>
#include <limits>

namespace laser3d::linescan {

namespace {
/* Central-difference half step for the node derivatives, px. The map is smooth on the scale
 * of pixels; 1/64 px keeps the truncation error ~1e-10 mm and the rounding error of the
 * double-precision model far below that. */
constexpr double kDerivativeStep = 1.0 / 64;
constexpr float kNan = std::numeric_limits<float>::quiet_NaN();
}  // namespace

void SampleLut::build(int samples, int extent, double step, ExactMap exact) {
  exact_ = std::move(exact);
  samples_ = samples;
  step_ = float(step);
  inverse_step_ = float(1.0 / step);
  first_position_ = float(-step);
  /* nodes from -step to beyond extent - 1 + step */
  nodes_per_sample_ = int(std::ceil((extent - 1 + 2 * step) / step)) + 1;
  nodes_.assign(size_t(samples) * size_t(nodes_per_sample_), Node{});
  valid_.assign(size_t(samples) * size_t(nodes_per_sample_ - 1), 0);
  std::vector<uint8_t> node_ok(static_cast<size_t>(nodes_per_sample_), 0);
  for (int i = 0; i < samples; ++i) {
    Node *row = &nodes_[size_t(i) * size_t(nodes_per_sample_)];
    for (int k = 0; k < nodes_per_sample_; ++k) {
      const double p = first_position_ + k * step;
      const auto centre = exact_(i, p);
      const auto before = exact_(i, p - kDerivativeStep);
      const auto after = exact_(i, p + kDerivativeStep);
      node_ok[size_t(k)] = (centre && before && after) ? 1 : 0;
      if (!node_ok[size_t(k)]) continue;
      const Eigen::Vector3d slope = (*after - *before) * (step / (2 * kDerivativeStep));
      for (int c = 0; c < 3; ++c) {
        row[k].value[c] = float((*centre)[c]);
        row[k].slope[c] = float(slope[c]);
      }
    }
    for (int k = 0; k + 1 < nodes_per_sample_; ++k)
      valid_[size_t(i) * size_t(nodes_per_sample_ - 1) + size_t(k)] =
          node_ok[size_t(k)] && node_ok[size_t(k) + 1];
  }
}

Eigen::Vector3f SampleLut::exact_point(int index, float position) const {
  const auto p = exact_(index, double(position));
  if (!p) return Eigen::Vector3f::Constant(kNan);
  return p->cast<float>();
}

Eigen::Vector3f SampleLut::evaluate(int index, float position) const {
  if (!std::isfinite(position) || index < 0 || index >= samples_)
    return Eigen::Vector3f::Constant(kNan);
  const float t = (position - first_position_) * inverse_step_;
  const int k = int(std::floor(t));
  if (k < 0 || k >= nodes_per_sample_ - 1) return exact_point(index, position);
  if (!valid_[size_t(index) * size_t(nodes_per_sample_ - 1) + size_t(k)])
    return exact_point(index, position);
  const float s = t - float(k), r = 1.0f - s;
  /* cubic Hermite basis */
  const float h00 = (1.0f + 2.0f * s) * r * r, h10 = s * r * r;
  const float h01 = s * s * (3.0f - 2.0f * s), h11 = -s * s * r;
  const Node &a = nodes_[size_t(index) * size_t(nodes_per_sample_) + size_t(k)];
  const Node &b = (&a)[1];
  Eigen::Vector3f v;
  for (int c = 0; c < 3; ++c)
    v[c] = h00 * a.value[c] + h10 * a.slope[c] + h01 * b.value[c] + h11 * b.slope[c];
  return v;
}

/* A sample at a located stripe end (laserpeak's kFlagEdgeLow / kFlagEdgeHigh): its point is
 * moved along the profile to the sub-sample end, i + f toward the next sample j = i +- 1: the
 * linear interpolation between this sample's point and the point of sample j at the position
 * the stripe would have there (its step from the inner neighbour, 0 without one). A one-sample
 * segment goes to the middle of its two ends. So the cloud's extent is the located one, not up
 * to a whole sample short. */
Eigen::Vector3f SampleLut::edge_point(const ProfileSample *in, int i, int n, const Eigen::Vector3f &p,
                                      const Eigen::Vector3f &offset) const {
  const uint32_t f = in[i].flags;
  const float high = (f & kFlagEdgeHigh) ? edge_offset_high(f) : 0.0f;
  const float low = (f & kFlagEdgeLow) ? edge_offset_low(f) : 0.0f;
  const float shift = (f & kFlagEdgeLow) && (f & kFlagEdgeHigh) ? 0.5f * (high - low) : high - low;
  if (shift == 0.0f) return p;
  const int dir = shift > 0 ? 1 : -1;
  const int j = i + dir, inner = i - dir;
  if (j < 0 || j >= n) return p;
  const bool has_inner = inner >= 0 && inner < n && std::isfinite(in[inner].position) &&
                         !(f & kFlagEdgeLow && f & kFlagEdgeHigh);
  const float slope = has_inner ? in[i].position - in[inner].position : 0.0f;
  const Eigen::Vector3f q = evaluate(j, in[i].position + slope) + offset;
  if (!std::isfinite(q.x())) return p;
  return p + std::fabs(shift) * (q - p);
}

void SampleLut::map_profile(const ProfileSample *in, CloudPoint *out, int n,
                            const Eigen::Vector3f &offset, uint32_t drop_flags) const {
  for (int i = 0; i < n; ++i) {
    CloudPoint &o = out[i];
    o.strength = in[i].strength;
    o.flags = in[i].flags;
    if ((in[i].flags & drop_flags) != 0 || !std::isfinite(in[i].position)) {
      o.x = o.y = o.z = kNan;
      o.strength = 0;
      continue;
    }
    Eigen::Vector3f p = evaluate(i, in[i].position) + offset;
    if (in[i].flags & (kFlagEdgeLow | kFlagEdgeHigh)) p = edge_point(in, i, n, p, offset);
    o.x = p.x();
    o.y = p.y();
    o.z = p.z();
    if (!std::isfinite(o.x)) o.strength = 0;
  }
}

}  // namespace laser3d::linescan
