// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "pipe_fit_kernels.h"

#include <laser3d/core/numeric.h>

#include <algorithm>
#include <cmath>
#include <limits>

/* An AVX2 clone beside the portable (SSE2) build on x86-64; the sanitizer build compiles the
 * portable version only (as laserpeak's kernels). */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__clang__)
#define PIPE_FIT_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define PIPE_FIT_CLONES
#endif

namespace laser3d::pipe_fit_kernels {

void WallGeometry::resize(size_t n) {
  for (Buffer *v : {&residual, &distance, &gx, &gy, &qu, &cos_phi, &sin_phi}) v->resize(n);
}

namespace {

/* The loop of evaluate_wall, its arrays as restrict parameters (GCC honours restrict on
 * parameters, not on local pointers: ten streams are otherwise too many aliasing checks to
 * vectorise). */
PIPE_FIT_CLONES
void evaluate_rows(const double *__restrict x, const double *__restrict y, const double *__restrict z,
                   size_t n, const CylinderFrame &f, double *__restrict res, double *__restrict dist,
                   double *__restrict gx, double *__restrict gy, double *__restrict qu_out,
                   double *__restrict cp, double *__restrict sp) {
  const double cx = f.cx, cy = f.cy, z0 = f.z0, a = f.a, b = f.b, inv_n2 = f.inv_n2;
  const double e10 = f.e1[0], e11 = f.e1[1], e12 = f.e1[2], e20 = f.e2[0], e21 = f.e2[1],
               e22 = f.e2[2];
  const double radius = f.radius, c2 = f.oval ? f.c2 : 0.0, s2 = f.oval ? f.s2 : 0.0;
  for (size_t i = 0; i < n; ++i) {
    const double qx = x[i] - cx, qy = y[i] - cy, qz = z[i] - z0;
    const double qu = qx * a + qy * b + qz;
    const double t = qu * inv_n2;
    const double px = qx - t * a, py = qy - t * b, pz = qz - t; /* q minus its axial part */
    const double d = std::sqrt(px * px + py * py + pz * pz);
    const double inv_d = 1.0 / (d + 1e-300); /* a point on the axis (d = 0): 0 terms */
    const double c = (px * e10 + py * e11 + pz * e12) * inv_d;
    const double s = (px * e20 + py * e21 + pz * e22) * inv_d;
    dist[i] = d;
    gx[i] = px * inv_d;
    gy[i] = py * inv_d;
    qu_out[i] = qu;
    cp[i] = c;
    sp[i] = s;
    /* cos 2phi = c^2 - s^2, sin 2phi = 2 c s */
    res[i] = d - radius - (c2 * (c * c - s * s) + s2 * (2 * c * s));
  }
}

}  // namespace

void evaluate_wall(const double *x, const double *y, const double *z, size_t n,
                   const CylinderFrame &f, WallGeometry *out) {
  out->resize(n);
  evaluate_rows(x, y, z, n, f, out->residual.data(), out->distance.data(), out->gx.data(),
                out->gy.data(), out->qu.data(), out->cos_phi.data(), out->sin_phi.data());
}

PIPE_FIT_CLONES
double weighted_sse(const double *weight, const double *residual, size_t n) {
  double sum = 0;
  for (size_t i = 0; i < n; ++i) sum += weight[i] * residual[i] * residual[i];
  return sum;
}

namespace {

/* The Jacobian of e_i: -g_x, -g_y, -qu g_x / n2, -qu g_y / n2, -1, -cos 2phi, -sin 2phi. The
 * signs cancel in J'WJ; J'We takes them. */
template <int P>
inline __attribute__((always_inline)) void normal_equations_of(const WallGeometry &geo,
                                                               const double *weight, size_t n,
                                                               double inv_n2, double (&h)[7][7],
                                                               double (&g)[7]) {
  const double *gx = geo.gx.data(), *gy = geo.gy.data(), *qu = geo.qu.data(),
               *res = geo.residual.data(), *cp = geo.cos_phi.data(), *sp = geo.sin_phi.data();
  double hh[P][P] = {}, gg[P] = {};
  for (size_t i = 0; i < n; ++i) {
    double j[P];
    j[0] = gx[i];
    j[1] = gy[i];
    j[2] = qu[i] * gx[i] * inv_n2;
    j[3] = qu[i] * gy[i] * inv_n2;
    j[4] = 1.0;
    if constexpr (P == 7) {
      j[5] = cp[i] * cp[i] - sp[i] * sp[i];
      j[6] = 2 * cp[i] * sp[i];
    }
    const double w = weight[i], we = -w * res[i];
#pragma GCC unroll 8
    for (int r = 0; r < P; ++r) {
      gg[r] += we * j[r];
      const double wj = w * j[r];
#pragma GCC unroll 8
      for (int c = r; c < P; ++c) hh[r][c] += wj * j[c];
    }
  }
  for (int r = 0; r < P; ++r) {
    g[r] += gg[r];
    for (int c = r; c < P; ++c) h[r][c] += hh[r][c];
  }
}

}  // namespace

PIPE_FIT_CLONES
void cylinder_normal_equations(const WallGeometry &geometry, const double *weight, size_t n,
                               double inv_n2, bool oval, double (&h)[7][7], double (&g)[7]) {
  if (oval)
    normal_equations_of<7>(geometry, weight, n, inv_n2, h, g);
  else
    normal_equations_of<5>(geometry, weight, n, inv_n2, h, g);
}

namespace {

template <int K, int S>
inline __attribute__((always_inline)) void harmonic_sums_of(const double *cos_t, const double *sin_t,
                                                            const double *const *value, size_t n,
                                                            double (&sum_cos)[9], double (&sum_sin)[9],
                                                            double (&atb)[2][9], double (&btb)[2]) {
  constexpr int kTwice = 2 * K, kP = 1 + 2 * K;
  double sc[kTwice + 1] = {}, ss[kTwice + 1] = {}, ab[S][kP] = {}, bb[S] = {};
  const double *v0 = value[0], *v1 = S > 1 ? value[1] : value[0];
  for (size_t i = 0; i < n; ++i) {
    const double c1 = cos_t[i], s1 = sin_t[i];
    double cm[kTwice + 1], sm[kTwice + 1];
    cm[1] = c1;
    sm[1] = s1;
#pragma GCC unroll 8
    for (int m = 2; m <= kTwice; ++m) { /* cos(mt), sin(mt) by angle addition */
      cm[m] = cm[m - 1] * c1 - sm[m - 1] * s1;
      sm[m] = sm[m - 1] * c1 + cm[m - 1] * s1;
    }
#pragma GCC unroll 8
    for (int m = 1; m <= kTwice; ++m) {
      sc[m] += cm[m];
      ss[m] += sm[m];
    }
#pragma GCC unroll 2
    for (int k = 0; k < S; ++k) {
      const double v = k == 0 ? v0[i] : v1[i];
      ab[k][0] += v;
#pragma GCC unroll 4
      for (int m = 1; m <= K; ++m) {
        ab[k][2 * m - 1] += cm[m] * v;
        ab[k][2 * m] += sm[m] * v;
      }
      bb[k] += v * v;
    }
  }
  sum_cos[0] += double(n);
  for (int m = 1; m <= kTwice; ++m) {
    sum_cos[m] += sc[m];
    sum_sin[m] += ss[m];
  }
  for (int k = 0; k < S; ++k) {
    for (int r = 0; r < kP; ++r) atb[k][r] += ab[k][r];
    btb[k] += bb[k];
  }
}

}  // namespace

PIPE_FIT_CLONES
void harmonic_sums(const double *cos_t, const double *sin_t, const double *const *value, int series,
                   size_t n, int order, double (&sum_cos)[9], double (&sum_sin)[9],
                   double (&atb)[2][9], double (&btb)[2]) {
#define LASER3D_HARMONIC_CASE(K)                                                                    \
  case K:                                                                                           \
    if (series > 1)                                                                                 \
      harmonic_sums_of<K, 2>(cos_t, sin_t, value, n, sum_cos, sum_sin, atb, btb);                   \
    else                                                                                            \
      harmonic_sums_of<K, 1>(cos_t, sin_t, value, n, sum_cos, sum_sin, atb, btb);                   \
    break;
  switch (order) {
    LASER3D_HARMONIC_CASE(1)
    LASER3D_HARMONIC_CASE(2)
    LASER3D_HARMONIC_CASE(3)
    default: LASER3D_HARMONIC_CASE(4)
  }
#undef LASER3D_HARMONIC_CASE
}

PIPE_FIT_CLONES
size_t tukey_weights(const double *__restrict residual, size_t n, double c, double *__restrict weight) {
  const double inv_c = 1.0 / c;
  size_t used = 0;
  for (size_t i = 0; i < n; ++i) {
    const double u = residual[i] * inv_c;
    const double t = 1 - u * u;
    const bool inside = t > 0;
    weight[i] = inside ? t * t : 0.0;
    used += inside ? 1 : 0;
  }
  return used;
}

double median_of(const double *v, size_t n) {
  Buffer copy(v, v + n);
  return laser3d::median_in_place(copy.data(), n);
}

PIPE_FIT_CLONES
void angle_bins_5deg(const double *__restrict cos_t, const double *__restrict sin_t, size_t n,
                     int *__restrict bin) {
  for (size_t i = 0; i < n; ++i) {
    const double s = sin_t[i], c = cos_t[i];
    const double as = std::abs(s), ac = std::abs(c);
    const double hi = std::max(as, ac) + 1e-300, lo = std::min(as, ac);
    const double t = lo / hi, t2 = t * t;
    double a = t * (0.9998660 + t2 * (-0.3302995 + t2 * (0.1801410 + t2 * (-0.0851330 + t2 * 0.0208351))));
    a = as > ac ? M_PI / 2 - a : a;
    a = c < 0 ? M_PI - a : a;
    a = s < 0 ? -a : a;
    const int k = int((a + M_PI) * (72 / (2 * M_PI)));
    bin[i] = k < 0 ? 0 : k > 71 ? 71 : k;
  }
}

}  // namespace laser3d::pipe_fit_kernels
