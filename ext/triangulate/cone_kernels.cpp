// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "cone_kernels.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace triangulate {

using laser3d::CloudPoint;
using laser3d::ProfileSample;

ConeTables ConeTables::build(const laser3d::PolarRays &rays, const laser3d::ConeSensor &sensor) {
  ConeTables t;
  t.columns = rays.columns();
  t.radius_start = rays.grid.radius_start;
  t.radius_step = rays.grid.radius_step;
  t.sensor = sensor;
  const Eigen::Matrix3d r = sensor.rotation();
  const Eigen::Vector3d trans = sensor.translation();
  t.tx = trans.x();
  t.ty = trans.y();
  t.tz = trans.z();
  t.tan_alpha = sensor.tan_alpha();
  t.k = t.tan_alpha * t.tan_alpha;
  for (auto *v : {&t.bx, &t.by, &t.bz, &t.sx, &t.sy, &t.sz, &t.pbx, &t.pby, &t.pbz, &t.psx, &t.psy,
                  &t.psz})
    v->resize(size_t(t.columns));
  for (int j = 0; j < t.columns; ++j) {
    const size_t i = size_t(j);
    const Eigen::Vector3d &b = rays.base[i], &s = rays.slope[i];
    const Eigen::Vector3d pb = r * b, ps = r * s;
    t.bx[i] = b.x();
    t.by[i] = b.y();
    t.bz[i] = b.z();
    t.sx[i] = s.x();
    t.sy[i] = s.y();
    t.sz[i] = s.z();
    t.pbx[i] = pb.x();
    t.pby[i] = pb.y();
    t.pbz[i] = pb.z();
    t.psx[i] = ps.x();
    t.psy[i] = ps.y();
    t.psz[i] = ps.z();
  }
  return t;
}

namespace {

/* The vectorised loops. Restrict pointers and no calls: GCC turns each into SSE2/AVX/NEON code
 * (the selects become blends, NaN radii fall through every comparison as false). */
void exact_loop(int n, const double *__restrict radius, const double *__restrict bx,
                const double *__restrict by, const double *__restrict bz,
                const double *__restrict sx, const double *__restrict sy,
                const double *__restrict sz, const double *__restrict pbx,
                const double *__restrict pby, const double *__restrict pbz,
                const double *__restrict psx, const double *__restrict psy,
                const double *__restrict psz, double tx, double ty, double tz, double k,
                double *__restrict x, double *__restrict y, double *__restrict z) {
  const double c = tx * tx + ty * ty - k * tz * tz; /* < 0: camera centre inside the cone */
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int j = 0; j < n; ++j) {
    const double r = radius[j];
    const double ax = pbx[j] + r * psx[j], ay = pby[j] + r * psy[j], az = pbz[j] + r * psz[j];
    const double a = ax * ax + ay * ay - k * az * az;
    const double b = ax * tx + ay * ty - k * az * tz;
    const double disc = b * b - a * c;
    const double root = std::sqrt(std::max(disc, 0.0));
    /* both quotients unconditionally (no speculated division: the loop stays branch-free) */
    const double u_plus = -c / (b + root), u_minus = (-b + root) / a;
    const double u = b >= 0 ? u_plus : u_minus;
    const bool good = (a > 0) & (u > 0) & (u * az + tz > 0);
    const double s = good ? u : nan;
    x[j] = s * (bx[j] + r * sx[j]);
    y[j] = s * (by[j] + r * sy[j]);
    z[j] = s * (bz[j] + r * sz[j]);
  }
}

void aligned_loop(int n, const double *__restrict radius, const double *__restrict bx,
                  const double *__restrict by, const double *__restrict bz,
                  const double *__restrict sx, const double *__restrict sy,
                  const double *__restrict sz, const double *__restrict pbx,
                  const double *__restrict pby, const double *__restrict pbz,
                  const double *__restrict psx, const double *__restrict psy,
                  const double *__restrict psz, double tan_alpha, double tz,
                  double *__restrict x, double *__restrict y, double *__restrict z) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int j = 0; j < n; ++j) {
    const double r = radius[j];
    const double ax = pbx[j] + r * psx[j], ay = pby[j] + r * psy[j], az = pbz[j] + r * psz[j];
    const double rho = std::sqrt(ax * ax + ay * ay) / az; /* r_c / f_c of the aligned camera */
    const double depth = laser3d::aligned_depth_normalized(rho, tan_alpha, tz); /* eq. 10 */
    const double u = depth / az;
    const double s = az > 0 ? u : nan;
    x[j] = s * (bx[j] + r * sx[j]);
    y[j] = s * (by[j] + r * sy[j]);
    z[j] = s * (bz[j] + r * sz[j]);
  }
}

int pack(int n, const ProfileSample *in, const double *x, const double *y, const double *z,
         CloudPoint *out) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  int finite = 0;
  for (int j = 0; j < n; ++j) {
    const bool ok = std::isfinite(x[j]) && std::isfinite(y[j]) && std::isfinite(z[j]);
    if (ok) {
      out[j] = CloudPoint{float(x[j]), float(y[j]), float(z[j]), in[j].strength, in[j].flags};
      ++finite;
    } else {
      out[j] = CloudPoint{nan, nan, nan, 0.0f, in[j].flags};
    }
  }
  return finite;
}

}  // namespace

int triangulate_profile(const ConeTables &t, ConeModelKind model, const ProfileSample *in,
                        CloudPoint *out, Scratch &scratch) {
  const int n = t.columns;
  for (auto *v : {&scratch.radius, &scratch.x, &scratch.y, &scratch.z}) v->resize(size_t(n));
  double *radius = scratch.radius.data();
  for (int j = 0; j < n; ++j) radius[j] = t.radius_start + double(in[j].position) * t.radius_step;
  if (model == ConeModelKind::Exact) {
    exact_loop(n, radius, t.bx.data(), t.by.data(), t.bz.data(), t.sx.data(), t.sy.data(),
               t.sz.data(), t.pbx.data(), t.pby.data(), t.pbz.data(), t.psx.data(), t.psy.data(),
               t.psz.data(), t.tx, t.ty, t.tz, t.k, scratch.x.data(), scratch.y.data(),
               scratch.z.data());
    /* rare configurations the branch-free loop does not solve: the general solver */
    const laser3d::ConeIntersector general(t.sensor);
    for (int j = 0; j < n; ++j) {
      if (!std::isfinite(radius[j]) || std::isfinite(scratch.x[size_t(j)])) continue;
      const Eigen::Vector3d d(t.bx[size_t(j)] + radius[j] * t.sx[size_t(j)],
                              t.by[size_t(j)] + radius[j] * t.sy[size_t(j)],
                              t.bz[size_t(j)] + radius[j] * t.sz[size_t(j)]);
      if (const auto s = general.ray_parameter(d)) {
        scratch.x[size_t(j)] = *s * d.x();
        scratch.y[size_t(j)] = *s * d.y();
        scratch.z[size_t(j)] = *s * d.z();
      }
    }
  } else {
    aligned_loop(n, radius, t.bx.data(), t.by.data(), t.bz.data(), t.sx.data(), t.sy.data(),
                 t.sz.data(), t.pbx.data(), t.pby.data(), t.pbz.data(), t.psx.data(),
                 t.psy.data(), t.psz.data(), t.tan_alpha, t.tz, scratch.x.data(),
                 scratch.y.data(), scratch.z.data());
  }
  return pack(n, in, scratch.x.data(), scratch.y.data(), scratch.z.data(), out);
}

int triangulate_rays(const laser3d::ConeSensor &sensor, const std::vector<Eigen::Vector3d> &rays,
                     const ProfileSample *in, CloudPoint *out) {
  const laser3d::ConeIntersector cone(sensor);
  const size_t n = rays.size();
  std::vector<double> x(n, NAN), y(n, NAN), z(n, NAN);
  for (size_t j = 0; j < n; ++j) {
    if (!std::isfinite(in[j].position) || !rays[j].allFinite()) continue;
    if (const auto s = cone.ray_parameter(rays[j])) {
      x[j] = *s * rays[j].x();
      y[j] = *s * rays[j].y();
      z[j] = *s * rays[j].z();
    }
  }
  return pack(int(n), in, x.data(), y.data(), z.data(), out);
}

}  // namespace triangulate
