// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "pipe_fit.h"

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
constexpr int kMaxInner = 1;         /* LM steps per reweighting pass: the passes continue anyway */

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

/* The normal equations of the harmonic fit with P = 1 + 2 x order unknowns fixed at compile
 * time (the loops unroll); returns the samples used. A'A is not accumulated product by product
 * (P (P + 1) / 2 = 45 multiply-adds a sample at order 4): every product of two basis terms is a
 * harmonic of order up to 2 x order (cos j cos k = (cos(j-k) + cos(j+k)) / 2, sin j sin k =
 * (cos(j-k) - cos(j+k)) / 2, cos j sin k = (sin(k+j) + sin(k-j)) / 2), so the sums of cos m t
 * and sin m t for m = 0..2 x order (16 additions, the terms by angle addition from one
 * sin/cos) give all of A'A, assembled once after the loop. */
template <int P, size_t KSeries>
int accumulate_harmonics(const std::vector<double> &theta, const std::vector<const std::vector<double> *> &series,
                         const std::vector<uint8_t> &use, double (&ata)[9][9], double (&atb)[2][9],
                         double (&btb)[2]) {
  constexpr int kOrder = (P - 1) / 2;
  constexpr int kTwice = 2 * kOrder;
  constexpr size_t k_series = KSeries;
  const double *value[KSeries];
  for (size_t k = 0; k < KSeries; ++k) value[k] = series[k]->data();
  double row[P];
  double sum_cos[kTwice + 1] = {}, sum_sin[kTwice + 1] = {}; /* sum of cos m t, sin m t */
  int n = 0;
  for (size_t i = 0; i < theta.size(); ++i) {
    if (!(use.empty() || use[i]) || !std::isfinite(theta[i])) continue;
    bool finite = true;
    for (size_t k = 0; k < k_series; ++k) finite = finite && std::isfinite(value[k][i]);
    if (!finite) continue;
    const double c1 = std::cos(theta[i]), s1 = std::sin(theta[i]);
    double cm[kTwice + 1], sm[kTwice + 1];
    cm[0] = 1.0;
    sm[0] = 0.0;
    for (int m = 1; m <= kTwice; ++m) { /* cos(mt), sin(mt) by angle addition */
      cm[m] = cm[m - 1] * c1 - sm[m - 1] * s1;
      sm[m] = sm[m - 1] * c1 + cm[m - 1] * s1;
    }
    for (int m = 1; m <= kTwice; ++m) {
      sum_cos[m] += cm[m];
      sum_sin[m] += sm[m];
    }
    row[0] = 1.0;
    for (int k = 1; k <= kOrder; ++k) {
      row[2 * k - 1] = cm[k];
      row[2 * k] = sm[k];
    }
    for (size_t k = 0; k < k_series; ++k) {
      const double v = value[k][i];
      for (int r = 0; r < P; ++r) atb[k][r] += row[r] * v;
      btb[k] += v * v;
    }
    ++n;
  }
  sum_cos[0] = double(n);
  /* the basis term of row r: cos (kind 0) or sin (kind 1) of order (r + 1) / 2 (row 0: cos 0) */
  auto signed_sin = [&](int m) { return m >= 0 ? sum_sin[m] : -sum_sin[-m]; };
  for (int r = 0; r < P; ++r) {
    const int j = (r + 1) / 2;
    const bool j_sin = r > 0 && r % 2 == 0;
    for (int c = r; c < P; ++c) {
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
      ata[r][c] += v;
    }
  }
  return n;
}

/* Least squares harmonics of order `order` for one or two value series over the same angles
 * (002's regression of R_c in mm and of r_c in px share the design). Normal equations in
 * fixed-size storage (at most 9 unknowns): the basis is orthogonal over a full ring and well
 * conditioned over the arcs a ring leaves, so squaring the condition number costs nothing
 * measurable, and it is ~30x cheaper than a QR of the n x 9 matrix. A sample is used when its
 * `use` entry is set (all when empty) and all its values are finite. */
void fit_harmonics_series(const std::vector<double> &theta, const std::vector<const std::vector<double> *> &series,
                          const std::vector<uint8_t> &use, int order, Harmonics *out) {
  constexpr int kMax = 9;
  const int p = 1 + 2 * order;
  const size_t k_series = series.size();
  if (k_series < 1 || k_series > 2) return; /* one or two series (the storage below) */
  double ata[kMax][kMax] = {}, atb[2][kMax] = {}, btb[2] = {};
  int n = 0;
  /* order and series count fixed at compile time (the loops unroll) */
  auto accumulate = [&](auto order_tag) {
    constexpr int kP = 1 + 2 * decltype(order_tag)::value;
    return k_series == 1 ? accumulate_harmonics<kP, 1>(theta, series, use, ata, atb, btb)
                         : accumulate_harmonics<kP, 2>(theta, series, use, ata, atb, btb);
  };
  switch (order) {
    case 1: n = accumulate(std::integral_constant<int, 1>()); break;
    case 2: n = accumulate(std::integral_constant<int, 2>()); break;
    case 3: n = accumulate(std::integral_constant<int, 3>()); break;
    default: n = accumulate(std::integral_constant<int, 4>()); break;
  }
  for (size_t k = 0; k < k_series; ++k) {
    out[k] = Harmonics();
    out[k].order = order;
    out[k].n = n;
  }
  if (n < p + 3) return;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMax, kMax> m(p, p);
  for (int r = 0; r < p; ++r)
    for (int c = 0; c < p; ++c) m(r, c) = c >= r ? ata[r][c] : ata[c][r];
  /* A short arc makes high harmonics collinear: refuse rather than return wild terms
   * (relative pivot below 1e-12, i.e. a singular value ratio below 1e-6). */
  const Eigen::LDLT<decltype(m)> ldlt(m);
  const auto d = ldlt.vectorD();
  if (!(d.minCoeff() > 1e-12 * d.maxCoeff())) return;
  for (size_t k = 0; k < k_series; ++k) {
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
      Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMax, 1> e(p);
      e.setZero();
      e(3) = 1;
      const auto col3 = ldlt.solve(e).eval();
      e.setZero();
      e(4) = 1;
      const auto col4 = ldlt.solve(e).eval();
      h.var_c2 = s2 * col3(3);
      h.var_s2 = s2 * col4(4);
      h.cov_c2s2 = s2 * col3(4);
    }
    h.valid = true;
  }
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

/* Geometry of one point against the current cylinder parameters. The empty constructor keeps
 * std::vector<PointGeometry>(n) from zeroing buffers that evaluate() overwrites whole (a
 * memset of 104 bytes a point, twice a ring). */
struct PointGeometry {
  PointGeometry() {}  // NOLINT(modernize-use-equals-default): = default would value-initialise
  double residual;         /* distance from the axis minus wall radius */
  double distance;         /* distance from the axis */
  double phi;              /* angle around the axis, rad (with_angle only) */
  double cos2, sin2;       /* cos 2phi, sin 2phi */
  Eigen::Matrix<double, kParams, 1> jacobian;
};

class CylinderModel {
 public:
  CylinderModel(double z0, PipeShape shape) : z0_(z0), shape_(shape) {}

  void set(const Vec &p) {
    p_ = p;
    const Eigen::Vector3d u(p(kA), p(kB), 1.0);
    n2_ = u.squaredNorm();
    w_ = u / std::sqrt(n2_);
    /* basis around the axis: e1 = camera x projected, e2 = w x e1 (~ camera y) */
    e1_ = (Eigen::Vector3d::UnitX() - w_.x() * w_).normalized();
    e2_ = w_.cross(e1_);
    c_ = Eigen::Vector3d(p(kCx), p(kCy), z0_);
  }

  /* with_angle: compute phi, with_2phi: cos 2phi and sin 2phi, even where the round model does
   * not need them (its hot loops skip them; they are 0 then) */
  PointGeometry evaluate(const Eigen::Vector3d &point, bool with_jacobian, bool with_angle = false,
                         bool with_2phi = false) const {
    PointGeometry g;
    const Eigen::Vector3d q = point - c_;
    const Eigen::Vector3d u(p_(kA), p_(kB), 1.0);
    const double qu = q.dot(u);
    const Eigen::Vector3d qp = q - (qu / n2_) * u;
    const double d = qp.norm();
    g.distance = d;
    /* cos 2phi, sin 2phi from the components around the axis: no trigonometric call in the
     * hot loop (atan2 only where the angle itself is wanted) */
    g.cos2 = g.sin2 = g.phi = 0.0;
    if (shape_ == PipeShape::Oval || with_angle || with_2phi) {
      const double u1 = qp.dot(e1_), u2 = qp.dot(e2_);
      const double inv_d2 = d > 1e-12 ? 1.0 / (d * d) : 0.0;
      g.cos2 = (u1 * u1 - u2 * u2) * inv_d2;
      g.sin2 = 2 * u1 * u2 * inv_d2;
      if (with_angle) g.phi = std::atan2(u2, u1);
    }
    g.residual = d - p_(kR);
    if (shape_ == PipeShape::Oval) g.residual -= p_(kC2) * g.cos2 + p_(kS2) * g.sin2;
    if (with_jacobian) {
      const double inv_d = d > 1e-12 ? 1.0 / d : 0.0;
      g.jacobian.setZero();
      g.jacobian(kCx) = -qp.x() * inv_d;
      g.jacobian(kCy) = -qp.y() * inv_d;
      g.jacobian(kA) = -qu * qp.x() * inv_d / n2_;
      g.jacobian(kB) = -qu * qp.y() * inv_d / n2_;
      g.jacobian(kR) = -1.0;
      if (shape_ == PipeShape::Oval) {
        g.jacobian(kC2) = -g.cos2;
        g.jacobian(kS2) = -g.sin2;
      }
    }
    return g;
  }

  const Eigen::Vector3d &direction() const { return w_; }

 private:
  double z0_;
  PipeShape shape_;
  Vec p_ = Vec::Zero();
  double n2_ = 1;
  Eigen::Vector3d w_ = Eigen::Vector3d::UnitZ(), e1_ = Eigen::Vector3d::UnitX(),
                  e2_ = Eigen::Vector3d::UnitY(), c_ = Eigen::Vector3d::Zero();
};

double tukey_weight(double r, double c) {
  const double u = r / c;
  if (std::abs(u) >= 1) return 0.0;
  const double t = 1 - u * u;
  return t * t;
}

double huber_weight(double r, double c) {
  const double a = std::abs(r);
  return a <= c ? 1.0 : c / a;
}

/* Degrees around the axis covered by inliers (5 deg bins). */
int angular_coverage_deg(const std::vector<PointOnWall> &points) {
  std::array<uint8_t, 72> bins{};
  for (const PointOnWall &p : points)
    if (p.weight > 0) bins[size_t(std::clamp(int((p.phi + M_PI) / (2 * M_PI) * 72), 0, 71))] = 1;
  return std::accumulate(bins.begin(), bins.end(), 0) * 5;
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
  /* start scanning right after an unset sample so wrapped runs come out whole */
  int start = 0;
  if (wrap) {
    while (mask[size_t(start)]) ++start;
  }
  int i = 0;
  while (i < n) {
    const int k = (start + i) % n;
    if (!mask[size_t(k)]) {
      ++i;
      continue;
    }
    int len = 0;
    while (i + len < n && mask[size_t((start + i + len) % n)]) ++len;
    const int first = k, last = (start + i + len - 1) % n;
    if (wrap || first <= last) runs.emplace_back(first, last);
    i += len;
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
  for (int i = 0; i < samples; ++i) missing[size_t(i)] = has_point[size_t(i)] ? 0 : 1;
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

double robust_scale(const std::vector<double> &residual, double min_scale) {
  const double med = median(residual);
  std::vector<double> absdev(residual.size());
  for (size_t i = 0; i < residual.size(); ++i) absdev[i] = std::abs(residual[i] - med);
  return std::max(kMadToSigma * median(absdev), min_scale);
}

}  // namespace pipe_fit_stages

namespace {

/* The weighted least-squares problem of one reweighting pass: the cylinder's residuals with
 * fixed weights, plus the tilt prior scaled by the robust scale. */
class WeightedCylinder {
 public:
  WeightedCylinder(const std::vector<Eigen::Vector3d> &points, double z0, PipeShape shape,
                   const TiltPrior &prior, const std::vector<double> &weight, double scale)
      : points_(points), model_(z0, shape), active_(prior.active_params(shape)), prior_(prior),
        weight_(weight), scale_(scale) {}

  int unknowns() const { return int(active_.size()); }

  double cost(const Vec &q) {
    model_.set(q);
    double c = 0;
    for (size_t i = 0; i < points_.size(); ++i) {
      if (weight_[i] == 0) continue;
      const double e = model_.evaluate(points_[i], false).residual;
      c += weight_[i] * e * e;
    }
    return c + prior_cost(q);
  }

  /* Gauss-Newton normal equations over the active parameters at q: hs d = -gs. */
  /* The prior's part of the cost at q. */
  double prior_cost(const Vec &q) const {
    return scale_ * scale_ * prior_.inv_var *
           ((q(kA) - prior_.a0) * (q(kA) - prior_.a0) + (q(kB) - prior_.b0) * (q(kB) - prior_.b0));
  }

  /* at_q: the points' geometry at q when the caller has it (the reweighting pass evaluated it),
   * so the hot loop does not evaluate the model twice. */
  void normal_equations(const Vec &q, Eigen::MatrixXd *hs, Eigen::VectorXd *gs,
                        const std::vector<PointGeometry> *at_q = nullptr) {
    const int m = unknowns();
    model_.set(q);
    /* in plain arrays (hot loop), the triangle unrolled for the 3, 5 or 7 unknowns */
    double hh[kParams][kParams] = {}, gg[kParams] = {};
    switch (m) {
      case 3: accumulate<3>(at_q, hh, gg); break;
      case 5: accumulate<5>(at_q, hh, gg); break;
      default: accumulate<kParams>(at_q, hh, gg); break;
    }
    hs->resize(m, m);
    gs->resize(m);
    for (int r = 0; r < m; ++r) {
      (*gs)(r) = gg[r];
      for (int c = 0; c < m; ++c) (*hs)(r, c) = c >= r ? hh[r][c] : hh[c][r];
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

  /* The weighted sums J'WJ (upper triangle) and J'We over the M = unknowns() active
   * parameters; at_q as for normal_equations. */
  template <int M>
  void accumulate(const std::vector<PointGeometry> *at_q, double (&hh)[kParams][kParams],
                  double (&gg)[kParams]) {
    int index[M];
    for (int r = 0; r < M; ++r) index[r] = active_[size_t(r)];
    double jac[M];
    for (size_t i = 0; i < points_.size(); ++i) {
      if (weight_[i] == 0) continue;
      PointGeometry evaluated;
      const PointGeometry &geo = at_q ? (*at_q)[i] : (evaluated = model_.evaluate(points_[i], true));
      for (int r = 0; r < M; ++r) jac[r] = geo.jacobian.coeff(index[r]);
      const double we = weight_[i] * geo.residual;
      for (int r = 0; r < M; ++r) {
        gg[r] += we * jac[r];
        const double wj = weight_[i] * jac[r];
        for (int c = r; c < M; ++c) hh[r][c] += wj * jac[c];
      }
    }
  }

  /* Levenberg-Marquardt from p: at most kMaxInner accepted steps (fewer once a step gains
   * less than a millionth of the cost). Returns the sum of the accepted steps; p and *cost hold
   * the result. */
  Vec minimise(Vec *p, double *cost, const std::vector<PointGeometry> *at_p = nullptr) {
    const int m = unknowns();
    double lambda = 1e-4;
    if (at_p) {
      double c = prior_cost(*p);
      for (size_t i = 0; i < points_.size(); ++i) c += weight_[i] * (*at_p)[i].residual * (*at_p)[i].residual;
      *cost = c;
    } else {
      *cost = this->cost(*p);
    }
    Vec step_total = Vec::Zero();
    for (int inner = 0; inner < kMaxInner; ++inner) {
      Eigen::MatrixXd hs;
      Eigen::VectorXd gs;
      normal_equations(*p, &hs, &gs, inner == 0 ? at_p : nullptr);
      bool accepted = false;
      for (int tries = 0; tries < 10 && !accepted; ++tries) {
        Eigen::MatrixXd damped = hs;
        for (int r = 0; r < m; ++r) damped(r, r) += lambda * std::max(hs(r, r), 1e-12);
        const Eigen::VectorXd d = damped.ldlt().solve(-gs);
        Vec trial = *p;
        for (int r = 0; r < m; ++r) trial(active_[size_t(r)]) += d(r);
        const double trial_cost = d.allFinite() ? this->cost(trial) : HUGE_VAL;
        if (trial_cost <= *cost) {
          /* Gauss-Newton converges in a few steps here; once a step gains less than a
           * millionth of the cost the weights, not the parameters, limit the fit */
          const bool settled =
              d.norm() < 1e-9 * std::max(1.0, (*p)(kR)) || *cost - trial_cost <= 1e-6 * *cost;
          step_total += trial - *p;
          *p = trial;
          *cost = trial_cost;
          lambda = std::max(lambda / 10, 1e-9);
          accepted = true;
          if (settled) inner = kMaxInner;
        } else {
          lambda *= 10;
        }
      }
      if (!accepted) break;
    }
    return step_total;
  }

 private:
  const std::vector<Eigen::Vector3d> &points_;
  CylinderModel model_;
  std::vector<int> active_;
  TiltPrior prior_;
  const std::vector<double> &weight_;
  double scale_;
};

/* One IRLS stage from fit->p: reweight (Huber for the first `huber_passes`, then Tukey) and
 * minimise the weighted problem, until the inlier set and the parameters settle. Updates
 * p, residual, weight, scale and passes of *fit; false (with fit->failure when the support was
 * lost) when the stage failed. */
bool irls_stage(const std::vector<Eigen::Vector3d> &points, double z0, PipeShape shape,
                int huber_passes, const TiltPrior &prior, const PipeFitOptions &opt,
                CylinderFit *fit) {
  const size_t n = points.size();
  CylinderModel model(z0, shape);
  const int m = int(prior.active_params(shape).size());
  std::vector<PointGeometry> geometry(n);
  double previous_cost = HUGE_VAL;
  for (int pass = 0; pass < kMaxPasses; ++pass) {
    model.set(fit->p);
    for (size_t i = 0; i < n; ++i) {
      geometry[i] = model.evaluate(points[i], true);
      fit->residual[i] = geometry[i].residual;
    }
    fit->scale = robust_scale(fit->residual, opt.min_scale_mm);
    const bool huber = pass < huber_passes;
    int used = 0;
    for (size_t i = 0; i < n; ++i) {
      fit->weight[i] = huber ? huber_weight(fit->residual[i], kHuberK * fit->scale)
                             : tukey_weight(fit->residual[i], opt.tukey_k * fit->scale);
      used += fit->weight[i] > 0;
    }
    if (used < m + 3) {
      fit->failure = "robust fit lost its support (" + std::to_string(used) + " inliers)";
      return false;
    }
    WeightedCylinder problem(points, z0, shape, prior, fit->weight, fit->scale);
    double cost = 0;
    const Vec step_total = problem.minimise(&fit->p, &cost, &geometry);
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

std::vector<Eigen::Vector2d> camera_xy(const std::vector<Eigen::Vector3d> &points) {
  std::vector<Eigen::Vector2d> xy(points.size());
  for (size_t i = 0; i < points.size(); ++i) xy[i] = points[i].head<2>();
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
CylinderFit fit_model(const std::vector<Eigen::Vector3d> &points, double z0,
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
    fit.ok = irls_stage(points, z0, shape, 0, prior, opt, &fit);
    int kept = 0;
    for (double w : fit.weight) kept += w > 0;
    fit.warm_start = fit.ok && kept >= int(0.8 * double(n));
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
CylinderFit continue_as(const std::vector<Eigen::Vector3d> &points, double z0,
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
bool oval_worth_trying(const std::vector<Eigen::Vector3d> &points, double z0, const CylinderFit &round) {
  CylinderModel model(z0, PipeShape::Round);
  model.set(round.p);
  double sc = 0, ss = 0;
  int inliers = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    if (round.weight[i] == 0) continue;
    const PointGeometry g = model.evaluate(points[i], false, false, true);
    sc += g.residual * g.cos2;
    ss += g.residual * g.sin2;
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
double selection_cost(const std::vector<Eigen::Vector3d> &points, double z0, const CylinderFit &fit,
                      double scale, const TiltPrior &prior, const PipeFitOptions &opt) {
  CylinderModel model(z0, fit.shape);
  model.set(fit.p);
  const double c = opt.tukey_k * scale;
  const double rejected = c * c / 6;
  double cost = 0;
  for (const Eigen::Vector3d &x : points) {
    const double u = model.evaluate(x, false).residual / c;
    const double t = 1 - u * u;
    cost += std::abs(u) < 1 ? rejected * (1 - t * t * t) : rejected;
  }
  cost *= 2 / (scale * scale);
  if (!prior.fixed)
    cost += prior.inv_var * ((fit.p(kA) - prior.a0) * (fit.p(kA) - prior.a0) +
                             (fit.p(kB) - prior.b0) * (fit.p(kB) - prior.b0));
  return cost;
}

}  // namespace

namespace pipe_fit_stages {

double select_model(const std::vector<Eigen::Vector3d> &points, double z0, const CylinderFit &round,
                    const CylinderFit &oval, const PipeFitOptions &opt) {
  const TiltPrior prior = TiltPrior::from_options(opt);
  const double scale = std::min(round.scale, oval.scale);
  const double penalty = 2 * std::log(double(std::max<size_t>(points.size(), 2)));
  return selection_cost(points, z0, round, scale, prior, opt) -
         selection_cost(points, z0, oval, scale, prior, opt) - penalty;
}

CylinderFit fit_cylinder(const std::vector<Eigen::Vector3d> &points, double z0,
                         const PipeFitOptions &opt) {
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
  const double evidence = select_model(points, z0, round, oval, opt);
  /* BIC alone is not enough: the linearised fit misses the tilt-ovality valley, along which an
   * oval fit of a round ring can drift (tilt and ovality growing together, pipe_fit.h), and on a
   * partial ring the 2nd harmonic trades with the radius. The oval model must also cover
   * 300 deg around the axis and its amplitude be kOvalSignificance sigmas from 0. */
  bool oval_supported = evidence > 0;
  if (oval_supported) {
    PipeFit scratch;
    double amplitude_error_mm = 0;
    const std::vector<PointOnWall> wall =
        estimate_cylinder(points, z0, oval, opt, &scratch, &amplitude_error_mm);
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

std::vector<PointOnWall> estimate_cylinder(const std::vector<Eigen::Vector3d> &points, double z0,
                                           const CylinderFit &cylinder,
                                           const PipeFitOptions &opt, PipeFit *fit,
                                           double *oval_amplitude_error_mm) {
  const size_t n = points.size();
  const Vec &p = cylinder.p;
  const TiltPrior prior = TiltPrior::from_options(opt);
  const PipeShape shape = cylinder.shape;
  CylinderModel model(z0, shape);
  const std::vector<int> active = prior.active_params(shape);
  const int m = int(active.size());

  model.set(p);
  std::vector<PointGeometry> geo(n);
  std::vector<double> residual(n);
  for (size_t i = 0; i < n; ++i) {
    geo[i] = model.evaluate(points[i], true, true);
    residual[i] = geo[i].residual;
  }
  const double scale = robust_scale(residual, opt.min_scale_mm);
  std::vector<PointOnWall> wall(n);
  Mat h = Mat::Zero();
  double hh[kParams][kParams] = {};
  double wsum = 0, wsse = 0;
  int inliers = 0;
  for (size_t i = 0; i < n; ++i) {
    wall[i] = {residual[i], tukey_weight(residual[i], opt.tukey_k * scale), geo[i].distance,
               geo[i].phi};
    const double weight = wall[i].weight;
    if (weight == 0) continue;
    ++inliers;
    wsum += weight;
    wsse += weight * residual[i] * residual[i];
    const auto &jac = geo[i].jacobian;
    for (int r = 0; r < kParams; ++r) {
      const double wj = weight * jac.coeff(r);
      for (int c = r; c < kParams; ++c) hh[r][c] += wj * jac.coeff(c);
    }
  }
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

WallDiameters wall_diameters(const std::vector<PointOnWall> &points, double radius_mm) {
  /* D(phi) = rho(phi) + rho(phi + pi) only sees the even harmonics; odd ones (residual offset,
   * trefoil) are fitted so that they do not leak into the even ones on partial rings. */
  std::vector<double> phi, rho;
  for (const PointOnWall &p : points) {
    if (p.weight == 0) continue;
    phi.push_back(p.phi);
    rho.push_back(p.distance);
  }
  const int covered = angular_coverage_deg(points);
  Harmonics wall = fit_harmonics(phi, rho, {}, covered >= 300 ? 4 : 2);
  if (!wall.valid && wall.order > 2) wall = fit_harmonics(phi, rho, {}, 2);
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

RingRegression ring_regression(const std::vector<const RingPoint *> &points,
                               const std::vector<double> &weight) {
  std::vector<double> theta, radius_mm, radius_px;
  for (size_t i = 0; i < points.size(); ++i) {
    const RingPoint &rp = *points[i];
    if (rp.index < 0 || weight[i] == 0) continue;
    theta.push_back(rp.polar_angle_deg * kDeg);
    radius_mm.push_back(std::hypot(rp.position.x(), rp.position.y())); /* R_c, eq. 8 */
    radius_px.push_back(rp.image_radius_px);
  }
  /* one design for both series when every radius is known (conetriangulate) */
  bool px_known = true;
  for (double r : radius_px) px_known = px_known && std::isfinite(r);
  RingRegression out;
  if (px_known) {
    Harmonics both[2];
    fit_harmonics_series(theta, {&radius_mm, &radius_px}, {}, 4, both);
    out.radius_mm = to_regression(both[0]);
    out.radius_px = to_regression(both[1]);
  } else {
    out.radius_mm = fit_trigonometric(theta, radius_mm);
    out.radius_px = fit_trigonometric(theta, radius_px);
  }
  return out;
}

DeepestPoint deepest_point(const std::vector<float> &deviation, bool full_circle) {
  const int samples = int(deviation.size());
  double deepest = HUGE_VAL;
  int at = -1;
  for (int i = 0; i < samples; ++i) {
    if (!std::isfinite(deviation[size_t(i)])) continue;
    double window[5];
    int count = 0;
    for (int k = -2; k <= 2; ++k) {
      int j = i + k;
      if (full_circle) j = (j + samples) % samples;
      if (j < 0 || j >= samples) continue;
      if (std::isfinite(deviation[size_t(j)])) window[count++] = deviation[size_t(j)];
    }
    if (count < 3) continue;
    /* Insertion sort of <= 5 values (std::sort here trips GCC 12's -Warray-bounds under ASan). */
    for (int a = 1; a < count; ++a)
      for (int b = a; b > 0 && window[b - 1] > window[b]; --b) std::swap(window[b - 1], window[b]);
    const double med =
        count % 2 ? window[count / 2] : 0.5 * (window[count / 2 - 1] + window[count / 2]);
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
  for (int i = 0; i < samples; ++i) mask[size_t(i)] = outlier[size_t(i)] || !has_point[size_t(i)];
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
  for (const RingPoint &p : points)
    if (p.position.allFinite()) pts.push_back(&p);
  fit.points = int(pts.size());
  std::vector<uint8_t> has_point(size_t(samples), 0);
  for (const RingPoint *p : pts)
    if (p->index >= 0 && p->index < samples) has_point[size_t(p->index)] = 1;
  fit.gap_sectors = gap_sectors(has_point, sample_angle_deg, full_circle, opt.min_sector_samples);

  if (fit.points < std::max(opt.min_points, 8)) {
    fit.reason = "too few points (" + std::to_string(fit.points) + ", need " +
                 std::to_string(std::max(opt.min_points, 8)) + ")";
    return fit;
  }
  const size_t n = pts.size();
  std::vector<Eigen::Vector3d> position(n);
  std::vector<double> zs(n);
  for (size_t i = 0; i < n; ++i) {
    position[i] = pts[i]->position;
    zs[i] = position[i].z();
  }
  const double z0 = median(zs);
  fit.ring_depth_mm = z0;

  const CylinderFit cylinder = fit_cylinder(position, z0, opt);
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
      estimate_cylinder(position, z0, cylinder, opt, &fit, &oval_amplitude_error_mm);

  /* per-sample deviation and rejection (current ring) */
  double sse_ring = 0;
  int n_ring = 0;
  std::vector<double> weight(n);
  for (size_t i = 0; i < n; ++i) {
    weight[i] = wall[i].weight;
    const int idx = pts[i]->index;
    if (idx < 0 || idx >= samples) continue;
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

  const RingRegression regression = ring_regression(pts, weight);
  fit.fourier_mm = regression.radius_mm;
  fit.fourier_px = regression.radius_px;

  const DeepestPoint deepest = deepest_point(fit.deviation_mm, full_circle);
  if (deepest.index >= 0) {
    fit.deepest_deviation_mm = deepest.deviation_mm;
    fit.deepest_index = deepest.index;
    for (size_t i = 0; i < n; ++i)
      if (pts[i]->index == deepest.index) fit.deepest_angle_deg = wrap_deg(wall[i].phi / kDeg);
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
