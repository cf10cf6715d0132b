#include "line_calibration.h"

#include <laser3d/core/numeric.h>

#include "calib_file.h"

#include <opencv2/calib3d.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <sstream>
#include <stdexcept>

namespace laser3d {

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

bool finite(const Eigen::Vector2d &v) { return std::isfinite(v.x()) && std::isfinite(v.y()); }

/* Least-squares line y = a + b x. */
struct LineSums {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  void add(double x, double y, double w = 1) {
    n += w;
    sx += w * x;
    sy += w * y;
    sxx += w * x * x;
    sxy += w * x * y;
  }
  void add(const LineSums &o) {
    n += o.n;
    sx += o.sx;
    sy += o.sy;
    sxx += o.sxx;
    sxy += o.sxy;
  }
  bool solve(double *a, double *b) const {
    const double det = n * sxx - sx * sx;
    if (!(n > 0)) return false;
    if (std::abs(det) < 1e-12 * std::max(1.0, n * sxx)) {
      *b = 0;
      *a = sy / n;
      return false;
    }
    *b = (n * sxy - sx * sy) / det;
    *a = (sy - *b * sx) / n;
    return true;
  }
};


/* Plane through centred points by SVD: returns the normal (smallest singular vector) and the
 * singular values. */
Eigen::Vector3d plane_normal(const std::vector<Eigen::Vector3d> &points, const Eigen::Vector3d &mean,
                             Eigen::Vector3d *singular = nullptr) {
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto &p : points) scatter += (p - mean) * (p - mean).transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
  if (singular) *singular = eig.eigenvalues().cwiseMax(0).cwiseSqrt();
  return eig.eigenvectors().col(0); /* ascending eigenvalues */
}

}  // namespace

/* ---- polynomial fit --------------------------------------------------------------------- */

std::vector<double> fit_polynomial(const std::vector<double> &x, const std::vector<double> &y,
                                   int degree, const std::vector<double> &weights) {
  if (degree < 0 || x.size() != y.size() || (!weights.empty() && weights.size() != x.size()))
    throw std::invalid_argument("fit_polynomial: bad arguments");
  std::vector<double> distinct(x);
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  if (int(distinct.size()) < degree + 1)
    throw std::invalid_argument("a degree-" + std::to_string(degree) + " polynomial needs " +
                                std::to_string(degree + 1) + " distinct abscissae, got " +
                                std::to_string(distinct.size()));
  double scale = 0;
  for (double v : x) scale = std::max(scale, std::abs(v));
  if (!(scale > 0)) scale = 1;
  const int n = int(x.size()), m = degree + 1;
  Eigen::MatrixXd a(n, m);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    const double w = weights.empty() ? 1.0 : std::sqrt(std::max(0.0, weights[size_t(i)]));
    double t = 1;
    for (int k = 0; k < m; ++k) {
      a(i, k) = w * t;
      t *= x[size_t(i)] / scale;
    }
    b(i) = w * y[size_t(i)];
  }
  const Eigen::VectorXd c = a.colPivHouseholderQr().solve(b);
  std::vector<double> out(static_cast<size_t>(m));
  double s = 1;
  for (int k = 0; k < m; ++k) {
    out[size_t(k)] = c(k) / s;
    s *= scale;
  }
  return out;
}

/* ---- profiles and runs ------------------------------------------------------------------ */

CalibrationProfile make_calibration_profile(const std::vector<float> &positions,
                                            const std::vector<float> &strength,
                                            ProfileGeometry geometry, const CameraModel *camera) {
  CalibrationProfile out;
  out.samples.assign(positions.size(), Eigen::Vector2d(kNan, kNan));
  out.strength = strength;
  for (size_t i = 0; i < positions.size(); ++i) {
    if (!std::isfinite(positions[i])) continue;
    Eigen::Vector2d pixel = profile_sample_pixel(geometry, double(i), positions[i]);
    if (camera) {
      const auto n = camera->pixel_to_normalized(pixel);
      if (!n) continue;
      pixel = camera->normalized_to_pixel(*n);
    }
    out.samples[i] = pixel_along_across(geometry, pixel);
  }
  return out;
}

std::vector<FlatRun> find_flat_runs(const AlongAcross &profile, const RunOptions &o) {
  std::vector<FlatRun> runs;
  const int n = int(profile.size());
  auto close_run = [&](int first, int last) {
    int count = 0;
    LineSums sums;
    for (int i = first; i <= last; ++i)
      if (finite(profile[size_t(i)])) {
        sums.add(profile[size_t(i)].x(), profile[size_t(i)].y());
        ++count;
      }
    if (count < o.min_samples) return;
    FlatRun r;
    r.first = first;
    r.last = last;
    sums.solve(&r.a, &r.b);
    double ss = 0;
    for (int i = first; i <= last; ++i)
      if (finite(profile[size_t(i)])) {
        const double e = profile[size_t(i)].y() - r.across_at(profile[size_t(i)].x());
        ss += e * e;
      }
    r.rms_px = std::sqrt(ss / count);
    if (r.rms_px <= o.max_rms_px) runs.push_back(r);
  };
  int first = -1, last = -1;
  for (int i = 0; i < n; ++i) {
    if (!finite(profile[size_t(i)])) continue;
    if (first >= 0 && (i - last - 1 <= o.max_gap) &&
        std::abs(profile[size_t(i)].y() - profile[size_t(last)].y()) <= o.jump_px) {
      last = i;
      continue;
    }
    if (first >= 0) close_run(first, last);
    first = last = i;
  }
  if (first >= 0) close_run(first, last);
  return runs;
}

/* ---- level segmentation (shared by the polynomial and the slab-plane calibrations) ---- */

LevelSegmentation segment_levels(const std::vector<CalibrationProfile> &profiles,
                                 const std::vector<CalibrationSlab> &slabs,
                                 const PolyCalibrationOptions &o) {
  LevelSegmentation seg;
  seg.runs.resize(profiles.size());
  seg.run_level.resize(profiles.size());
  struct Cluster {
    LineSums sums;
    double a = 0, b = 0;
    int samples = 0;
    std::vector<std::pair<int, int>> runs; /* (frame, run) */
  };
  std::vector<Cluster> clusters;
  struct RunRef {
    int frame, run, samples;
  };
  std::vector<RunRef> order;
  for (size_t f = 0; f < profiles.size(); ++f) {
    seg.runs[f] = find_flat_runs(profiles[f].samples, o.runs);
    seg.run_level[f].assign(seg.runs[f].size(), -1);
    for (size_t r = 0; r < seg.runs[f].size(); ++r)
      order.push_back({int(f), int(r), seg.runs[f][r].samples()});
  }
  /* long runs first: they define the levels' lines best */
  std::stable_sort(order.begin(), order.end(),
                   [](const RunRef &x, const RunRef &y) { return x.samples > y.samples; });
  std::vector<std::vector<int>> run_cluster(profiles.size());
  for (size_t f = 0; f < profiles.size(); ++f) run_cluster[f].assign(seg.runs[f].size(), -1);
  int total = 0;
  for (const RunRef &ref : order) {
    const FlatRun &run = seg.runs[size_t(ref.frame)][size_t(ref.run)];
    const AlongAcross &p = profiles[size_t(ref.frame)].samples;
    const double mid = 0.5 * (p[size_t(run.first)].x() + p[size_t(run.last)].x());
    int best = -1;
    double best_distance = o.level_tolerance_px;
    for (size_t c = 0; c < clusters.size(); ++c) {
      const double d = std::abs(run.across_at(mid) - (clusters[c].a + clusters[c].b * mid));
      if (d < best_distance) {
        best_distance = d;
        best = int(c);
      }
    }
    if (best < 0) {
      clusters.emplace_back();
      best = int(clusters.size()) - 1;
    }
    Cluster &c = clusters[size_t(best)];
    for (int i = run.first; i <= run.last; ++i)
      if (finite(p[size_t(i)])) c.sums.add(p[size_t(i)].x(), p[size_t(i)].y());
    c.sums.solve(&c.a, &c.b);
    c.samples += run.samples();
    c.runs.push_back({ref.frame, ref.run});
    run_cluster[size_t(ref.frame)][size_t(ref.run)] = best;
    total += run.samples();
  }
  if (clusters.empty()) throw std::runtime_error("no flat stripe segment in any profile");
  /* the belt: the level seen most */
  size_t belt = 0;
  for (size_t c = 1; c < clusters.size(); ++c)
    if (clusters[c].samples > clusters[belt].samples) belt = c;
  seg.belt_a = clusters[belt].a;
  seg.belt_b = clusters[belt].b;
  /* real levels: enough samples */
  struct Candidate {
    size_t cluster;
    double offset;
  };
  std::vector<Candidate> candidates;
  for (size_t c = 0; c < clusters.size(); ++c) {
    if (c == belt || clusters[c].samples < o.min_level_fraction * total) continue;
    std::vector<double> offsets;
    for (const auto &fr : clusters[c].runs) {
      const FlatRun &run = seg.runs[size_t(fr.first)][size_t(fr.second)];
      const AlongAcross &p = profiles[size_t(fr.first)].samples;
      for (int i = run.first; i <= run.last; ++i)
        if (finite(p[size_t(i)]))
          offsets.push_back(p[size_t(i)].y() - (seg.belt_a + seg.belt_b * p[size_t(i)].x()));
    }
    candidates.push_back({c, median(offsets)});
  }
  int positive = 0, negative = 0;
  for (const Candidate &c : candidates) (c.offset > 0 ? positive : negative)++;
  if (positive && negative)
    throw std::runtime_error(
        "the most seen surface (taken as the belt) lies between other surfaces: make sure the "
        "belt is visible beside the slabs in most frames");
  std::sort(candidates.begin(), candidates.end(), [](const Candidate &x, const Candidate &y) {
    return std::abs(x.offset) < std::abs(y.offset);
  });
  std::vector<double> heights;
  for (const CalibrationSlab &s : slabs) heights.push_back(s.height_mm);
  std::sort(heights.begin(), heights.end());
  heights.erase(std::unique(heights.begin(), heights.end(),
                            [](double x, double y) { return std::abs(x - y) < 0.01; }),
                heights.end());
  if (candidates.size() != heights.size()) {
    std::ostringstream why;
    why << "found " << candidates.size() << " surface level(s) besides the belt, the slab list "
        << "has " << heights.size() << " distinct height(s) (";
    for (size_t i = 0; i < heights.size(); ++i) why << (i ? ", " : "") << heights[i];
    why << " mm): every slab must be seen, flat and long enough (at least "
        << o.runs.min_samples << " samples)";
    throw std::runtime_error(why.str());
  }
  auto add_level = [&](size_t c, double height, double offset) {
    SurfaceLevel level;
    level.height_mm = height;
    level.x_offset_px = offset;
    const int index = int(seg.levels.size());
    for (const auto &fr : clusters[c].runs) {
      const FlatRun &run = seg.runs[size_t(fr.first)][size_t(fr.second)];
      const AlongAcross &p = profiles[size_t(fr.first)].samples;
      for (int i = run.first; i <= run.last; ++i)
        if (finite(p[size_t(i)])) level.members.push_back({fr.first, i});
      seg.run_level[size_t(fr.first)][size_t(fr.second)] = index;
    }
    seg.levels.push_back(std::move(level));
  };
  add_level(belt, 0.0, 0.0);
  for (size_t i = 0; i < candidates.size(); ++i)
    add_level(candidates[i].cluster, heights[i], candidates[i].offset);
  return seg;
}

/* ---- polynomial calibration (000 section 3.1) -------------------------------------------- */

namespace {

/* Along position of a run end at half the run's typical strength (the stripe fades out over
 * the last pixel before a slab edge), falling back to half a sample beyond the last one. */
double edge_along(const CalibrationProfile &p, const FlatRun &run, bool left, double median_strength) {
  const AlongAcross &s = p.samples;
  const int end = left ? run.first : run.last;
  const int step = left ? 1 : -1;
  const int outside = end - step;
  /* spacing of the along coordinate per sample near the end */
  int inner = end + step;
  while (inner >= run.first && inner <= run.last && !finite(s[size_t(inner)])) inner += step;
  const double spacing = (inner >= run.first && inner <= run.last)
                             ? (s[size_t(inner)].x() - s[size_t(end)].x()) / (inner - end)
                             : 1.0;
  const double along_end = s[size_t(end)].x();
  const double along_out = along_end - spacing * step;
  if (p.strength.size() != s.size() || !(median_strength > 0))
    return 0.5 * (along_end + along_out);
  /* walk inwards until the strength reaches half of the typical level */
  const double half = 0.5 * median_strength;
  /* beyond the end the stripe of this surface has no light (a sample there, if any, belongs
   * to another surface) */
  double prev_strength = 0, prev_along = along_out;
  if (outside >= 0 && outside < int(s.size()) && finite(s[size_t(outside)]))
    prev_along = s[size_t(outside)].x();
  for (int i = end; i >= run.first && i <= run.last; i += step) {
    if (!finite(s[size_t(i)])) continue;
    const double st = p.strength[size_t(i)];
    if (st >= half) {
      const double t = (half - prev_strength) / std::max(1e-9, st - prev_strength);
      return prev_along + std::clamp(t, 0.0, 1.0) * (s[size_t(i)].x() - prev_along);
    }
    prev_strength = st;
    prev_along = s[size_t(i)].x();
    if (std::abs(i - end) > 3) break; /* the fade spans a pixel or two, not more */
  }
  return 0.5 * (along_end + along_out);
}

}  // namespace

PolyCalibration calibrate_polynomial(const std::vector<CalibrationProfile> &profiles,
                                     const std::vector<CalibrationSlab> &slabs,
                                     ProfileGeometry geometry, int image_width, int image_height,
                                     bool undistorted, const PolyCalibrationOptions &o) {
  if (o.degree < 1 || o.degree > 6)
    throw std::runtime_error("the polynomial degree must be in [1, 6]");
  const LevelSegmentation seg = segment_levels(profiles, slabs, o);
  const int nlevels = int(seg.levels.size());
  if (nlevels < o.degree + 1)
    throw std::runtime_error("a degree-" + std::to_string(o.degree) + " height polynomial needs " +
                             std::to_string(o.degree + 1) + " surface levels (belt + slabs), got " +
                             std::to_string(nlevels));
  PolyCalibration out;
  out.frames = int(profiles.size());
  LinePolynomialModel &m = out.model;
  m.image_width = image_width;
  m.image_height = image_height;
  m.geometry = geometry;
  m.undistorted = undistorted;
  m.reference_slope = seg.belt_b;
  auto x_offset = [&](const Eigen::Vector2d &aa) {
    return aa.y() - (seg.belt_a + seg.belt_b * aa.x());
  };

  /* eq. 1: Z = f(x_offset), every sample, each level weighted equally */
  std::vector<double> xs, zs, ws;
  double lo = HUGE_VAL, hi = -HUGE_VAL;
  for (const SurfaceLevel &level : seg.levels) {
    const double w = 1.0 / std::max<size_t>(1, level.members.size());
    for (const auto &fm : level.members) {
      const double xo = x_offset(profiles[size_t(fm.first)].samples[size_t(fm.second)]);
      xs.push_back(xo);
      zs.push_back(level.height_mm);
      ws.push_back(w);
      lo = std::min(lo, xo);
      hi = std::max(hi, xo);
    }
  }
  m.height_mm = fit_polynomial(xs, zs, o.degree, ws);
  m.x_offset_range_px = std::make_pair(lo, hi);

  /* the direction of x along the image line (the handedness of the world frame): image
   * right x down = viewing direction; see docs/calibration.md */
  const double dz = evaluate_polynomial(m.height_mm, 1.0) - evaluate_polynomial(m.height_mm, -1.0);
  const double s_h = dz > 0 ? 1.0 : -1.0;
  const double f_y = o.side == CameraSide::Upstream ? 1.0 : -1.0;
  const double s_x = (geometry == ProfileGeometry::Columns ? -f_y : f_y) / s_h;

  /* eq. 2-3: slab ends at known x. Per level a line x = A + B along (B = ratio); then
   * A = x0 - u0 B over the levels gives the reference point u0 and its x0. */
  std::map<double, std::pair<double, double>> extent; /* height -> (x_min, x_max) */
  for (const CalibrationSlab &s : slabs) {
    auto it = extent.find(s.height_mm);
    if (it == extent.end()) {
      extent[s.height_mm] = {s.x_min_mm, s.x_max_mm};
    } else if (std::abs(it->second.first - s.x_min_mm) > 1e-6 ||
               std::abs(it->second.second - s.x_max_mm) > 1e-6) {
      throw std::runtime_error("two slabs of height " + fixed(s.height_mm, 2) +
                               " mm with different x extents: give each height one extent");
    }
  }
  struct Edge {
    double along, x;
  };
  std::vector<std::vector<Edge>> edges(static_cast<size_t>(nlevels));
  std::vector<double> level_b(static_cast<size_t>(nlevels), kNan); /* ratio per level */
  for (size_t f = 0; f < profiles.size(); ++f) {
    const CalibrationProfile &p = profiles[f];
    const int n = int(p.samples.size());
    for (int l = 1; l < nlevels; ++l) {
      const FlatRun *left = nullptr, *right = nullptr;
      for (size_t r = 0; r < seg.runs[f].size(); ++r) {
        if (seg.run_level[f][r] != l) continue;
        const FlatRun &run = seg.runs[f][r];
        if (!left || run.first < left->first) left = &run;
        if (!right || run.last > right->last) right = &run;
      }
      if (!left) continue;
      std::vector<double> strengths;
      if (p.strength.size() == p.samples.size())
        for (int i = left->first; i <= right->last; ++i)
          if (finite(p.samples[size_t(i)])) strengths.push_back(p.strength[size_t(i)]);
      const double median_strength = median(strengths);
      const auto &ext = extent.at(seg.levels[size_t(l)].height_mm);
      /* ends at the profile border are not slab edges */
      if (left->first > 2)
        edges[size_t(l)].push_back(
            {edge_along(p, *left, true, median_strength), s_x > 0 ? ext.first : ext.second});
      if (right->last < n - 3)
        edges[size_t(l)].push_back(
            {edge_along(p, *right, false, median_strength), s_x > 0 ? ext.second : ext.first});
    }
  }
  /* levels with both ends seen */
  std::vector<int> used_levels;
  for (int l = 1; l < nlevels; ++l) {
    double a_min = HUGE_VAL, a_max = -HUGE_VAL;
    for (const Edge &e : edges[size_t(l)]) {
      a_min = std::min(a_min, e.along);
      a_max = std::max(a_max, e.along);
    }
    if (edges[size_t(l)].size() >= 2 && a_max - a_min >= 10) used_levels.push_back(l);
  }
  if (used_levels.empty())
    throw std::runtime_error("no slab shows both of its ends inside the image: the ratio of "
                             "eq. 3 needs slabs narrower than the field of view");
  double x0 = 0;
  if (o.reference_along_px) {
    /* x_e = x0 + B_l (along_e - u0): one linear least-squares problem in (x0, B_1..B_L) */
    m.reference_along_px = *o.reference_along_px;
    const int unknowns = 1 + int(used_levels.size());
    int rows = 0;
    for (int l : used_levels) rows += int(edges[size_t(l)].size());
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(rows, unknowns);
    Eigen::VectorXd b(rows);
    int row = 0;
    for (size_t j = 0; j < used_levels.size(); ++j)
      for (const Edge &e : edges[size_t(used_levels[j])]) {
        a(row, 0) = 1;
        a(row, 1 + int(j)) = e.along - m.reference_along_px;
        b(row) = e.x;
        ++row;
      }
    const Eigen::VectorXd sol = a.colPivHouseholderQr().solve(b);
    x0 = sol(0);
    for (size_t j = 0; j < used_levels.size(); ++j)
      level_b[size_t(used_levels[j])] = sol(1 + int(j));
  } else {
    /* per level x = A + B along, then A = x0 - u0 B over the levels */
    LineSums intercepts;
    for (int l : used_levels) {
      LineSums sums;
      for (const Edge &e : edges[size_t(l)]) sums.add(e.along, e.x);
      double a = 0, b = 0;
      sums.solve(&a, &b);
      level_b[size_t(l)] = b;
      intercepts.add(b, a);
    }
    double minus_u0 = 0;
    if (used_levels.size() >= 2 && intercepts.solve(&x0, &minus_u0)) {
      m.reference_along_px = -minus_u0;
    } else {
      /* one level: u0 cannot be separated from x0; take the image centre */
      m.reference_along_px =
          0.5 * ((geometry == ProfileGeometry::Rows ? image_height : image_width) - 1);
      x0 = intercepts.sy / intercepts.n + m.reference_along_px * intercepts.sx / intercepts.n;
    }
  }
  /* eq. 3: the ratio is the point's depth over the focal length, linear in the height for
   * 000's geometry, so the measured ratios are fitted as ratio = a + b Z against the known
   * slab heights, and ratio(x_offset) = a + b Z(x_offset) is the polynomial of eq. 3 (of the
   * degree of eq. 1). This extrapolates to the belt, where no slab edge can be seen. */
  std::vector<double> ratio_h, ratio_y, ratio_w;
  for (int l : used_levels) {
    ratio_h.push_back(seg.levels[size_t(l)].height_mm);
    ratio_y.push_back(level_b[size_t(l)]);
    ratio_w.push_back(double(edges[size_t(l)].size()));
  }
  const std::vector<double> linear =
      fit_polynomial(ratio_h, ratio_y, ratio_h.size() >= 2 ? 1 : 0, ratio_w);
  m.ratio_mm_per_px.assign(m.height_mm.size(), 0.0);
  for (size_t k = 0; k < m.height_mm.size(); ++k)
    m.ratio_mm_per_px[k] = (linear.size() > 1 ? linear[1] : 0.0) * m.height_mm[k];
  m.ratio_mm_per_px[0] += linear[0];
  m.line_origin_x_mm = x0;
  m.reference_across_px = seg.belt_a + seg.belt_b * m.reference_along_px;

  /* residuals per level */
  double ss_h = 0, ss_e = 0;
  int n_h = 0, n_e = 0;
  for (int l = 0; l < nlevels; ++l) {
    const SurfaceLevel &level = seg.levels[size_t(l)];
    LevelReport r;
    r.height_mm = level.height_mm;
    r.samples = int(level.members.size());
    std::vector<int> frames;
    std::vector<double> offsets;
    double ss = 0;
    for (const auto &fm : level.members) {
      frames.push_back(fm.first);
      const double xo = x_offset(profiles[size_t(fm.first)].samples[size_t(fm.second)]);
      offsets.push_back(xo);
      const double e = evaluate_polynomial(m.height_mm, xo) - level.height_mm;
      ss += e * e;
      r.height_max_mm = std::max(r.height_max_mm, std::abs(e));
    }
    std::sort(frames.begin(), frames.end());
    r.frames = int(std::unique(frames.begin(), frames.end()) - frames.begin());
    r.x_offset_px = median(offsets);
    r.height_rms_mm = r.samples ? std::sqrt(ss / r.samples) : 0;
    ss_h += ss;
    n_h += r.samples;
    if (l > 0) {
      r.edges = int(edges[size_t(l)].size());
      r.ratio_mm_per_px = level_b[size_t(l)];
      const double ratio = evaluate_polynomial(m.ratio_mm_per_px, level.x_offset_px);
      double se = 0;
      for (const Edge &e : edges[size_t(l)]) {
        const double x = m.line_origin_x_mm + ratio * (e.along - m.reference_along_px);
        se += (x - e.x) * (x - e.x);
        r.edge_max_mm = std::max(r.edge_max_mm, std::abs(x - e.x));
      }
      r.edge_rms_mm = r.edges ? std::sqrt(se / r.edges) : 0;
      ss_e += se;
      n_e += r.edges;
    }
    out.levels.push_back(r);
  }
  out.height_rms_mm = n_h ? std::sqrt(ss_h / n_h) : 0;
  out.edge_rms_mm = n_e ? std::sqrt(ss_e / n_e) : 0;
  return out;
}

std::string format_poly_report(const PolyCalibration &c) {
  std::ostringstream s;
  const LinePolynomialModel &m = c.model;
  s << "polynomial model (000 eq. 1-3), degree " << (m.height_mm.size() - 1) << ", " << c.frames
    << " frames, geometry=" << to_string(m.geometry) << (m.undistorted ? ", undistorted" : "")
    << "\n";
  s << "  reference line: across = " << fixed(m.reference_across_px) << " + "
    << fixed(m.reference_slope, 5) << " * (along - " << fixed(m.reference_along_px) << ") px\n";
  s << "  Z(x_offset) mm:";
  for (double v : m.height_mm) s << " " << v;
  s << "\n  ratio(x_offset) mm/px:";
  for (double v : m.ratio_mm_per_px) s << " " << v;
  s << "\n  x = " << fixed(m.line_origin_x_mm) << " + ratio * y_offset mm\n";
  s << "  level   height_mm  frames  samples  x_offset_px  height_rms/max_mm  edges  "
       "ratio_mm/px  edge_rms/max_mm\n";
  for (size_t i = 0; i < c.levels.size(); ++i) {
    const LevelReport &r = c.levels[i];
    s << "  " << (i == 0 ? "belt " : "slab ") << "  " << fixed(r.height_mm, 2) << "  " << r.frames
      << "  " << r.samples << "  " << fixed(r.x_offset_px, 2) << "  " << fixed(r.height_rms_mm)
      << "/" << fixed(r.height_max_mm) << "  " << r.edges << "  "
      << (i == 0 ? std::string("-") : fixed(r.ratio_mm_per_px, 5)) << "  "
      << (i == 0 ? std::string("-") : fixed(r.edge_rms_mm) + "/" + fixed(r.edge_max_mm)) << "\n";
  }
  s << "  height RMS " << fixed(c.height_rms_mm) << " mm, edge RMS " << fixed(c.edge_rms_mm)
    << " mm\n";
  return s.str();
}

/* ---- plane fit -------------------------------------------------------------------------- */

PlaneFit fit_plane_ransac(const std::vector<Eigen::Vector3d> &points,
                          const std::vector<int> &groups, double min_threshold, unsigned seed) {
  if (points.size() < 3) throw std::runtime_error("a plane needs at least 3 points");
  if (!groups.empty() && groups.size() != points.size())
    throw std::invalid_argument("fit_plane_ransac: one group per point");
  std::mt19937 rng(seed);
  /* members per group (one group of everything without groups) */
  std::map<int, std::vector<size_t>> members;
  for (size_t i = 0; i < points.size(); ++i) members[groups.empty() ? 0 : groups[i]].push_back(i);
  std::vector<std::vector<size_t>> by_group;
  for (auto &kv : members) by_group.push_back(std::move(kv.second));
  /* scoring on at most 500 points per group keeps RANSAC fast on big sets */
  std::vector<std::vector<size_t>> probe = by_group;
  for (auto &g : probe)
    if (g.size() > 500) {
      std::shuffle(g.begin(), g.end(), rng);
      g.resize(500);
    }
  auto score = [&](const Eigen::Vector3d &n, double d) {
    std::vector<double> medians;
    for (const auto &g : probe) {
      std::vector<double> r;
      r.reserve(g.size());
      for (size_t i : g) r.push_back(std::abs(n.dot(points[i]) - d));
      medians.push_back(median(r));
    }
    return median(medians);
  };
  std::uniform_int_distribution<size_t> pick_point(0, points.size() - 1);
  std::uniform_int_distribution<size_t> pick_group(0, by_group.size() - 1);
  auto pick = [&](size_t group) {
    const auto &g = by_group[group];
    return g[std::uniform_int_distribution<size_t>(0, g.size() - 1)(rng)];
  };
  double best_score = HUGE_VAL;
  Eigen::Vector3d best_n = Eigen::Vector3d::UnitZ();
  double best_d = 0;
  for (int it = 0; it < 400; ++it) {
    size_t ia, ib, ic;
    if (by_group.size() >= 3) {
      size_t ga = pick_group(rng), gb = pick_group(rng), gc = pick_group(rng);
      if (ga == gb || gb == gc || ga == gc) continue;
      ia = pick(ga);
      ib = pick(gb);
      ic = pick(gc);
    } else if (by_group.size() == 2) {
      ia = pick(0);
      ib = pick(1);
      ic = pick_point(rng);
    } else {
      ia = pick_point(rng);
      ib = pick_point(rng);
      ic = pick_point(rng);
    }
    const Eigen::Vector3d &a = points[ia], &b = points[ib], &c = points[ic];
    Eigen::Vector3d n = (b - a).cross(c - a);
    const double len = n.norm();
    if (!(len > 1e-9 * std::max(1.0, (b - a).squaredNorm()))) continue;
    n /= len;
    const double d = n.dot(a);
    const double s = score(n, d);
    if (s < best_score) {
      best_score = s;
      best_n = n;
      best_d = d;
    }
  }
  if (!std::isfinite(best_score)) throw std::runtime_error("the points are collinear");
  PlaneFit fit;
  fit.points = int(points.size());
  fit.threshold = std::max(min_threshold, 4.0 * kMadToSigma * best_score);
  Eigen::Vector3d n = best_n;
  double d = best_d;
  std::vector<Eigen::Vector3d> inliers;
  for (int round = 0; round < 3; ++round) {
    inliers.clear();
    for (const auto &p : points)
      if (std::abs(n.dot(p) - d) <= fit.threshold) inliers.push_back(p);
    if (inliers.size() < 3) throw std::runtime_error("too few plane inliers");
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto &p : inliers) mean += p;
    mean /= double(inliers.size());
    Eigen::Vector3d singular;
    const Eigen::Vector3d refined = plane_normal(inliers, mean, &singular);
    if (!(singular(1) > 1e-6 * std::max(1.0, singular(2))))
      throw std::runtime_error("the laser points are collinear: use views at several distances "
                               "or tilts");
    n = refined.dot(n) < 0 ? -refined : refined;
    d = n.dot(mean);
    /* the threshold follows the refined residuals */
    std::vector<double> r;
    for (const auto &p : inliers) r.push_back(std::abs(n.dot(p) - d));
    fit.threshold = std::max(min_threshold, 4.0 * kMadToSigma * median(r));
  }
  double ss = 0;
  for (const auto &p : inliers) ss += std::pow(n.dot(p) - d, 2);
  if (d < 0) {
    n = -n;
    d = -d;
  }
  fit.normal = n;
  fit.distance = d;
  fit.inliers = int(inliers.size());
  fit.rms = std::sqrt(ss / double(inliers.size()));
  return fit;
}

/* ---- checkerboard views ----------------------------------------------------------------- */

std::optional<Eigen::Isometry3d> board_pose(const CameraModel &camera, const BoardSpec &board,
                                            const std::vector<cv::Point2f> &corners,
                                            double *rms_px) {
  const std::vector<cv::Point3f> object = board.object_points();
  if (corners.size() != object.size()) return std::nullopt;
  std::vector<cv::Point2d> normalized;
  for (const cv::Point2f &c : corners) {
    const auto n = camera.pixel_to_normalized(Eigen::Vector2d(c.x, c.y));
    if (!n) return std::nullopt;
    normalized.emplace_back(n->x(), n->y());
  }
  std::vector<cv::Point3d> object_d(object.begin(), object.end());
  cv::Mat rvec, tvec;
  const cv::Mat k = cv::Mat::eye(3, 3, CV_64F);
  if (!cv::solvePnP(object_d, normalized, k, cv::noArray(), rvec, tvec, false,
                    cv::SOLVEPNP_ITERATIVE))
    return std::nullopt;
  cv::Mat r;
  cv::Rodrigues(rvec, r);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) pose.linear()(i, j) = r.at<double>(i, j);
    pose.translation()(i) = tvec.at<double>(i);
  }
  if (rms_px) {
    double ss = 0;
    for (size_t i = 0; i < object.size(); ++i) {
      const auto px = camera.project(pose * Eigen::Vector3d(object[i].x, object[i].y, 0));
      if (!px) return std::nullopt;
      ss += (*px - Eigen::Vector2d(corners[i].x, corners[i].y)).squaredNorm();
    }
    *rms_px = std::sqrt(ss / double(object.size()));
  }
  return pose;
}

Eigen::Vector3d board_centre(const BoardSpec &board) {
  return Eigen::Vector3d(0.5 * (board.cols - 1) * board.square_mm,
                         0.5 * (board.rows - 1) * board.square_mm, 0.0);
}

LaserPlaneCalibration calibrate_laser_plane(const CameraModel &camera, const BoardSpec &board,
                                            const std::vector<BoardView> &views) {
  LaserPlaneCalibration out;
  std::vector<int> groups;
  int views_with_points = 0;
  /* laser points are kept inside the inner corners plus a third of a square: the board's
   * outer squares and margin are certainly flat, but its edge is not */
  const double margin = board.square_mm / 3;
  for (const BoardView &v : views) {
    BoardViewReport r;
    r.name = v.name;
    if (v.corners.empty()) {
      r.note = "board not found";
      out.views.push_back(r);
      continue;
    }
    const auto pose = board_pose(camera, board, v.corners, &r.pnp_rms_px);
    if (!pose) {
      r.note = "PnP failed";
      out.views.push_back(r);
      continue;
    }
    const Eigen::Vector3d n = pose->linear().col(2), t = pose->translation();
    const Eigen::Isometry3d camera_to_board = pose->inverse();
    for (const Eigen::Vector2d &px : v.laser_pixels) {
      const auto ray = camera.ray(px);
      if (!ray) continue;
      const double denominator = n.dot(*ray);
      if (std::abs(denominator) < 1e-9) continue;
      const Eigen::Vector3d x = (n.dot(t) / denominator) * *ray;
      const Eigen::Vector3d q = camera_to_board * x;
      if (q.x() < -margin || q.y() < -margin || q.x() > (board.cols - 1) * board.square_mm + margin ||
          q.y() > (board.rows - 1) * board.square_mm + margin)
        continue;
      out.points.push_back(x);
      groups.push_back(int(out.views.size()));
      r.laser_points++;
    }
    r.used = r.laser_points > 0;
    if (!r.used) r.note = "no laser pixel on the board";
    if (r.used) ++views_with_points;
    out.views.push_back(r);
  }
  if (views_with_points < 2)
    throw std::runtime_error("the laser line must be seen on the board in at least two views "
                             "(at different distances or tilts); got " +
                             std::to_string(views_with_points));
  out.plane = fit_plane_ransac(out.points, groups);
  return out;
}

LaserPlaneCalibration calibrate_plane_from_heights(const CameraModel &camera,
                                                   const Eigen::Isometry3d &camera_to_world,
                                                   const std::vector<HeightPixels> &levels) {
  LaserPlaneCalibration out;
  const Eigen::Isometry3d world_to_camera = camera_to_world.inverse();
  const Eigen::Vector3d centre = camera_to_world.translation();
  std::vector<double> heights;
  std::vector<int> groups;
  for (const HeightPixels &level : levels) {
    int n = 0;
    for (const Eigen::Vector2d &px : level.pixels) {
      const auto ray = camera.ray(px);
      if (!ray) continue;
      const Eigen::Vector3d d = camera_to_world.linear() * *ray;
      if (std::abs(d.z()) < 1e-9) continue;
      const double s = (level.height_mm - centre.z()) / d.z();
      if (!(s > 0)) continue;
      out.points.push_back(world_to_camera * (centre + s * d));
      groups.push_back(int(heights.size()));
      ++n;
    }
    if (n > 0) heights.push_back(level.height_mm);
  }
  if (heights.size() < 2)
    throw std::runtime_error("the plane from slabs needs the stripe on at least two heights");
  out.plane = fit_plane_ransac(out.points, groups);
  return out;
}

std::vector<HeightPixels> slab_level_pixels(const std::vector<std::vector<float>> &positions,
                                            ProfileGeometry geometry, const CameraModel &camera,
                                            const std::vector<CalibrationSlab> &slabs,
                                            const PolyCalibrationOptions &options) {
  std::vector<CalibrationProfile> profiles;
  for (const auto &p : positions) profiles.push_back(make_calibration_profile(p, {}, geometry, &camera));
  const LevelSegmentation seg = segment_levels(profiles, slabs, options);
  std::vector<HeightPixels> out;
  for (const SurfaceLevel &level : seg.levels) {
    HeightPixels h;
    h.height_mm = level.height_mm;
    for (const auto &fm : level.members)
      h.pixels.push_back(profile_sample_pixel(geometry, fm.second,
                                              positions[size_t(fm.first)][size_t(fm.second)]));
    out.push_back(std::move(h));
  }
  return out;
}

/* ---- world frame ------------------------------------------------------------------------ */

WorldFrame calibrate_world_frame(const WorldFrameInput &in) {
  WorldFrame out;
  const Eigen::Vector3d centre_board = board_centre(in.board);
  const Eigen::Vector3d floor_centre = in.floor_board_to_camera * centre_board;
  Eigen::Vector3d z = in.floor_board_to_camera.linear().col(2);
  if (z.dot(-floor_centre) < 0) z = -z; /* up: toward the camera */
  Eigen::Vector3d direction;
  if (in.motion_board_to_camera.size() >= 2) {
    std::vector<Eigen::Vector3d> centres;
    for (const auto &pose : in.motion_board_to_camera) centres.push_back(pose * centre_board);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto &c : centres) mean += c;
    mean /= double(centres.size());
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    for (const auto &c : centres) scatter += (c - mean) * (c - mean).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter);
    direction = eig.eigenvectors().col(2);
    if (direction.dot(centres.back() - centres.front()) < 0) direction = -direction;
    double ss = 0;
    for (const auto &c : centres) {
      const Eigen::Vector3d e = (c - mean) - direction * direction.dot(c - mean);
      ss += e.squaredNorm();
    }
    out.motion_rms_mm = std::sqrt(ss / double(centres.size()));
    out.motion_from_board = true;
    if (in.motion_travel_mm.size() == centres.size()) {
      const double given = in.motion_travel_mm.back() - in.motion_travel_mm.front();
      if (std::abs(given) > 1e-9)
        out.travel_scale = direction.dot(centres.back() - centres.front()) / given;
    }
  } else if (in.sheet_normal_camera) {
    direction = in.sheet_normal_camera->normalized();
    /* an upstream camera looks along the motion: its optical axis (camera z) goes with it */
    const double along_view = direction.z();
    if ((in.side == CameraSide::Upstream) != (along_view > 0)) direction = -direction;
  } else {
    throw std::runtime_error("the motion direction needs views of a board translated along the "
                             "conveyor, or the laser plane (sheet perpendicular to the motion)");
  }
  Eigen::Vector3d y = direction - direction.dot(z) * z;
  if (y.norm() < 1e-6) throw std::runtime_error("the motion direction is perpendicular to the belt");
  y.normalize();
  const Eigen::Vector3d x = y.cross(z);
  Eigen::Matrix3d r;
  r.row(0) = x.transpose();
  r.row(1) = y.transpose();
  r.row(2) = z.transpose();
  out.camera_to_world.linear() = r;
  out.camera_to_world.translation() = in.floor_board_centre_world - r * floor_centre;
  if (in.sheet_normal_camera) {
    const double c = std::abs(in.sheet_normal_camera->normalized().dot(direction));
    out.sheet_tilt_deg = std::acos(std::min(1.0, c)) * 180.0 / M_PI;
  }
  return out;
}

}  // namespace laser3d
