// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: the per-point loops of the pipe fit (pipe_fit.cpp), over structure-of-arrays
 * buffers so that they vectorise (SSE2 / AVX2 / NEON). Compiled on their own with
 * -fno-math-errno -fno-trapping-math -fassociative-math -fno-signed-zeros (the sums are
 * reductions the vectoriser may reorder; nothing here relies on errno, traps or the sign of a
 * zero), with an AVX2 clone on x86-64. Internal to the library and its unit tests.
 *
 *  - evaluate_wall: the cylinder of pipe_fit_stages.h at given parameters, per point: the
 *    residual e_i = |(P - c) x w| - rho(phi_i), the distance from the axis, the unit vector of
 *    the point around the axis (cos phi, sin phi: no trigonometric call) and what the Jacobian
 *    needs (the in-plane offset over the distance, and q.u).
 *  - cylinder_normal_equations: J'WJ (upper triangle) and J'We of the weighted residuals over
 *    the round (c_x, c_y, a, b, R) or oval (+ c_2, s_2) parameters.
 *  - harmonic_sums: the sums the harmonic least-squares fit needs (pipe_fit.cpp), from each
 *    sample's cos t and sin t.
 */
#pragma once

#include <cstddef>
#include <memory>
#include <new>
#include <utility>
#include <vector>

namespace laser3d::pipe_fit_kernels {

/* The cylinder's parameters in the form the loop wants. */
struct CylinderFrame {
  double cx = 0, cy = 0, z0 = 0; /* axis point at depth z0 */
  double a = 0, b = 0;           /* axis direction u = (a, b, 1) */
  double inv_n2 = 1;             /* 1 / |u|^2 */
  double e1[3] = {1, 0, 0}, e2[3] = {0, 1, 0}; /* unit basis around the axis */
  double radius = 0, c2 = 0, s2 = 0;           /* wall: R + c_2 cos 2phi + s_2 sin 2phi */
  bool oval = false;
};

/* std::allocator that leaves new elements uninitialised (resize() of a buffer every entry of
 * which the kernel writes: no memset of it on every evaluation). */
template <class T>
struct UninitialisedAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = UninitialisedAllocator<U>;
  };
  UninitialisedAllocator() = default;
  template <class U>
  UninitialisedAllocator(const UninitialisedAllocator<U> &) noexcept {}
  template <class U>
  void construct(U *p) noexcept {
    ::new (static_cast<void *>(p)) U;
  }
  template <class U, class... Args>
  void construct(U *p, Args &&...args) {
    ::new (static_cast<void *>(p)) U(std::forward<Args>(args)...);
  }
};
using Buffer = std::vector<double, UninitialisedAllocator<double>>;

/* Per point, at one set of parameters. */
struct WallGeometry {
  Buffer residual, distance;
  Buffer gx, gy;        /* in-plane offset from the axis / distance (x, y) */
  Buffer qu;            /* (P - c) . u */
  Buffer cos_phi, sin_phi;
  void resize(size_t n);
  size_t size() const { return residual.size(); }
};

void evaluate_wall(const double *x, const double *y, const double *z, size_t n,
                   const CylinderFrame &frame, WallGeometry *out);

/* sum w_i e_i^2 */
double weighted_sse(const double *weight, const double *residual, size_t n);

/* Parameter order of the sums: c_x, c_y, a, b, R, c_2, s_2 (pipe_fit_stages::Param); the oval
 * columns only with `oval` (otherwise left 0). Adds into h (upper triangle) and g. */
void cylinder_normal_equations(const WallGeometry &geometry, const double *weight, size_t n,
                               double inv_n2, bool oval, double (&h)[7][7], double (&g)[7]);

/* For samples t_i given as cos t_i, sin t_i: sum cos m t, sum sin m t for m = 1..2 x order
 * (sum_cos[0] = n), and for each of `series` (1 or 2) value arrays v: A'v over the basis
 * (1, cos t, sin t, ..., cos(order t), sin(order t)) and v'v. order 1..4. Adds into the outputs. */
void harmonic_sums(const double *cos_t, const double *sin_t, const double *const *value, int series,
                   size_t n, int order, double (&sum_cos)[9], double (&sum_sin)[9],
                   double (&atb)[2][9], double (&btb)[2]);

/* Tukey's biweight of each residual at threshold c: (1 - (e / c)^2)^2 inside, 0 outside.
 * Returns how many are non-zero. */
size_t tukey_weights(const double *residual, size_t n, double c, double *weight);

/* The median of v[0..n) (laser3d::median_in_place of a copy; v is left as it is). */
double median_of(const double *v, size_t n);

/* The 5 deg bin (0..71, from -180 deg) of each angle given as cos, sin: atan2 to ~1e-5 rad by a
 * minimax polynomial and the octant, without a libm call. */
void angle_bins_5deg(const double *cos_t, const double *sin_t, size_t n, int *bin);

}  // namespace laser3d::pipe_fit_kernels
