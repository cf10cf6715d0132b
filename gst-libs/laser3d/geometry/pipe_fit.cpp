// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "pipe_fit.h"

#include "pipe_fit_kernels.h"
#include "pipe_fit_stages.h"

#include <laser3d/core/numeric.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <type_traits>
#include <utility>

namespace laser3d {

using namespace pipe_fit_stages;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kHuberK = 1.345;      /* 95 % efficiency at the normal */
constexpr int kHuberPasses = 1;        /* convex weights first: no local minimum from a rough start */
constexpr int kMaxPasses = 30;
constexpr double kWarmSettled = 0.3;   /* irls_stage: a warm start's first step, in robust scales */

using Mat = Eigen::Matrix<double, kParams, kParams>;

/* R_y(tilt_y) R_x(tilt_x) e_z */
Eigen::Vector3d axis_from_tilts(double tilt_x_deg, double tilt_y_deg) {
  const double tx = tilt_x_deg * kDeg, ty = tilt_y_deg * kDeg;
  return Eigen::Vector3d(std::sin(ty) * std::cos(tx), -std::sin(tx), std::cos(ty) * std::cos(tx));
}

/* Circle through three points (2D); false when they are (nearly) collinear. */
bool circle_through(const Eigen::Vector2d &p, const Eigen::Vector2d &q, const Eigen::Vector2d &r,
                    Eigen::Vector2d *centre, double *radius) {
  const Eigen::Vector2d b = q - p, c = r - p;
  const double d = 2 * (b.x() * c.y() - b.y() * c.x());
  const double scale = b.squaredNorm() * c.squaredNorm();
  if (!(std::abs(d) > 1e-9 * std::sqrt(scale))) return false;
  const double b2 = b.squaredNorm(), c2 = c.squaredNorm();
  const Eigen::Vector2d o((c.y() * b2 - b.y() * c2) / d, (b.x() * c2 - c.x() * b2) / d);
  *centre = p + o;
  *radius = o.norm();
  return std::isfinite(*radius);
}

/* Algebraic (Kasa) circle: minimises sum (x^2 + y^2 + D x + E y + F)^2 over the used points.
 * Biased on short noisy arcs, which is why it only starts the geometric fit. */
bool kasa_circle(const std::vector<Eigen::Vector2d> &pts, const std::vector<uint8_t> &use,
                 Eigen::Vector2d *centre, double *radius) {
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  /* centred for conditioning */
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  int n = 0;
  for (size_t i = 0; i < pts.size(); ++i)
    if (use[i]) {
      mean += pts[i];
      ++n;
    }
  if (n < 3) return false;
  mean /= n;
  for (size_t i = 0; i < pts.size(); ++i) {
    if (!use[i]) continue;
    const Eigen::Vector2d p = pts[i] - mean;
    const Eigen::Vector3d row(p.x(), p.y(), 1.0);
    ata += row * row.transpose();
    atb -= row * p.squaredNorm();
  }
  const Eigen::Vector3d s = ata.ldlt().solve(atb);
  const Eigen::Vector2d o(-s.x() / 2, -s.y() / 2);
  const double r2 = o.squaredNorm() - s.z();
  if (!(r2 > 0) || !o.allFinite()) return false;
  *centre = mean + o;
  *radius = std::sqrt(r2);
  return true;
}

/* Least squares trigonometric series of order `order` (1..4). */
struct Harmonics {
  bool valid = false;
  int order = 0, n = 0;
  double mean = 0;
  std::array<double, 4> c{}, s{};
  double sse = 0;
  /* covariance of the 2nd harmonic (c_2, s_2): sse / (n - p) x (A'A)^-1 (order >= 2) */
  double var_c2 = 0, var_s2 = 0, cov_c2s2 = 0;
  double operator()(double t) const {
    const double c1 = std::cos(t), s1 = std::sin(t);
    double ck = c1, sk = s1, v = mean;
    for (int k = 1; k <= order; ++k) {
      v += c[size_t(k - 1)] * ck + s[size_t(k - 1)] * sk;
      const double next = ck * c1 - sk * s1; /* cos((k+1)t), sin((k+1)t) by angle addition */
      sk = sk * c1 + ck * s1;
      ck = next;
    }
    return v;
  }
};

/* Least squares harmonics of order `order` for one or two value series over the same samples
 * t_i, given as cos t_i and sin t_i (002's regression of R_c in mm and of r_c in px share the
 * design; the wall profile's angle around the axis comes as a unit vector). Normal equations in
 * fixed-size storage (at most 9 unknowns): the basis is orthogonal over a full ring and well
 * conditioned over the arcs a ring leaves, so squaring the condition number costs nothing
 * measurable, and it is ~30x cheaper than a QR of the n x 9 matrix. A'A is not accumulated
 * product by product (45 multiply-adds a sample at order 4): every product of two basis terms is
 * a harmonic of order up to 2 x order (cos j cos k = (cos(j-k) + cos(j+k)) / 2, sin j sin k =
 * (cos(j-k) - cos(j+k)) / 2, cos j sin k = (sin(k+j) + sin(k-j)) / 2), so the sums of cos m t
 * and sin m t for m = 0..2 x order (pipe_fit_kernels::harmonic_sums, vectorised) give all of
 * A'A. Every sample given is used (the callers pass the finite, used ones). */
void fit_harmonics_cs(const double *cos_t, const double *sin_t, const double *const *series,
                      int k_series, size_t n_samples, int order, Harmonics *out) {
  constexpr int kMax = 9;
  const int p = 1 + 2 * order;
  if (k_series < 1 || k_series > 2) return; /* one or two series (the storage below) */
  double sum_cos[9] = {}, sum_sin[9] = {}, atb[2][kMax] = {}, btb[2] = {};
  pipe_fit_kernels::harmonic_sums(cos_t, sin_t, series, k_series, n_samples, order, sum_cos, sum_sin,
                                  atb, btb);
  const int n = int(n_samples);
  for (int k = 0; k < k_series; ++k) {
    out[k] = Harmonics();
    out[k].order = order;
    out[k].n = n;
  }
  if (n < p + 3) return;
  /* the basis term of row r: cos (kind 0) or sin (kind 1) of order (r + 1) / 2 (row 0: cos 0) */
  auto signed_sin = [&](int m) { return m >= 0 ? sum_sin[m] : -sum_sin[-m]; };
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMax, kMax> m(p, p);
  for (int r = 0; r < p; ++r) {
    const int j = (r + 1) / 2;
    const bool j_sin = r > 0 && r % 2 == 0;
    for (int c = r; c < p; ++c) {
      const int k = (c + 1) / 2;
      const bool k_sin = c > 0 && c % 2 == 0;
      const int diff = j > k ? j - k : k - j;
      double v;
      if (!j_sin && !k_sin)
        v = 0.5 * (sum_cos[diff] + sum_cos[j + k]);
      else if (j_sin && k_sin)
        v = 0.5 * (sum_cos[diff] - sum_cos[j + k]);
      else if (!j_sin) /* cos j sin k */
        v = 0.5 * (sum_sin[j + k] + signed_sin(k - j));
      else /* sin j cos k */
        v = 0.5 * (sum_sin[j + k] + signed_sin(j - k));
      m(r, c) = m(c, r) = v;
    }
  }
  /* A short arc makes high harmonics collinear: refuse rather than return wild terms
   * (relative pivot below 1e-12, i.e. a singular value ratio below 1e-6). */
  const Eigen::LDLT<decltype(m)> ldlt(m);
  const auto d = ldlt.vectorD();
  if (!(d.minCoeff() > 1e-12 * d.maxCoeff())) return;
  /* the (c_2, s_2) block of (A'A)^-1, shared by the series */
  double inv_c2c2 = 0, inv_s2s2 = 0, inv_c2s2 = 0;
  if (order >= 2) {
    Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMax, 1> e(p);
    e.setZero();
    e(3) = 1;
    const auto col3 = ldlt.solve(e).eval();
    e.setZero();
    e(4) = 1;
    const auto col4 = ldlt.solve(e).eval();
    inv_c2c2 = col3(3);
    inv_s2s2 = col4(4);
    inv_c2s2 = col3(4);
  }
  for (int k = 0; k < k_series; ++k) {
    Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMax, 1> b(p);
    for (int r = 0; r < p; ++r) b(r) = atb[k][r];
    const auto x = ldlt.solve(b).eval();
    if (!x.allFinite()) continue;
    Harmonics &h = out[k];
    h.mean = x(0);
    for (int j = 1; j <= order; ++j) {
      h.c[size_t(j - 1)] = x(2 * j - 1);
      h.s[size_t(j - 1)] = x(2 * j);
    }
    /* SSE = b'b - x'A'b at the solution */
    h.sse = std::max(btb[k] - x.dot(b), 0.0);
    if (order >= 2) {
      const double s2 = h.sse / double(n - p);
      h.var_c2 = s2 * inv_c2c2;
      h.var_s2 = s2 * inv_s2s2;
      h.cov_c2s2 = s2 * inv_c2s2;
    }
    h.valid = true;
  }
}

/* The same from angles (rad) and a use mask (all when empty): the finite used samples, their
 * cos and sin from libm. */
void fit_harmonics_series(const std::vector<double> &theta, const std::vector<const std::vector<double> *> &series,
                          const std::vector<uint8_t> &use, int order, Harmonics *out) {
  const size_t k_series = series.size();
  if (k_series < 1 || k_series > 2) return;
  std::vector<double> c, s, v[2];
  for (size_t i = 0; i < theta.size(); ++i) {
    if (!(use.empty() || use[i]) || !std::isfinite(theta[i])) continue;
    bool finite = true;
    for (size_t k = 0; k < k_series; ++k) finite = finite && std::isfinite((*series[k])[i]);
    if (!finite) continue;
    c.push_back(std::cos(theta[i]));
    s.push_back(std::sin(theta[i]));
    for (size_t k = 0; k < k_series; ++k) v[k].push_back((*series[k])[i]);
  }
  const double *values[2] = {v[0].data(), v[1].data()};
  fit_harmonics_cs(c.data(), s.data(), values, int(k_series), c.size(), order, out);
}

Harmonics fit_harmonics(const std::vector<double> &theta, const std::vector<double> &value,
                        const std::vector<uint8_t> &use, int order) {
  Harmonics h;
  fit_harmonics_series(theta, {&value}, use, order, &h);
  return h;
}

TrigRegression to_regression(const Harmonics &h) {
  TrigRegression t;
  t.n = h.n;
  if (!h.valid) return t;
  t.valid = true;
  t.mean = h.mean;
  t.cos = h.c;
  t.sin = h.s;
  t.sigma_est = std::sqrt(h.sse / double(h.n - 9)); /* 002 III.D.1, n - p degrees of freedom */
  return t;
}

using pipe_fit_kernels::WallGeometry;

/* The points as a structure of arrays (the kernels' input). */
struct PointArrays {
  pipe_fit_kernels::Buffer x, y, z;
  explicit PointArrays(const std::vector<Eigen::Vector3d> &points)
      : x(points.size()), y(points.size()), z(points.size()) {
    for (size_t i = 0; i < points.size(); ++i) {
      x[i] = points[i].x();
      y[i] = points[i].y();
      z[i] = points[i].z();
    }
  }
  explicit PointArrays(const std::vector<const RingPoint *> &points)
      : x(points.size()), y(points.size()), z(points.size()) {
    for (size_t i = 0; i < points.size(); ++i) {
      x[i] = points[i]->position.x();
      y[i] = points[i]->position.y();
      z[i] = points[i]->position.z();
    }
  }
  size_t size() const { return x.size(); }
};

/* The cylinder of parameters p (axis through (c_x, c_y, z0) along u = (a, b, 1)) for the
 * kernels: the basis around the axis is e1 = camera x projected, e2 = w x e1 (~ camera y). */
pipe_fit_kernels::CylinderFrame cylinder_frame(const Vec &p, double z0, PipeShape shape) {
  pipe_fit_kernels::CylinderFrame f;
  const Eigen::Vector3d u(p(kA), p(kB), 1.0);
  const double n2 = u.squaredNorm();
  const Eigen::Vector3d w = u / std::sqrt(n2);
  const Eigen::Vector3d e1 = (Eigen::Vector3d::UnitX() - w.x() * w).normalized();
  const Eigen::Vector3d e2 = w.cross(e1);
  f.cx = p(kCx);
  f.cy = p(kCy);
  f.z0 = z0;
  f.a = p(kA);
  f.b = p(kB);
  f.inv_n2 = 1.0 / n2;
  for (int k = 0; k < 3; ++k) {
    f.e1[k] = e1(k);
    f.e2[k] = e2(k);
  }
  f.radius = p(kR);
  f.oval = shape == PipeShape::Oval;
  f.c2 = p(kC2);
  f.s2 = p(kS2);
  return f;
}

/* Residuals, distances, angles around the axis and Jacobian terms of every point at p. */
void evaluate(const PointArrays &pts, const Vec &p, double z0, PipeShape shape, WallGeometry *out) {
  pipe_fit_kernels::evaluate_wall(pts.x.data(), pts.y.data(), pts.z.data(), pts.size(),
                                  cylinder_frame(p, z0, shape), out);
}

/* Degrees covered by the angles given as cos, sin (5 deg bins). */
int angular_coverage_of(const double *cos_t, const double *sin_t, size_t n) {
  std::vector<int, pipe_fit_kernels::UninitialisedAllocator<int>> bin(n);
  pipe_fit_kernels::angle_bins_5deg(cos_t, sin_t, n, bin.data());
  std::array<uint8_t, 72> bins{};
  for (int b : bin) bins[size_t(b)] = 1;
  return std::accumulate(bins.begin(), bins.end(), 0) * 5;
}

double huber_weight(double r, double c) {
  const double a = std::abs(r);
  return a <= c ? 1.0 : c / a;
}

/* Degrees around the axis covered by inliers (5 deg bins). */
int angular_coverage_deg(const std::vector<PointOnWall> &points) {
  std::vector<double> c, s;
  for (const PointOnWall &p : points)
    if (p.weight > 0) {
      c.push_back(p.cos_phi);
      s.push_back(p.sin_phi);
    }
  return angular_coverage_of(c.data(), s.data(), c.size());
}

constexpr int kFullRingCoverageDeg = 300; /* below: a partial ring (ovality extrapolated) */
constexpr double kOvalSignificance = 8;   /* auto: oval amplitude / its 1-sigma uncertainty */

/* 1-sigma uncertainty of A = hypot(c, s) from the covariance of (c, s) (along the direction of
 * (c, s); the mean of both variances when A is ~0). */
double amplitude_error(double c, double s, double var_c, double var_s, double cov_cs) {
  const double a = std::hypot(c, s);
  double var;
  if (a > 1e-12) {
    const double uc = c / a, us = s / a;
    var = uc * uc * var_c + us * us * var_s + 2 * uc * us * cov_cs;
  } else {
    var = 0.5 * (var_c + var_s);
  }
  return std::sqrt(std::max(var, 0.0));
}

}  // namespace

const char *to_string(PipeShape shape) {
  switch (shape) {
    case PipeShape::Oval: return "oval";
    case PipeShape::Auto: return "auto";
    case PipeShape::Round: break;
  }
  return "round";
}

double TrigRegression::evaluate(double t) const {
  Harmonics h;
  h.order = 4;
  h.mean = mean;
  h.c = cos;
  h.s = sin;
  return h(t);
}

TrigRegression fit_trigonometric(const std::vector<double> &theta, const std::vector<double> &value,
                                 const std::vector<uint8_t> &use) {
  return to_regression(fit_harmonics(theta, value, use, 4));
}

Eigen::Vector3d PipeFit::axis_direction() const { return axis_from_tilts(tilt_x_deg, tilt_y_deg); }

double PipeFit::wall_radius(double phi) const {
  if (shape == PipeShape::Round) return radius_mm;
  return radius_mm + oval_cos_mm * std::cos(2 * phi) + oval_sin_mm * std::sin(2 * phi);
}

/* ---- the stages (pipe_fit_stages.h) --------------------------------------------------------- */

namespace pipe_fit_stages {

/* Runs of set entries of `mask` (inclusive index pairs); with `wrap` a run may continue from the
 * last sample to the first (then first > last). */
std::vector<std::pair<int, int>> find_runs(const std::vector<uint8_t> &mask, bool wrap) {
  std::vector<std::pair<int, int>> runs;
  const int n = int(mask.size());
  if (n == 0) return runs;
  int set = 0;
  for (uint8_t m : mask) set += m ? 1 : 0;
  if (set == n) {
    runs.emplace_back(0, n - 1);
    return runs;
  }
  /* start scanning right after an unset sample so wrapped runs come out whole; k walks the
   * samples from there (wrapping without a division a sample) */
  int start = 0;
  if (wrap) {
    while (mask[size_t(start)]) ++start;
  }
  int k = start;
  auto advance = [&](int j) { return j + 1 == n ? 0 : j + 1; };
  int i = 0;
  while (i < n) {
    if (!mask[size_t(k)]) {
      ++i;
      k = advance(k);
      continue;
    }
    const int first = k;
    int last = k;
    while (i < n && mask[size_t(k)]) {
      last = k;
      ++i;
      k = advance(k);
    }
    if (wrap || first <= last) runs.emplace_back(first, last);
  }
  if (!wrap) {
    std::sort(runs.begin(), runs.end());
  }
  return runs;
}

int run_length(const std::pair<int, int> &run, int n) {
  return run.second >= run.first ? run.second - run.first + 1 : n - run.first + run.second + 1;
}


std::vector<AngularSector> gap_sectors(const std::vector<uint8_t> &has_point,
                                       const std::vector<double> &sample_angle_deg,
                                       bool full_circle, int min_samples) {
  const int samples = int(has_point.size());
  std::vector<uint8_t> missing(static_cast<size_t>(samples));
  for (int i = 0; i < samples; ++i) missing[size_t(i)] = uint8_t(has_point[size_t(i)] == 0);
  std::vector<AngularSector> sectors;
  for (const auto &run : find_runs(missing, full_circle)) {
    const int len = run_length(run, samples);
    if (len < min_samples) continue;
    sectors.push_back({wrap_deg(sample_angle_deg[size_t(run.first)]),
                       wrap_deg(sample_angle_deg[size_t(run.second)]), len});
  }
  return sectors;
}

std::optional<Circle> consensus_circle(const std::vector<Eigen::Vector2d> &xy) {
  const size_t n = xy.size();
  std::vector<uint8_t> use(n, 1);
  Circle circle;
  if (!kasa_circle(xy, use, &circle.centre, &circle.radius)) return std::nullopt;
  std::vector<double> dev(n);
  for (size_t i = 0; i < n; ++i) dev[i] = std::abs((xy[i] - circle.centre).norm() - circle.radius);
  const double threshold = std::clamp(3 * kMadToSigma * median(dev), 0.2, 5.0);
  const size_t third = std::max<size_t>(1, n / 3);
  const size_t hypotheses = std::min<size_t>(32, n);
  int best = -1;
  Circle best_circle = circle;
  for (size_t h = 0; h < hypotheses; ++h) {
    const size_t i = (h * n) / hypotheses;
    Eigen::Vector2d c;
    double r;
    if (!circle_through(xy[i], xy[(i + third) % n], xy[(i + 2 * third) % n], &c, &r)) continue;
    int count = 0;
    for (size_t k = 0; k < n; ++k) count += std::abs((xy[k] - c).norm() - r) < threshold;
    if (count > best) {
      best = count;
      best_circle = {c, r};
    }
  }
  for (size_t k = 0; k < n; ++k)
    use[k] = std::abs((xy[k] - best_circle.centre).norm() - best_circle.radius) < threshold;
  if (!kasa_circle(xy, use, &circle.centre, &circle.radius)) circle = best_circle;
  return circle;
}

TiltPrior TiltPrior::from_options(const PipeFitOptions &opt) {
  TiltPrior prior;
  prior.fixed = !(opt.tilt_sigma_deg > 0);
  const Eigen::Vector3d w0 = axis_from_tilts(opt.tilt_x_deg, opt.tilt_y_deg);
  prior.a0 = w0.x() / w0.z();
  prior.b0 = w0.y() / w0.z();
  prior.inv_var = prior.fixed
                      ? 0.0
                      : 1.0 / std::pow(std::tan(std::min(opt.tilt_sigma_deg, 80.0) * kDeg), 2);
  return prior;
}

std::vector<int> TiltPrior::active_params(PipeShape shape) const {
  std::vector<int> a = {kCx, kCy};
  if (!fixed) {
    a.push_back(kA);
    a.push_back(kB);
  }
  a.push_back(kR);
  if (shape == PipeShape::Oval) {
    a.push_back(kC2);
    a.push_back(kS2);
  }
  return a;
}

double robust_scale(const double *residual, size_t n, double min_scale) {
  if (n == 0) return min_scale;
  pipe_fit_kernels::Buffer scratch(residual, residual + n);
  const double med = median_in_place(scratch.data(), n);
  for (size_t i = 0; i < n; ++i) scratch[i] = std::abs(residual[i] - med);
  return std::max(kMadToSigma * median_in_place(scratch.data(), n), min_scale);
}

double robust_scale(const std::vector<double> &residual, double min_scale) {
  return robust_scale(residual.data(), residual.size(), min_scale);
}

}  // namespace pipe_fit_stages

namespace {

/* The weighted least-squares problem of one reweighting pass: the cylinder's residuals with
 * fixed weights, plus the tilt prior scaled by the robust scale. */
class WeightedCylinder {
 public:
  WeightedCylinder(const PointArrays &points, double z0, PipeShape shape, const TiltPrior &prior,
                   const std::vector<double> &weight, double scale)
      : points_(points), z0_(z0), shape_(shape), active_(prior.active_params(shape)),
        prior_(prior), weight_(weight), scale_(scale) {}

  int unknowns() const { return int(active_.size()); }

  /* The prior's part of the cost at q. */
  double prior_cost(const Vec &q) const {
    return scale_ * scale_ * prior_.inv_var *
           ((q(kA) - prior_.a0) * (q(kA) - prior_.a0) + (q(kB) - prior_.b0) * (q(kB) - prior_.b0));
  }

  double cost_of(const WallGeometry &geo, const Vec &q) const {
    return pipe_fit_kernels::weighted_sse(weight_.data(), geo.residual.data(), geo.size()) + prior_cost(q);
  }

  /* Gauss-Newton normal equations over the active parameters at q (geo: the points there):
   * hs d = -gs. */
  void normal_equations(const Vec &q, const WallGeometry &geo, Eigen::MatrixXd *hs,
                        Eigen::VectorXd *gs) const {
    const int m = unknowns();
    double hh[kParams][kParams] = {}, gg[kParams] = {};
    const double inv_n2 = 1.0 / (1.0 + q(kA) * q(kA) + q(kB) * q(kB));
    pipe_fit_kernels::cylinder_normal_equations(geo, weight_.data(), geo.size(), inv_n2,
                                                shape_ == PipeShape::Oval, hh, gg);
    hs->resize(m, m);
    gs->resize(m);
    for (int r = 0; r < m; ++r) {
      const int pr = active_[size_t(r)];
      (*gs)(r) = gg[pr];
      for (int c = 0; c < m; ++c) {
        const int pc = active_[size_t(c)];
        (*hs)(r, c) = pc >= pr ? hh[pr][pc] : hh[pc][pr];
      }
    }
    const double prior_w = scale_ * scale_ * prior_.inv_var;
    for (int r = 0; r < m; ++r) {
      if (active_[size_t(r)] == kA) {
        (*hs)(r, r) += prior_w;
        (*gs)(r) += prior_w * (q(kA) - prior_.a0);
      } else if (active_[size_t(r)] == kB) {
        (*hs)(r, r) += prior_w;
        (*gs)(r) += prior_w * (q(kB) - prior_.b0);
      }
    }
  }

  /* One Levenberg-Marquardt step from p, whose geometry is *geo: the first damped step that
   * lowers the cost is taken, and *geo then holds the points at the new p (the trial's
   * evaluation is the next pass's). Returns the step (0 when none lowered the cost); *cost holds
   * the cost at the returned p. */
  Vec step(Vec *p, WallGeometry *geo, WallGeometry *scratch, double *cost) const {
    const int m = unknowns();
    *cost = cost_of(*geo, *p);
    Eigen::MatrixXd hs;
    Eigen::VectorXd gs;
    normal_equations(*p, *geo, &hs, &gs);
    double lambda = 1e-4;
    for (int tries = 0; tries < 10; ++tries) {
      Eigen::MatrixXd damped = hs;
      for (int r = 0; r < m; ++r) damped(r, r) += lambda * std::max(hs(r, r), 1e-12);
      const Eigen::VectorXd d = damped.ldlt().solve(-gs);
      if (d.allFinite()) {
        Vec trial = *p;
        for (int r = 0; r < m; ++r) trial(active_[size_t(r)]) += d(r);
        evaluate(points_, trial, z0_, shape_, scratch);
        const double trial_cost = cost_of(*scratch, trial);
        if (trial_cost <= *cost) {
          const Vec taken = trial - *p;
          *p = trial;
          *cost = trial_cost;
          std::swap(*geo, *scratch);
          return taken;
        }
      }
      lambda *= 10;
    }
    return Vec::Zero();
  }

 private:
  const PointArrays &points_;
  double z0_;
  PipeShape shape_;
  std::vector<int> active_;
  TiltPrior prior_;
  const std::vector<double> &weight_;
  double scale_;
};

/* One IRLS stage from fit->p: reweight (Huber for the first `huber_passes`, then Tukey) and
 * minimise the weighted problem, until the inlier set and the parameters settle. Updates
 * p, residual, weight, scale and passes of *fit; false (with fit->failure when the support was
 * lost) when the stage failed. */
bool irls_stage(const PointArrays &points, double z0, PipeShape shape, int huber_passes,
                const TiltPrior &prior, const PipeFitOptions &opt, CylinderFit *fit, bool warm = false) {
  const size_t n = points.size();
  const int m = int(prior.active_params(shape).size());
  WallGeometry geometry, scratch;
  evaluate(points, fit->p, z0, shape, &geometry);
  double previous_cost = HUGE_VAL;
  for (int pass = 0; pass < kMaxPasses; ++pass) {
    fit->residual.assign(geometry.residual.begin(), geometry.residual.end());
    fit->scale = robust_scale(fit->residual, opt.min_scale_mm);
    const bool huber = pass < huber_passes;
    int used = 0;
    if (huber) {
      for (size_t i = 0; i < n; ++i) {
        fit->weight[i] = huber_weight(fit->residual[i], kHuberK * fit->scale);
        used += fit->weight[i] > 0;
      }
    } else {
      used = int(pipe_fit_kernels::tukey_weights(fit->residual.data(), n, opt.tukey_k * fit->scale,
                                                 fit->weight.data()));
    }
    fit->inliers_used = used;
    if (used < m + 3) {
      fit->failure = "robust fit lost its support (" + std::to_string(used) + " inliers)";
      return false;
    }
    const WeightedCylinder problem(points, z0, shape, prior, fit->weight, fit->scale);
    double cost = 0;
    const Vec step_total = problem.step(&fit->p, &geometry, &scratch, &cost);
    fit->passes += 1;
    /* settled: the pass moved the parameters by less than 2 % of the robust scale (the
     * noise of one point; the fit's own 1-sigma over 720 points is ~4 % of it, and what the
     * passes still to come would move is a fraction of the last step: 0.5 % cost 3.4 passes a
     * warm-started ring, 2 % about 2.6), or the scale-normalised cost no longer moves. Points flipping
     * across the Tukey threshold do not keep it going (their weight is ~0 there), nor does
     * the MAD scale creeping by parts in 10^4. A stage that used all passes still holds its
     * best estimate. */
    const double normalised = cost / (fit->scale * fit->scale);
    const bool still = std::abs(previous_cost - normalised) <= 1e-4 * normalised;
    previous_cost = normalised;
    if (!huber && (still || step_total.norm() < 0.02 * fit->scale)) break;
    /* A warm start whose first pass moved the parameters by less than kWarmSettled of the
     * robust scale began where this ring's weights are the previous ring's to within a few
     * per cent: a second pass would move them by a fraction of that (below the 2 % above, and
     * far below the fit's own uncertainty). One pass a ring along a steady pipe. */
    if (warm && pass == 0 && step_total.norm() < kWarmSettled * fit->scale) break;
  }
  return fit->p.allFinite() && fit->p(kR) > 0;
}

Vec cold_start_parameters(const Circle &circle, const TiltPrior &prior) {
  Vec p = Vec::Zero();
  p(kCx) = circle.centre.x();
  p(kCy) = circle.centre.y();
  p(kA) = prior.a0;
  p(kB) = prior.b0;
  p(kR) = circle.radius;
  return p;
}

/* the previous axis, moved to this ring's depth */
Vec warm_start_parameters(const PipeFit &previous, const TiltPrior &prior, double z0) {
  Vec p = Vec::Zero();
  const Eigen::Vector3d w = previous.axis_direction();
  p(kA) = prior.fixed ? prior.a0 : w.x() / w.z();
  p(kB) = prior.fixed ? prior.b0 : w.y() / w.z();
  p(kCx) = previous.axis_x_mm + p(kA) * z0;
  p(kCy) = previous.axis_y_mm + p(kB) * z0;
  p(kR) = previous.radius_mm;
  p(kC2) = previous.oval_cos_mm;
  p(kS2) = previous.oval_sin_mm;
  return p;
}

std::vector<Eigen::Vector2d> camera_xy(const PointArrays &points) {
  std::vector<Eigen::Vector2d> xy(points.size());
  for (size_t i = 0; i < points.size(); ++i) xy[i] = Eigen::Vector2d(points.x[i], points.y[i]);
  return xy;
}

}  // namespace


namespace {

/* Sets the axis slopes to the prior mean, keeping the axis centre at z0. */
void hold_tilt(const TiltPrior &prior, double /*z0*/, Vec *p) {
  (*p)(kA) = prior.a0;
  (*p)(kB) = prior.b0;
}

/* One fixed model (Round or Oval): warm start from `previous` (any shape; a round previous fit
 * has c_2 = s_2 = 0) when it keeps 80 % of the points, else the cold start. */
CylinderFit fit_model(const PointArrays &points, double z0,
                      const PipeFitOptions &opt, PipeShape shape, const TiltPrior &prior) {
  const size_t n = points.size();
  CylinderFit fit;
  fit.shape = shape;
  fit.residual.assign(n, 0.0);
  fit.weight.assign(n, 1.0);
  const bool warm = opt.previous && opt.previous->valid && opt.previous->radius_mm > 0;
  /* The round fit is well conditioned and finds the outliers; the oval model (whose extra
   * freedom could otherwise bend towards a dent) continues from it with Tukey weights. A warm
   * start runs the final model directly and must keep 80 % of the points. */
  if (warm) {
    fit.p = warm_start_parameters(*opt.previous, prior, z0);
    if (shape == PipeShape::Round) fit.p(kC2) = fit.p(kS2) = 0;
    if (prior.fixed) hold_tilt(prior, z0, &fit.p);
    fit.ok = irls_stage(points, z0, shape, 0, prior, opt, &fit, true);
    fit.warm_start = fit.ok && fit.inliers_used >= int(0.8 * double(n));
    if (fit.warm_start) return fit;
    fit.failure.clear();
    std::fill(fit.weight.begin(), fit.weight.end(), 1.0);
  }
  const std::optional<Circle> circle = consensus_circle(camera_xy(points));
  if (!circle) {
    fit.ok = false;
    fit.failure = "degenerate ring (collinear points)";
    return fit;
  }
  fit.p = cold_start_parameters(*circle, prior);
  fit.ok = irls_stage(points, z0, PipeShape::Round, kHuberPasses, prior, opt, &fit);
  if (fit.ok && shape == PipeShape::Oval)
    fit.ok = irls_stage(points, z0, PipeShape::Oval, 0, prior, opt, &fit);
  if (!fit.ok && fit.failure.empty()) fit.failure = "fit diverged";
  return fit;
}

/* The other model, continuing from `from` (Tukey passes only): round drops c_2, s_2; oval starts
 * them at 0 (or where `from` has them). */
CylinderFit continue_as(const PointArrays &points, double z0,
                        const PipeFitOptions &opt, const CylinderFit &from, PipeShape shape,
                        const TiltPrior &prior) {
  CylinderFit fit = from;
  fit.shape = shape;
  fit.passes = 0;
  if (shape == PipeShape::Round) fit.p(kC2) = fit.p(kS2) = 0;
  if (prior.fixed || shape == PipeShape::Oval) hold_tilt(prior, z0, &fit.p);
  fit.ok = irls_stage(points, z0, shape, 0, prior, opt, &fit);
  if (!fit.ok && fit.failure.empty()) fit.failure = "fit diverged";
  return fit;
}

/* Whether the oval model could reach kOvalSignificance after this round fit: the ellipticity
 * the round fit gave to its tilt, R (1 / cos(tilt) - 1) / 2, plus the 2nd harmonic left in its
 * inliers' residuals, against half the amplitude the oval model must show
 * (kOvalSignificance x scale x sqrt(2 / inliers)); or the round fit rejected more than 10 % of
 * the points (deformation it could not follow). Saves the oval fit on round rings. */
bool oval_worth_trying(const PointArrays &points, double z0, const CylinderFit &round) {
  WallGeometry g;
  evaluate(points, round.p, z0, PipeShape::Round, &g);
  double sc = 0, ss = 0;
  int inliers = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    if (round.weight[i] == 0) continue;
    const double c = g.cos_phi[i], s = g.sin_phi[i];
    sc += g.residual[i] * (c * c - s * s);
    ss += g.residual[i] * (2 * c * s);
    ++inliers;
  }
  if (inliers < int(0.9 * double(points.size())) || inliers == 0) return true;
  const double residual_amplitude = 2 * std::hypot(sc, ss) / inliers;
  const double slope2 = round.p(kA) * round.p(kA) + round.p(kB) * round.p(kB);
  const double tilt_amplitude = round.p(kR) * (std::sqrt(1 + slope2) - 1) / 2;
  const double needed = kOvalSignificance * round.scale * std::sqrt(2.0 / inliers);
  return tilt_amplitude + residual_amplitude >= 0.5 * needed;
}

/* 2 sum rho(e_i) / s^2 + tilt prior chi-square (select_model). */
double selection_cost(const PointArrays &points, double z0, const CylinderFit &fit,
                      double scale, const TiltPrior &prior, const PipeFitOptions &opt) {
  WallGeometry g;
  evaluate(points, fit.p, z0, fit.shape, &g);
  const double c = opt.tukey_k * scale;
  const double rejected = c * c / 6;
  double cost = 0;
  for (const double e : g.residual) {
    const double u = e / c;
    const double t = 1 - u * u;
    cost += std::abs(u) < 1 ? rejected * (1 - t * t * t) : rejected;
  }
  cost *= 2 / (scale * scale);
  if (!prior.fixed)
    cost += prior.inv_var * ((fit.p(kA) - prior.a0) * (fit.p(kA) - prior.a0) +
                             (fit.p(kB) - prior.b0) * (fit.p(kB) - prior.b0));
  return cost;
}

double select_model_of(const PointArrays &points, double z0, const CylinderFit &round,
                       const CylinderFit &oval, const PipeFitOptions &opt) {
  const TiltPrior prior = TiltPrior::from_options(opt);
  const double scale = std::min(round.scale, oval.scale);
  const double penalty = 2 * std::log(double(std::max<size_t>(points.size(), 2)));
  return selection_cost(points, z0, round, scale, prior, opt) -
         selection_cost(points, z0, oval, scale, prior, opt) - penalty;
}

std::vector<PointOnWall> estimate_cylinder_of(const PointArrays &points, double z0,
                                              const CylinderFit &cylinder, const PipeFitOptions &opt,
                                              PipeFit *fit, double *oval_amplitude_error_mm);

CylinderFit fit_cylinder_of(const PointArrays &points, double z0, const PipeFitOptions &opt) {
  const TiltPrior prior = TiltPrior::from_options(opt);
  if (opt.shape != PipeShape::Auto) return fit_model(points, z0, opt, opt.shape, prior);
  /* auto: the round model (ellipticity = tilt) against the oval one; the oval stage restarts its
   * tilt from the prior mean (ellipticity = ovality first, pipe_fit.h), so that it does not
   * start on the round fit's tilt. The model the previous ring kept runs first (warm), the other
   * continues from it. */
  const bool oval_first = opt.previous && opt.previous->valid && opt.previous->shape == PipeShape::Oval;
  const CylinderFit first = fit_model(points, z0, opt, oval_first ? PipeShape::Oval : PipeShape::Round, prior);
  if (!first.ok) return first;
  if (!oval_first && !oval_worth_trying(points, z0, first)) return first;
  const CylinderFit second = oval_first
                                 ? continue_as(points, z0, opt, first, PipeShape::Round, prior)
                                 : continue_as(points, z0, opt, first, PipeShape::Oval, prior);
  if (!second.ok) return first;
  const CylinderFit &round = oval_first ? second : first;
  const CylinderFit &oval = oval_first ? first : second;
  const double evidence = select_model_of(points, z0, round, oval, opt);
  /* BIC alone is not enough: the linearised fit misses the tilt-ovality valley, along which an
   * oval fit of a round ring can drift (tilt and ovality growing together, pipe_fit.h), and on a
   * partial ring the 2nd harmonic trades with the radius. The oval model must also cover
   * 300 deg around the axis and its amplitude be kOvalSignificance sigmas from 0. */
  bool oval_supported = evidence > 0;
  if (oval_supported) {
    PipeFit scratch;
    double amplitude_error_mm = 0;
    const std::vector<PointOnWall> wall =
        estimate_cylinder_of(points, z0, oval, opt, &scratch, &amplitude_error_mm);
    const double amplitude_mm = std::hypot(oval.p(kC2), oval.p(kS2));
    oval_supported = angular_coverage_deg(wall) >= kFullRingCoverageDeg &&
                     amplitude_mm >= kOvalSignificance * amplitude_error_mm;
  }
  CylinderFit kept = oval_supported ? oval : round;
  kept.oval_evidence = evidence;
  kept.passes = first.passes + second.passes;
  kept.warm_start = first.warm_start;
  return kept;
}


std::vector<PointOnWall> estimate_cylinder_of(const PointArrays &points, double z0,
                                              const CylinderFit &cylinder, const PipeFitOptions &opt,
                                              PipeFit *fit, double *oval_amplitude_error_mm) {
  const size_t n = points.size();
  const Vec &p = cylinder.p;
  const TiltPrior prior = TiltPrior::from_options(opt);
  const PipeShape shape = cylinder.shape;
  const std::vector<int> active = prior.active_params(shape);
  const int m = int(active.size());

  WallGeometry geo;
  evaluate(points, p, z0, shape, &geo);
  const double scale = robust_scale(geo.residual.data(), geo.size(), opt.min_scale_mm);
  std::vector<PointOnWall> wall(n);
  std::vector<double> weight(n);
  const int inliers = int(pipe_fit_kernels::tukey_weights(geo.residual.data(), n, opt.tukey_k * scale, weight.data()));
  double wsum = 0;
  for (size_t i = 0; i < n; ++i) {
    wall[i] = {geo.residual[i], weight[i], geo.distance[i], geo.cos_phi[i], geo.sin_phi[i]};
    wsum += weight[i];
  }
  const double wsse = pipe_fit_kernels::weighted_sse(weight.data(), geo.residual.data(), n);
  double hh[kParams][kParams] = {}, gg[kParams] = {};
  pipe_fit_kernels::cylinder_normal_equations(geo, weight.data(), n,
                                              1.0 / (1.0 + p(kA) * p(kA) + p(kB) * p(kB)),
                                              shape == PipeShape::Oval, hh, gg);
  Mat h = Mat::Zero();
  for (int r = 0; r < kParams; ++r)
    for (int c = 0; c < kParams; ++c) h(r, c) = c >= r ? hh[r][c] : hh[c][r];
  fit->inliers = inliers;
  const double sigma2 = wsse / std::max(1.0, wsum - m);
  const double prior_w = sigma2 * prior.inv_var;
  h(kA, kA) += prior_w;
  h(kB, kB) += prior_w;
  Eigen::MatrixXd hs(m, m);
  for (int r = 0; r < m; ++r)
    for (int c = 0; c < m; ++c) hs(r, c) = h(active[size_t(r)], active[size_t(c)]);
  const Eigen::MatrixXd cov = sigma2 * hs.ldlt().solve(Eigen::MatrixXd::Identity(m, m));
  auto variance_of = [&](int param) {
    for (int r = 0; r < m; ++r)
      if (active[size_t(r)] == param) return std::max(cov(r, r), 0.0);
    return 0.0;
  };
  auto covariance_of = [&](int pa, int pb) {
    int ra = -1, rb = -1;
    for (int r = 0; r < m; ++r) {
      if (active[size_t(r)] == pa) ra = r;
      if (active[size_t(r)] == pb) rb = r;
    }
    return ra >= 0 && rb >= 0 ? cov(ra, rb) : 0.0;
  };

  fit->radius_mm = p(kR);
  fit->radius_error_mm = std::sqrt(variance_of(kR));
  fit->center_x_mm = p(kCx);
  fit->center_y_mm = p(kCy);
  fit->axis_x_mm = p(kCx) - p(kA) * z0;
  fit->axis_y_mm = p(kCy) - p(kB) * z0;
  {
    const Eigen::Vector3d w = Eigen::Vector3d(p(kA), p(kB), 1.0).normalized();
    /* w = R_y(ty) R_x(tx) e_z = (sin ty cos tx, -sin tx, cos ty cos tx) */
    fit->tilt_x_deg = -std::asin(std::clamp(w.y(), -1.0, 1.0)) / kDeg;
    fit->tilt_y_deg = std::atan2(w.x(), w.z()) / kDeg;
  }
  const double slope = std::hypot(p(kA), p(kB));
  fit->tilt_deg = std::atan(slope) / kDeg;
  {
    double var;
    if (slope > 1e-9) {
      const double ux = p(kA) / slope, uy = p(kB) / slope;
      var = ux * ux * variance_of(kA) + uy * uy * variance_of(kB) +
            2 * ux * uy * covariance_of(kA, kB);
    } else {
      var = 0.5 * (variance_of(kA) + variance_of(kB));
    }
    fit->tilt_error_deg = std::atan(std::sqrt(std::max(var, 0.0))) / (1 + slope * slope) / kDeg;
  }
  fit->oval_cos_mm = shape == PipeShape::Oval ? p(kC2) : 0.0;
  fit->oval_sin_mm = shape == PipeShape::Oval ? p(kS2) : 0.0;
  fit->sigma_mm = scale;
  if (oval_amplitude_error_mm)
    *oval_amplitude_error_mm =
        shape == PipeShape::Oval
            ? amplitude_error(p(kC2), p(kS2), variance_of(kC2), variance_of(kS2), covariance_of(kC2, kS2))
            : 0.0;
  return wall;
}

}  // namespace

namespace pipe_fit_stages {

double select_model(const std::vector<Eigen::Vector3d> &points, double z0, const CylinderFit &round,
                    const CylinderFit &oval, const PipeFitOptions &opt) {
  return select_model_of(PointArrays(points), z0, round, oval, opt);
}

CylinderFit fit_cylinder(const std::vector<Eigen::Vector3d> &points, double z0,
                         const PipeFitOptions &opt) {
  return fit_cylinder_of(PointArrays(points), z0, opt);
}

std::vector<PointOnWall> estimate_cylinder(const std::vector<Eigen::Vector3d> &points, double z0,
                                           const CylinderFit &cylinder, const PipeFitOptions &opt,
                                           PipeFit *fit, double *oval_amplitude_error_mm) {
  return estimate_cylinder_of(PointArrays(points), z0, cylinder, opt, fit, oval_amplitude_error_mm);
}

double PointOnWall::phi() const { return std::atan2(sin_phi, cos_phi); }

WallDiameters wall_diameters(const std::vector<PointOnWall> &points, double radius_mm) {
  /* D(phi) = rho(phi) + rho(phi + pi) only sees the even harmonics; odd ones (residual offset,
   * trefoil) are fitted so that they do not leak into the even ones on partial rings. */
  std::vector<double> cos_phi, sin_phi, rho;
  cos_phi.reserve(points.size());
  sin_phi.reserve(points.size());
  rho.reserve(points.size());
  for (const PointOnWall &p : points) {
    if (p.weight == 0) continue;
    cos_phi.push_back(p.cos_phi);
    sin_phi.push_back(p.sin_phi);
    rho.push_back(p.distance);
  }
  const int covered = angular_coverage_of(cos_phi.data(), sin_phi.data(), cos_phi.size());
  const double *series[1] = {rho.data()};
  Harmonics wall;
  fit_harmonics_cs(cos_phi.data(), sin_phi.data(), series, 1, rho.size(), covered >= 300 ? 4 : 2, &wall);
  if (!wall.valid && wall.order > 2)
    fit_harmonics_cs(cos_phi.data(), sin_phi.data(), series, 1, rho.size(), 2, &wall);
  double dmax = -HUGE_VAL, dmin = HUGE_VAL, amax = 0;
  double amplitude_error_mm = 0;
  if (wall.valid)
    amplitude_error_mm = amplitude_error(wall.c[1], wall.s[1], wall.var_c2, wall.var_s2, wall.cov_c2s2);
  if (wall.valid) {
    /* D(a) = rho(a) + rho(a + 180 deg) = 2 (a_0 + c_2 cos 2a + s_2 sin 2a + c_4 cos 4a + s_4 sin 4a):
     * the odd harmonics cancel; cos 2a, sin 2a step by rotation (no trigonometric call per step) */
    const double c2 = wall.c[1], s2 = wall.s[1];
    const double c4 = wall.order >= 4 ? wall.c[3] : 0.0, s4 = wall.order >= 4 ? wall.s[3] : 0.0;
    const double step_c = std::cos(2 * M_PI / 360), step_s = std::sin(2 * M_PI / 360);
    double cos2 = 1, sin2 = 0;
    for (int k = 0; k < 360; ++k) { /* 0.5 deg steps over half a turn */
      const double a = k * M_PI / 360;
      const double cos4 = cos2 * cos2 - sin2 * sin2, sin4 = 2 * sin2 * cos2;
      const double d = 2 * (wall.mean + c2 * cos2 + s2 * sin2 + c4 * cos4 + s4 * sin4);
      const double next = cos2 * step_c - sin2 * step_s;
      sin2 = sin2 * step_c + cos2 * step_s;
      cos2 = next;
      if (d > dmax) {
        dmax = d;
        amax = a;
      }
      dmin = std::min(dmin, d);
    }
  } else {
    dmax = dmin = 2 * radius_mm;
  }
  return {dmax, dmin, amax / kDeg, amplitude_error_mm, covered};
}

SampleTrig SampleTrig::of(const std::vector<double> &angle_deg) {
  SampleTrig t;
  const size_t n = angle_deg.size();
  t.angle_deg = angle_deg;
  t.cos.resize(n);
  t.sin.resize(n);
  if (n == 0) return t;
  /* a uniform grid (polarmap's): rotate by the step from libm values every 32 samples (the
   * recurrence's rounding stays below 1e-14); a sample off the grid: libm for it */
  const double first = angle_deg[0], step = n > 1 ? angle_deg[1] - angle_deg[0] : 0.0;
  const double step_c = std::cos(step * kDeg), step_s = std::sin(step * kDeg);
  for (size_t i = 0; i < n; ++i) {
    const double on_grid = first + double(i) * step;
    if (i % 32 == 0 || !(std::abs(angle_deg[i] - on_grid) <= 1e-9 * std::max(1.0, std::abs(on_grid))) ||
        !(std::abs(angle_deg[i - 1] - (on_grid - step)) <= 1e-9 * std::max(1.0, std::abs(on_grid)))) {
      t.cos[i] = std::cos(angle_deg[i] * kDeg);
      t.sin[i] = std::sin(angle_deg[i] * kDeg);
    } else {
      t.cos[i] = t.cos[i - 1] * step_c - t.sin[i - 1] * step_s;
      t.sin[i] = t.sin[i - 1] * step_c + t.cos[i - 1] * step_s;
    }
  }
  return t;
}

RingRegression ring_regression(const std::vector<const RingPoint *> &points,
                               const std::vector<double> &weight, const SampleTrig *trig) {
  const size_t n = points.size();
  pipe_fit_kernels::Buffer cos_t(n), sin_t(n), radius_mm_b(n), radius_px_b(n), theta_b(n);
  size_t used = 0;
  bool px_known = true; /* one design for both series when every radius is known (conetriangulate) */
  for (size_t i = 0; i < n; ++i) {
    const RingPoint &rp = *points[i];
    if (rp.index < 0 || weight[i] == 0) continue;
    theta_b[used] = rp.polar_angle_deg * kDeg;
    const size_t k = size_t(rp.index);
    if (trig && k < trig->angle_deg.size() && trig->angle_deg[k] == rp.polar_angle_deg) {
      cos_t[used] = trig->cos[k];
      sin_t[used] = trig->sin[k];
    } else {
      cos_t[used] = std::cos(theta_b[used]);
      sin_t[used] = std::sin(theta_b[used]);
    }
    const double x = rp.position.x(), y = rp.position.y();
    radius_mm_b[used] = std::sqrt(x * x + y * y); /* R_c, eq. 8 */
    radius_px_b[used] = rp.image_radius_px;
    px_known = px_known && std::isfinite(rp.image_radius_px);
    ++used;
  }
  RingRegression out;
  if (px_known) {
    Harmonics both[2];
    const double *series[2] = {radius_mm_b.data(), radius_px_b.data()};
    fit_harmonics_cs(cos_t.data(), sin_t.data(), series, 2, used, 4, both);
    out.radius_mm = to_regression(both[0]);
    out.radius_px = to_regression(both[1]);
  } else {
    const std::vector<double> theta(theta_b.begin(), theta_b.begin() + long(used));
    const std::vector<double> radius_mm(radius_mm_b.begin(), radius_mm_b.begin() + long(used)),
        radius_px(radius_px_b.begin(), radius_px_b.begin() + long(used));
    out.radius_mm = fit_trigonometric(theta, radius_mm);
    out.radius_px = fit_trigonometric(theta, radius_px);
  }
  return out;
}

namespace {

/* The median of a, b, c, d, e (finite) by exchanges (min / max, no branches). */
inline float median_of_5(float a, float b, float c, float d, float e) {
  /* the median of five is the median of (c, max(min(a, b), min(d, e)), min(max(a, b), max(d, e))) */
  const float lo = std::max(std::min(a, b), std::min(d, e));
  const float hi = std::min(std::max(a, b), std::max(d, e));
  return std::max(std::min(c, std::max(lo, hi)), std::min(lo, hi));
}

/* The window's median when some of its samples are missing (insertion sort of <= 5 values;
 * std::sort here trips GCC 12's -Warray-bounds under ASan). */
bool median_of_window(const float *window, int count, double *med) {
  if (count < 3) return false;
  double v[5];
  for (int a = 0; a < count; ++a) v[a] = window[a];
  for (int a = 1; a < count; ++a)
    for (int b = a; b > 0 && v[b - 1] > v[b]; --b) std::swap(v[b - 1], v[b]);
  *med = count % 2 ? v[count / 2] : 0.5 * (v[count / 2 - 1] + v[count / 2]);
  return true;
}

}  // namespace

DeepestPoint deepest_point(const std::vector<float> &deviation, bool full_circle) {
  const int samples = int(deviation.size());
  double deepest = HUGE_VAL;
  int at = -1;
  /* the samples with two more at each end (wrapped on a full circle, NaN otherwise) */
  std::vector<float> padded(size_t(samples) + 4, std::numeric_limits<float>::quiet_NaN());
  std::copy(deviation.begin(), deviation.end(), padded.begin() + 2);
  if (full_circle && samples >= 5) {
    padded[0] = deviation[size_t(samples - 2)];
    padded[1] = deviation[size_t(samples - 1)];
    padded[size_t(samples) + 2] = deviation[0];
    padded[size_t(samples) + 3] = deviation[1];
  }
  /* every window's median by exchanges (a loop that vectorises); a window with a missing
   * sample (NaN anywhere in it: its sum is not finite) is sorted on its own */
  std::vector<float, pipe_fit_kernels::UninitialisedAllocator<float>> med5(size_t(samples) + 1);
  for (int i = 0; i < samples; ++i) {
    const float *w = &padded[size_t(i)];
    med5[size_t(i)] = median_of_5(w[0], w[1], w[2], w[3], w[4]);
  }
  for (int i = 0; i < samples; ++i) {
    const float *w = &padded[size_t(i)];
    if (!std::isfinite(w[2])) continue;
    double med;
    if (std::isfinite(w[0] + w[1] + w[2] + w[3] + w[4])) {
      med = med5[size_t(i)];
    } else {
      float window[5];
      int count = 0;
      for (int k = -2; k <= 2; ++k) {
        int j = i + k;
        if (full_circle) j = ((j % samples) + samples) % samples;
        if (j < 0 || j >= samples) continue;
        const float v = deviation[size_t(j)];
        if (std::isfinite(v)) window[count++] = v;
      }
      if (!median_of_window(window, count, &med)) continue;
    }
    if (med < deepest) {
      deepest = med;
      at = i;
    }
  }
  DeepestPoint d;
  if (at >= 0) d = {at, deepest};
  return d;
}

std::vector<AngularSector> outlier_sectors(const std::vector<uint8_t> &outlier,
                                           const std::vector<uint8_t> &has_point,
                                           const std::vector<double> &sample_angle_deg,
                                           bool full_circle, int min_samples) {
  const int samples = int(outlier.size());
  std::vector<uint8_t> mask(static_cast<size_t>(samples));
  for (int i = 0; i < samples; ++i) /* outlier or no point (both 0/1) */
    mask[size_t(i)] = uint8_t(int(outlier[size_t(i)] != 0) | int(has_point[size_t(i)] == 0));
  std::vector<AngularSector> sectors;
  for (auto run : find_runs(mask, full_circle)) {
    /* trim samples without a point at both ends; count rejected ones */
    const int len = run_length(run, samples);
    int first = 0, last = len - 1, rejected = 0;
    auto at = [&](int k) { return (run.first + k) % samples; };
    while (first <= last && !outlier[size_t(at(first))]) ++first;
    while (last >= first && !outlier[size_t(at(last))]) --last;
    for (int k = first; k <= last; ++k) rejected += outlier[size_t(at(k))];
    if (rejected < min_samples) continue;
    sectors.push_back({wrap_deg(sample_angle_deg[size_t(at(first))]),
                       wrap_deg(sample_angle_deg[size_t(at(last))]), rejected});
  }
  return sectors;
}

}  // namespace pipe_fit_stages

/* ---- fit_pipe: the stages in order ---------------------------------------------------------- */

PipeFit fit_pipe(const std::vector<RingPoint> &points, int samples,
                 const std::vector<double> &sample_angle_deg, bool full_circle,
                 const PipeFitOptions &opt) {
  PipeFit fit;
  fit.shape = opt.shape == PipeShape::Oval ? PipeShape::Oval : PipeShape::Round;
  fit.samples = samples;
  fit.deviation_mm.assign(size_t(samples), std::numeric_limits<float>::quiet_NaN());
  fit.outlier.assign(size_t(samples), 0);

  std::vector<const RingPoint *> pts;
  pts.reserve(points.size());
  std::vector<uint8_t> has_point(size_t(samples), 0);
  for (const RingPoint &p : points) {
    if (!(std::isfinite(p.position.x()) && std::isfinite(p.position.y()) && std::isfinite(p.position.z())))
      continue;
    pts.push_back(&p);
    if (p.index >= 0 && p.index < samples) has_point[size_t(p.index)] = 1;
  }
  fit.points = int(pts.size());
  fit.gap_sectors = gap_sectors(has_point, sample_angle_deg, full_circle, opt.min_sector_samples);

  if (fit.points < std::max(opt.min_points, 8)) {
    fit.reason = "too few points (" + std::to_string(fit.points) + ", need " +
                 std::to_string(std::max(opt.min_points, 8)) + ")";
    return fit;
  }
  const size_t n = pts.size();
  const PointArrays arrays(pts);
  const double z0 = pipe_fit_kernels::median_of(arrays.z.data(), arrays.size());
  fit.ring_depth_mm = z0;

  const CylinderFit cylinder = fit_cylinder_of(arrays, z0, opt);
  fit.iterations = cylinder.passes;
  fit.warm_start = cylinder.warm_start;
  fit.shape = cylinder.shape;
  fit.oval_evidence = cylinder.oval_evidence;
  if (!cylinder.ok) {
    fit.reason = cylinder.failure;
    return fit;
  }
  double oval_amplitude_error_mm = 0;
  const std::vector<PointOnWall> wall =
      estimate_cylinder_of(arrays, z0, cylinder, opt, &fit, &oval_amplitude_error_mm);

  /* per-sample deviation and rejection (current ring) */
  double sse_ring = 0;
  int n_ring = 0;
  std::vector<double> weight(n);
  std::vector<int> point_of_sample(size_t(samples), -1);
  for (size_t i = 0; i < n; ++i) {
    weight[i] = wall[i].weight;
    const int idx = pts[i]->index;
    if (idx < 0 || idx >= samples) continue;
    point_of_sample[size_t(idx)] = int(i);
    fit.deviation_mm[size_t(idx)] = float(wall[i].residual);
    fit.outlier[size_t(idx)] = wall[i].weight == 0 ? 1 : 0;
    if (wall[i].weight > 0) {
      sse_ring += wall[i].residual * wall[i].residual;
      ++n_ring;
    }
  }
  fit.rms_mm = n_ring > 0 ? std::sqrt(sse_ring / n_ring) : 0.0;

  const WallDiameters d = wall_diameters(wall, fit.radius_mm);
  fit.diameter_max_mm = d.max_mm;
  fit.diameter_min_mm = d.min_mm;
  fit.ovality_angle_deg = d.max_angle_deg;
  fit.nominal_diameter_mm = opt.nominal_diameter_mm > 0 ? opt.nominal_diameter_mm : 2 * fit.radius_mm;
  fit.ovality = (d.max_mm - d.min_mm) / fit.nominal_diameter_mm;
  /* Dmax - Dmin = 4 x the 2nd-harmonic amplitude: its uncertainty from the profile around the
   * axis, and for the oval model from the cylinder fit too (there c_2, s_2 correlate with the
   * tilt, pipe_fit.h) */
  fit.ovality_error =
      4 * std::max(d.amplitude_error_mm, oval_amplitude_error_mm) / fit.nominal_diameter_mm;
  fit.ovality_valid = d.covered_deg >= kFullRingCoverageDeg && fit.ovality_error <= kMaxOvalityError;

  /* the grid is the same ring after ring: its trigonometry once per thread and grid */
  static thread_local SampleTrig trig;
  if (trig.angle_deg != sample_angle_deg) trig = SampleTrig::of(sample_angle_deg);
  const RingRegression regression = ring_regression(pts, weight, &trig);
  fit.fourier_mm = regression.radius_mm;
  fit.fourier_px = regression.radius_px;

  const DeepestPoint deepest = deepest_point(fit.deviation_mm, full_circle);
  if (deepest.index >= 0) {
    fit.deepest_deviation_mm = deepest.deviation_mm;
    fit.deepest_index = deepest.index;
    const int i = point_of_sample[size_t(deepest.index)];
    if (i >= 0) fit.deepest_angle_deg = wrap_deg(wall[size_t(i)].phi() / kDeg);
  }

  fit.outlier_sectors =
      outlier_sectors(fit.outlier, has_point, sample_angle_deg, full_circle, opt.min_sector_samples);
  /* Points that do not fit a pipe (light that is not the ring: the centre spot, reflections, a
   * band that holds no ring) are a frame the chain cannot measure: invalid, never a diameter.
   * A pipe's ring keeps most of its points on the wall model (dents and deposits are sectors) and
   * lies on it within a small fraction of the radius. */
  if (2 * fit.inliers < fit.points || fit.rms_mm > 0.05 * fit.radius_mm) {
    fit.reason = "the points do not fit a pipe: " + std::to_string(fit.inliers) + " of " +
                 std::to_string(fit.points) + " on the wall model, RMS " + std::to_string(fit.rms_mm) +
                 " mm for a radius of " + std::to_string(fit.radius_mm) + " mm";
    return fit;
  }
  fit.valid = true;
  return fit;
}

}  // namespace laser3d
