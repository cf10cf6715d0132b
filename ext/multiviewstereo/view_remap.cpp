// SPDX-License-Identifier: LGPL-2.1-or-later
#include "view_remap.h"

#include <algorithm>
#include <cmath>

namespace multiviewstereo {

namespace {

/* The radius (normalised ideal coordinates) up to which the pinhole model's radial part
 * r (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6) keeps increasing: inside it
 * a distorted position has one ideal one, so the per-sample fold check (a Newton inversion) is
 * needed only beyond it. 0 for the fisheye model (always checked). */
double monotonic_radius(const laser3d::CameraModel &c) {
  if (c.lens != laser3d::LensModel::Pinhole) return 0;
  const auto &k = c.dist;
  auto radial = [&](double r) {
    const double r2 = r * r, r4 = r2 * r2, r6 = r4 * r2;
    return r * (1 + k[0] * r2 + k[1] * r4 + k[4] * r6) / (1 + k[5] * r2 + k[6] * r4 + k[7] * r6);
  };
  const double step = 1e-3;
  double previous = 0;
  for (double r = step; r < 4; r += step) {
    const double v = radial(r);
    if (!(v > previous)) return r - 2 * step;
    previous = v;
  }
  return 4;
}

}  // namespace

ViewLut build_view_lut(const laser3d::CameraModel &camera, const Eigen::Matrix3d &rotation, double fx, double fy,
                       double cx, double cy, const ViewWindow &window, polarmap::LumaLayout luma, size_t stride) {
  ViewLut lut;
  lut.window = window;
  polarmap::RemapTable &t = lut.table;
  t.source = polarmap::SourceLayout{camera.width, camera.height, luma, stride};
  t.out_width = window.width;
  t.out_height = window.height;
  t.interpolation = polarmap::Interpolation::Bilinear;
  const size_t step = size_t(polarmap::luma_step(luma));
  const bool check_fold = camera.has_distortion();
  /* tangential terms shift the fold a little: keep a margin */
  const double unique_radius = 0.9 * monotonic_radius(camera);
  lut.first.assign(size_t(window.height), 1);
  lut.last.assign(size_t(window.height), 0);
  std::vector<uint8_t> inside(size_t(window.width));
  std::vector<uint32_t> offset(size_t(window.width));
  std::vector<uint8_t> frac_x(size_t(window.width)), frac_y(size_t(window.width));
  double worst2 = 0; /* squared quantisation error */
  for (int row = 0; row < window.height; ++row) {
    for (int col = 0; col < window.width; ++col) {
      inside[size_t(col)] = 0;
      const Eigen::Vector3d ray(((window.x0 + col) - cx) / fx, ((window.y0 + row) - cy) / fy, 1.0);
      const Eigen::Vector3d d = rotation * ray;
      if (!(d.z() > 1e-9)) continue;
      const Eigen::Vector2d ideal(d.x() / d.z(), d.y() / d.z());
      const Eigen::Vector2d p = camera.normalized_to_pixel(camera.distort(ideal));
      if (!p.allFinite() || std::abs(p.x()) > 1e7 || std::abs(p.y()) > 1e7) continue;
      const long X = std::lround(p.x() * 256.0), Y = std::lround(p.y() * 256.0);
      if (X < 0 || Y < 0) continue;
      const long x0 = X >> 8, y0 = Y >> 8;
      if (x0 > camera.width - 2 || y0 > camera.height - 2) continue; /* 2x2 footprint inside */
      if (check_fold && !(ideal.norm() < unique_radius)) {
        const auto back = camera.undistort(camera.pixel_to_distorted(p));
        if (!back || (*back - ideal).norm() > 1e-9 * std::max(1.0, ideal.norm())) continue;
      }
      const double ex = double(X) / 256.0 - p.x(), ey = double(Y) / 256.0 - p.y();
      worst2 = std::max(worst2, ex * ex + ey * ey);
      inside[size_t(col)] = 1;
      offset[size_t(col)] = uint32_t(size_t(y0) * stride + size_t(x0) * step);
      frac_x[size_t(col)] = uint8_t(X & 255);
      frac_y[size_t(col)] = uint8_t(Y & 255);
    }
    int best_begin = 0, best_length = 0;
    int col = 0;
    while (col < window.width) {
      const bool in = inside[size_t(col)];
      int end = col;
      while (end < window.width && bool(inside[size_t(end)]) == in) ++end;
      t.runs.push_back(polarmap::Run{uint16_t(row), uint16_t(col), uint16_t(end - col), uint16_t(in),
                                     uint32_t(t.offset.size())});
      if (in) {
        for (int c = col; c < end; ++c) {
          t.offset.push_back(offset[size_t(c)]);
          t.fx.push_back(frac_x[size_t(c)]);
          t.fy.push_back(frac_y[size_t(c)]);
        }
        if (end - col > best_length) {
          best_length = end - col;
          best_begin = col;
        }
      }
      col = end;
    }
    if (best_length > 0) {
      lut.first[size_t(row)] = best_begin;
      lut.last[size_t(row)] = best_begin + best_length - 1;
    }
  }
  lut.inside = t.offset.size();
  lut.max_position_error = std::sqrt(worst2);
  return lut;
}

void resample_view(const ViewLut &lut, const uint8_t *plane, float *out, std::vector<uint16_t> *scratch) {
  const int W = lut.window.width, H = lut.window.height;
  const bool wide = lut.table.source.luma == polarmap::LumaLayout::Gray16;
  scratch->resize(size_t(W) * size_t(H));
  uint8_t *dst = reinterpret_cast<uint8_t *>(scratch->data());
  const size_t dst_stride = size_t(W) * (wide ? 2 : 1);
  polarmap::remap(lut.table, plane, dst, dst_stride, 0);
  const size_t n = size_t(W) * size_t(H);
  if (wide) {
    const uint16_t *s = scratch->data();
    for (size_t i = 0; i < n; ++i) out[i] = float(s[i]) * (1.f / 257.f);
  } else {
    for (size_t i = 0; i < n; ++i) out[i] = float(dst[i]);
  }
}

}  // namespace multiviewstereo
