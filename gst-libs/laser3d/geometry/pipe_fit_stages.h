// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: the stages of fit_pipe (pipe_fit.h), each a function of its inputs, in the order
 * fit_pipe runs them. Internal to the library and its unit tests (tests/unit/test_pipe_fit.cpp);
 * pipe_fit.h documents what they compute together.
 *
 *   1. gap_sectors             runs of samples without a point
 *   2. consensus_circle        start: a circle in the camera x-y plane robust to outliers
 *   3. fit_cylinder            the robust 3D cylinder: IRLS (Huber, then Tukey) around
 *                              Levenberg-Marquardt, warm or cold start
 *   4. estimate_cylinder       final residuals, weights, covariance -> radius, axis, tilt and
 *                              their uncertainties
 *   5. wall_diameters          ovality from the wall profile around the axis
 *   6. ring_regression         002 III.D.1 trigonometric regression of the ring (PipeFit)
 *   7. deepest_point           the most inward point (5-sample running median)
 *   8. outlier_sectors         runs of rejected samples
 */
#pragma once

#include "pipe_fit.h"

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace laser3d::pipe_fit_stages {

/* Parameter vector of the cylinder: centre at z_0 (x, y), axis slopes (a, b) = tan(tilt),
 * radius, oval harmonics (c_2, s_2). */
enum Param { kCx = 0, kCy, kA, kB, kR, kC2, kS2, kParams };
using Vec = Eigen::Matrix<double, kParams, 1>;

/* Runs of set entries of `mask` (inclusive index pairs); with `wrap` a run may continue from the
 * last sample to the first (then first > last). */
std::vector<std::pair<int, int>> find_runs(const std::vector<uint8_t> &mask, bool wrap);
int run_length(const std::pair<int, int> &run, int n);

/* 1. Runs of >= min_samples samples whose `has_point` entry is 0, as angles of their first and
 * last sample (wrapped into [0, 360)). */
std::vector<AngularSector> gap_sectors(const std::vector<uint8_t> &has_point,
                                       const std::vector<double> &sample_angle_deg,
                                       bool full_circle, int min_samples);

/* 2. Triples a third of the ring apart (well conditioned, deterministic) propose circles; the
 * one with most points within the threshold wins, and a Kasa fit on its consensus is the start.
 * The threshold follows the spread of a first all-points fit (3 robust sigmas, 0.2-5 mm).
 * nullopt for a degenerate (collinear) ring. */
struct Circle {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius = 0;
};
std::optional<Circle> consensus_circle(const std::vector<Eigen::Vector2d> &xy);

/* The Gaussian tilt prior of PipeFitOptions as axis slopes; `fixed` (sigma 0) holds the tilt at
 * the mean, so the slopes are not estimated. */
struct TiltPrior {
  bool fixed = false;
  double a0 = 0, b0 = 0; /* prior mean as axis slopes (w_x / w_z, w_y / w_z) */
  double inv_var = 0;    /* 1 / tan^2(sigma); 0 when fixed */
  static TiltPrior from_options(const PipeFitOptions &options);
  /* The parameters a fit of `shape` estimates (indices into Vec). */
  std::vector<int> active_params(PipeShape shape) const;
};

/* Robust scale of residuals: 1.4826 x their median absolute deviation around their median, at
 * least `min_scale`. */
double robust_scale(const std::vector<double> &residual, double min_scale);
double robust_scale(const double *residual, size_t n, double min_scale);

/* 3. The robust cylinder fit's state: parameters, per point its residual and weight (Tukey
 * weight 0 = rejected), the robust scale; `passes` counts reweighting passes over all stages,
 * `failure` says why the fit failed (empty when it did not). */
struct CylinderFit {
  bool ok = false;
  PipeShape shape = PipeShape::Round; /* the model fitted (for Auto: the one kept) */
  double oval_evidence = 0;           /* Auto: BIC(round) - BIC(oval), see select_model */
  bool warm_start = false; /* the warm start held (>= 80 % of the points kept) */
  Vec p = Vec::Zero();
  std::vector<double> residual, weight;
  double scale = 1.0;
  int passes = 0;
  int inliers_used = 0; /* points with a non-zero weight in the last pass */
  std::string failure;
};
/* The cold start from the consensus circle runs a round IRLS stage (Huber, then Tukey) and, for
 * `oval`, an oval stage continuing from it; a warm start (`previous` valid, of any shape) runs
 * the final model directly and falls back to the cold start when fewer than 80 % of the points
 * stay inliers. `auto` fits both models (the one the previous ring kept first, the other
 * continuing from it) and keeps the one select_model prefers. `z0` is the depth at which the
 * axis centre is estimated. */
CylinderFit fit_cylinder(const std::vector<Eigen::Vector3d> &points, double z0,
                         const PipeFitOptions &options);

/* Model selection of `auto` (Schwarz's BIC with the tilt prior): each model's cost is its robust
 * chi-square at the common scale s (the smaller of the two fits' robust scales),
 * 2 sum rho(e_i) / s^2 with Tukey's rho (e^2 / 2 near 0, c^2 / 6 for a rejected point, so a model
 * that rejects the deformation pays for every point it rejects), plus the tilt prior's
 * chi-square; the oval model pays ln(n) for each of its two extra parameters (n = points).
 * Returns BIC(round) - BIC(oval): > 0 keeps the oval model. Smooth ellipticity that a round
 * cylinder can only explain with a tilt the depth variation of the ring contradicts (or the
 * prior finds implausible) selects `oval`; the residual noise of a round ring does not. */
double select_model(const std::vector<Eigen::Vector3d> &points, double z0, const CylinderFit &round,
                    const CylinderFit &oval, const PipeFitOptions &options);

/* 4. What the final cylinder (of cylinder.shape) says, with 1-sigma uncertainties (residual
 * scale x Jacobian, the tilt prior included); per point its residual, Tukey weight, distance from
 * the axis and angle around it. Fills the cylinder fields of `fit` (radius, centre, axis, tilt,
 * oval terms, sigma, inliers). `oval_amplitude_error_mm` (may be null) receives the 1-sigma
 * uncertainty of the oval amplitude hypot(c_2, s_2) (0 for the round model), its correlation
 * with the tilt included. */
struct PointOnWall {
  double residual = 0, weight = 0, distance = 0;
  double cos_phi = 1, sin_phi = 0; /* the angle phi around the axis as a unit vector */
  double phi() const;              /* rad, (-pi, pi] */
};
std::vector<PointOnWall> estimate_cylinder(const std::vector<Eigen::Vector3d> &points, double z0,
                                           const CylinderFit &cylinder,
                                           const PipeFitOptions &options, PipeFit *fit,
                                           double *oval_amplitude_error_mm = nullptr);

/* 5. Ovality from the wall profile rho(phi) of the inliers: harmonics up to 4 (up to 2 when the
 * points cover less than 300 deg around the axis), D(phi) = rho(phi) + rho(phi + 180 deg),
 * extremes over phi in 0.5 deg steps. Without a valid profile both diameters are 2 R. */
struct WallDiameters {
  double max_mm = 0, min_mm = 0, max_angle_deg = 0;
  /* 1-sigma uncertainty of the profile's 2nd-harmonic amplitude (Dmax - Dmin = 4 x amplitude
   * when higher even harmonics are small); the angular coverage of the inliers, deg (5 deg
   * bins). */
  double amplitude_error_mm = 0;
  int covered_deg = 0;
};
WallDiameters wall_diameters(const std::vector<PointOnWall> &wall, double radius_mm);

/* 6. 002 III.D.1 regression of the current ring's inliers (index >= 0, weight > 0): of R_c =
 * sqrt(X^2 + Y^2) in mm (002 eq. 8) and of the image radius r_c in px, against the polar angle. */
struct RingRegression {
  TrigRegression radius_mm, radius_px;
};
/* cos and sin of each sample's polar angle (deg) of a ring's grid, computed once for the ring
 * (a rotation by the step on a uniform grid); ring_regression takes them for the points whose
 * polar angle is their sample's. */
struct SampleTrig {
  std::vector<double> angle_deg, cos, sin;
  static SampleTrig of(const std::vector<double> &angle_deg);
};
RingRegression ring_regression(const std::vector<const RingPoint *> &points,
                               const std::vector<double> &weight, const SampleTrig *trig = nullptr);

/* 7. The most inward deviation after a 5-sample running median (>= 3 finite samples in the
 * window; the window wraps on a full circle): index -1 when there is none. */
struct DeepestPoint {
  int index = -1;
  double deviation_mm = 0;
};
DeepestPoint deepest_point(const std::vector<float> &deviation_mm, bool full_circle);

/* 8. Runs of rejected samples (samples without a point inside a run do not break it and are
 * trimmed at its ends) with >= min_samples rejected ones. */
std::vector<AngularSector> outlier_sectors(const std::vector<uint8_t> &outlier,
                                           const std::vector<uint8_t> &has_point,
                                           const std::vector<double> &sample_angle_deg,
                                           bool full_circle, int min_samples);

}  // namespace laser3d::pipe_fit_stages
