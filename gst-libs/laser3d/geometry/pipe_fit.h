// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: the pipe fit of one laser ring (or a window of rings) from the cone sensor (002).
 *
 * Input: metric points on the pipe wall in the camera frame (mm; conetriangulate's cloud).
 * Output (PipeFit, and the `pipe-fit` GstStructure of gst/pipe_fit_structure.h, identical in
 * conetriangulate's element message and in its laser3d::kPipeFitMeta buffer meta):
 *
 *  1. A robust cylinder fit in 3D. The wall is a cylinder of radius R around an axis through
 *     c = (c_x, c_y, z_0) (z_0 = median depth of the points) with direction
 *     w = R_y(tilt_y) R_x(tilt_x) e_z (rotations about the camera x and y axes: the convention of
 *     the sensor file and of laserscenesrc's pipe tilt); the residual of point P is its distance from the
 *     axis minus the wall radius, e_i = |(P - c) x w| - rho(phi_i). Round pipes: rho = R;
 *     `oval` pipes: rho(phi) = R + c_2 cos 2phi + s_2 sin 2phi (phi = angle around the axis).
 *     Start: circles through 32 well spread point triples (deterministic RANSAC), a Kasa circle
 *     on the best one's consensus; then iteratively reweighted Levenberg-Marquardt (analytic
 *     Jacobian): one Huber pass, then Tukey biweights (scale = 1.4826 MAD of the residuals),
 *     until a pass moves the parameters by less than 2 % of that scale (a warm start: or its first
 *     pass by less than 0.3 of it); a Gaussian prior on the
 *     tilt (tilt_x, tilt_y ~ N(prior, tilt_sigma^2)). Consecutive rings may start from the
 *     previous fit (PipeFitOptions::previous).
 *  2. 002's trigonometric regression (section III.D.1): r(theta) = a_0 + sum_{k=1..4}
 *     (a_k cos k theta + b_k sin k theta) by least squares over the ring's inliers, with the
 *     standard error of the estimate sigma_est = sqrt(SSE / (n - 9)), both on the metric radius
 *     R_c = sqrt(X^2 + Y^2) around the camera axis (002 eq. 8) and on the image radius r_c in px
 *     (what the document reports: r-bar = 172.0 px, sigma_est = 0.4 px). "Four terms" is read as
 *     MATLAB's fourier4 model (a_0 plus four harmonics), which the document's Fig. 7 names.
 *  3. Ovality (Dmax - Dmin) / Dnominal from the wall profile around the fitted axis: the inliers'
 *     distances rho_i(phi_i) are fitted with harmonics up to 4 (up to 2 when the ring covers less
 *     than 300 deg), D(phi) = rho(phi) + rho(phi + 180 deg), extremes over phi. Dnominal is the
 *     nominal diameter given in the options, or the fitted mean diameter 2R.
 *  4. The deviation of every point from the fitted wall, e_i above: NEGATIVE = the surface is
 *     INSIDE the fitted wall (a dent, a deposit), positive = outside (a bulge, a joint gap).
 *  5. Angular sectors (polar angles of the profile, deg): runs of rejected points (Tukey weight
 *     0: the occluded wiring sector of 002 Fig. 7 when stray detections appear there, dents
 *     deeper than the rejection threshold) and runs of samples with no point.
 *
 * What one ring does and does not determine (docs/elements/conetriangulate.md): the radius
 * (the minor semi-axis of the ellipse-like ring) and the axis offset are well determined; the
 * tilt shows as the second-order ellipticity of the cross-section (R / cos(tilt) vs R) and,
 * when the ring is off the pipe axis, as a coupling with the ring's depth variation. The
 * ellipticity looks exactly like ovality, so one ring cannot separate tilt from ovality:
 *  - `auto` (the default) fits both per ring and keeps the oval model only when the data
 *    support it: BIC (robust chi-square with Tukey's rho at a common scale, the tilt prior's
 *    chi-square, ln n per extra parameter), an oval amplitude >= 8 sigma (the linearised test
 *    alone lets an oval fit of a round ring drift along the tilt-ovality valley) and >= 300 deg
 *    covered. The oval stage restarts the tilt from the prior mean and continues from the round
 *    fit's inliers, so smooth ovality is modelled, not rejected, and dents are still rejected.
 *    The model the previous ring kept runs first (warm start), the other continues from it:
 *    transitions between round and oval stretches are judged afresh on every ring. PipeFit
 *    reports the model kept (shape), the evidence, and ovality_error / ovality_valid. Limit: an
 *    ellipticity a plausible tilt explains is taken as tilt (at 0.05 px noise on the Table I
 *    sensor the oval model is found from ~0.7 % ovality; a tilt t read as ovality is
 *    1/cos t - 1, 0.0014 at 3 deg);
 *  - `round` attributes all ellipticity to the tilt: on a round pipe the tilt and
 *    the diameter come out precisely (+-0.003 mm in 2R at 0.05 px noise), but an ovality of 1 %
 *    then shows as a tilt of ~8 deg and a diameter off by half a millimetre;
 *  - `oval` adds the second harmonic to the wall: right for oval pipes when the tilt is known
 *    (tilt-x/tilt-y with tilt-sigma 0, e.g. from an IMU or the robot's state, as 002 III
 *    proposes) or comes from a window of rings taken while the sensor moves along its optical
 *    axis (the wall drifts by tan(tilt) per mm travelled); with the tilt free, one ring gives the
 *    diameter only to ~+-0.09 mm (1 sigma at 0.05 px), which the reported diameter-error says.
 * The oval fit starts from the round one (its inliers), so dents are rejected the same way.
 *
 * Field names of the `pipe-fit` structure are the constants in laser3d::pipe_fit_field
 * (gst/pipe_fit_structure.h); keep them stable (profileplot and host tools read them).
 */
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace laser3d {

/* Wall model. Round and Oval are the models a fit reports (PipeFit::shape); Auto (the default)
 * fits both and keeps the one the data support (see the header comment). */
enum class PipeShape { Round, Oval, Auto };
const char *to_string(PipeShape shape);

/* One point given to the fit. */
struct RingPoint {
  Eigen::Vector3d position;         /* mm, camera frame (moved into the current frame) */
  double polar_angle_deg = 0;       /* angle of its profile sample (image convention) */
  double image_radius_px = 0;       /* r_c of the sample, px; NaN when unknown */
  int index = -1;                   /* sample index in the current ring; -1: older ring */
};

struct PipeFitOptions {
  PipeShape shape = PipeShape::Auto;
  /* Tilt prior (deg, the R_y(tilt_y) R_x(tilt_x) convention): mean and standard deviation
   * (applied to the axis slopes); sigma 0 holds the tilt at the mean. */
  double tilt_x_deg = 0, tilt_y_deg = 0;
  double tilt_sigma_deg = 10;
  double tukey_k = 4.685;          /* rejection threshold in robust sigmas */
  double min_scale_mm = 0.005;     /* floor of the robust scale (noise-free synthetic data) */
  int min_points = 20;             /* fewer finite points: no fit */
  double nominal_diameter_mm = 0;  /* Dnominal for the ovality; 0 = the fitted 2R */
  int min_sector_samples = 3;
  /* Warm start (consecutive rings of a stream): start from this fit instead of the consensus
   * circle, Tukey weights from the first pass. Falls back to the cold start when fewer than
   * 80 % of the points stay inliers (the pipe changed). nullptr or invalid: cold start. */
  const struct PipeFit *previous = nullptr;
};

/* 002 III.D.1: r(theta) = mean + sum_k (cos_k cos k theta + sin_k sin k theta), k = 1..4. */
struct TrigRegression {
  bool valid = false;
  int n = 0;
  double mean = 0;
  std::array<double, 4> cos{}, sin{};
  double sigma_est = 0; /* sqrt(SSE / (n - 9)) */
  double evaluate(double theta_rad) const;
};
/* Least squares over the samples whose `use` entry is non-zero (all when use is empty).
 * Invalid when fewer than 12 samples or the design matrix is rank deficient (too short arc). */
TrigRegression fit_trigonometric(const std::vector<double> &theta_rad,
                                 const std::vector<double> &value,
                                 const std::vector<uint8_t> &use = {});

struct AngularSector {
  double start_deg = 0, end_deg = 0;
  int samples = 0;
};

struct PipeFit {
  bool valid = false;
  std::string reason;                /* why not valid */
  PipeShape shape = PipeShape::Round;
  int rings = 1, points = 0, inliers = 0, samples = 0;
  double radius_mm = 0, radius_error_mm = 0;
  double center_x_mm = 0, center_y_mm = 0, ring_depth_mm = 0; /* axis at z_0 */
  double axis_x_mm = 0, axis_y_mm = 0;                        /* axis at z = 0 */
  double tilt_x_deg = 0, tilt_y_deg = 0, tilt_deg = 0, tilt_error_deg = 0;
  double oval_cos_mm = 0, oval_sin_mm = 0; /* c_2, s_2 of the `oval` model */
  double rms_mm = 0, sigma_mm = 0;
  double ovality = 0, diameter_max_mm = 0, diameter_min_mm = 0, nominal_diameter_mm = 0;
  double ovality_angle_deg = 0;
  /* 1-sigma uncertainty of `ovality` (same units); ovality_valid is false when the value cannot
   * be trusted: uncertainty above kMaxOvalityError, or the ring covers less than 300 deg around
   * the axis (the profile's 2nd harmonic is then extrapolated). */
  double ovality_error = 0;
  bool ovality_valid = false;
  /* Auto: the evidence for the oval model, BIC(round) - BIC(oval) (> 0: oval kept); 0 for a
   * fixed model. */
  double oval_evidence = 0;
  TrigRegression fourier_mm, fourier_px;
  double deepest_deviation_mm = 0, deepest_angle_deg = 0;
  int deepest_index = -1;
  std::vector<float> deviation_mm;   /* per sample of the current ring, NaN: no point */
  std::vector<uint8_t> outlier;      /* per sample of the current ring: rejected by the fit */
  std::vector<AngularSector> outlier_sectors, gap_sectors;
  int iterations = 0;   /* reweighting passes (all models tried) */
  bool warm_start = false; /* started from PipeFitOptions::previous */

  double diameter_mm() const { return 2 * radius_mm; }
  Eigen::Vector3d axis_direction() const;
  /* Wall radius of the fitted model at angle phi around the axis (rad). */
  double wall_radius(double phi_rad) const;
};

/* Largest 1-sigma ovality uncertainty reported as valid (half the 0.002 the tests hold). */
inline constexpr double kMaxOvalityError = 0.001;

/* Fits the points. `samples` is the current ring's sample count and `sample_angle_deg` its
 * polar angle per sample (for the deviation array and the sectors); points of the current ring
 * carry their sample index, older rings' points index -1. `full_circle` says whether the grid
 * wraps around 360 deg (sectors may then wrap). */
PipeFit fit_pipe(const std::vector<RingPoint> &points, int samples,
                 const std::vector<double> &sample_angle_deg, bool full_circle,
                 const PipeFitOptions &options);

}  // namespace laser3d
