// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "pipe_report.h"

#include <laser3d/calibration/false_colour.h>
#include <laser3d/core/atomic_file.h>
#include <laser3d/core/calib_error.h>

#include <glib.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <sstream>

namespace laser3d::report {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
/* a defect needs this many map cells: one stray point is not a dent */
constexpr int kMinDefectCells = 3;

double wrap360(double deg) {
  const double w = std::fmod(deg, 360.0);
  return w < 0 ? w + 360.0 : w;
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

/* ring order along the pipe */
double ring_position(const RingRecord &r) {
  return std::isfinite(r.chainage_mm) ? r.chainage_mm : r.travel_mm;
}

}  // namespace

double clock_from_angle(double angle_deg) { return wrap360(angle_deg + 90.0); }

std::string clock_text(double clock_deg) {
  int minutes = int(std::lround(wrap360(clock_deg) / 360.0 * 720.0)) % 720; /* 12 h x 60 */
  int hours = minutes / 60;
  minutes %= 60;
  if (hours == 0) hours = 12;
  char text[16];
  std::snprintf(text, sizeof text, "%d:%02d", hours, minutes);
  return text;
}

RingRecord ring_from_cloud(const PipeFit &fit, double travel_mm, double chainage_mm,
                           const CloudPoint *points, size_t count, int angle_bins) {
  RingRecord r;
  r.travel_mm = travel_mm;
  r.chainage_mm = chainage_mm;
  r.valid = fit.valid;
  r.reason = fit.reason;
  const size_t bins = size_t(std::max(1, angle_bins));
  r.bin_deviation.assign(bins, kNaN);
  r.bin_angle.assign(bins, kNaN);
  r.bin_chainage.assign(bins, kNaN);
  if (!fit.valid) return r;
  r.diameter_mm = fit.diameter_mm();
  r.diameter_error_mm = 2 * fit.radius_error_mm;
  r.rms_mm = fit.rms_mm;
  r.ovality = fit.ovality;
  r.ovality_angle_deg = fit.ovality_angle_deg;
  r.diameter_max_mm = fit.diameter_max_mm;
  r.diameter_min_mm = fit.diameter_min_mm;
  r.deepest_deviation_mm = fit.deepest_deviation_mm;
  r.deepest_angle_deg = wrap360(fit.deepest_angle_deg);
  std::vector<double> r2_sum(bins, 0.0);
  std::vector<int> r2_n(bins, 0);
  const size_t n = std::min(count, fit.deviation_mm.size());
  for (size_t j = 0; j < n; ++j) {
    const CloudPoint &p = points[j];
    const float e = fit.deviation_mm[j];
    if (!std::isfinite(p.x) || !std::isfinite(e)) continue;
    const double dx = p.x - fit.center_x_mm, dy = p.y - fit.center_y_mm;
    const double angle = wrap360(std::atan2(dy, dx) * 180.0 / kPi);
    if (!std::isfinite(angle)) continue; /* a fit without a finite centre: no bin */
    const size_t b = std::min(bins - 1, size_t(angle / 360.0 * double(bins)));
    r2_sum[b] += dx * dx + dy * dy;
    r2_n[b]++;
    if (!(std::abs(e) <= std::abs(r.bin_deviation[b]))) { /* NaN compares false: first wins */
      r.bin_deviation[b] = e;
      r.bin_angle[b] = float(angle);
      r.bin_chainage[b] = float(travel_mm + p.z);
    }
  }
  /* the area of the measured section: bins without a point take the mean of the others */
  double mean_r2 = 0;
  int covered = 0;
  for (size_t b = 0; b < bins; ++b)
    if (r2_n[b]) {
      mean_r2 += r2_sum[b] / r2_n[b];
      ++covered;
    }
  if (covered >= int(bins) / 2) r.area_mm2 = kPi * mean_r2 / covered;
  return r;
}

namespace {

/* Connected cells of |deviation| > threshold of one sign on the (ring x angle bin) grid, 8-
 * connected, wrapping around the angle. */
std::vector<Defect> find_defects(const std::vector<RingRecord> &rings, double threshold, int bins) {
  const int nr = int(rings.size());
  std::vector<int> label(size_t(nr) * size_t(bins), -1);
  auto dev = [&](int i, int b) { return rings[size_t(i)].bin_deviation[size_t(b)]; };
  auto sign_of = [&](int i, int b) {
    const float e = dev(i, b);
    return e < -threshold ? -1 : (e > threshold ? 1 : 0);
  };
  std::vector<Defect> out;
  for (int i0 = 0; i0 < nr; ++i0)
    for (int b0 = 0; b0 < bins; ++b0) {
      const int sign = sign_of(i0, b0);
      if (sign == 0 || label[size_t(i0) * size_t(bins) + size_t(b0)] >= 0) continue;
      std::vector<std::pair<int, int>> stack{{i0, b0}}, cells;
      label[size_t(i0) * size_t(bins) + size_t(b0)] = int(out.size());
      while (!stack.empty()) {
        const auto [i, b] = stack.back();
        stack.pop_back();
        cells.push_back({i, b});
        for (int di = -1; di <= 1; ++di)
          for (int db = -1; db <= 1; ++db) {
            const int j = i + di, c = (b + db + bins) % bins;
            if (j < 0 || j >= nr || sign_of(j, c) != sign) continue;
            int &l = label[size_t(j) * size_t(bins) + size_t(c)];
            if (l >= 0) continue;
            l = int(out.size());
            stack.push_back({j, c});
          }
      }
      Defect d;
      d.kind = sign < 0 ? "intrusion" : "expansion";
      d.start_mm = HUGE_VAL;
      d.end_mm = -HUGE_VAL;
      int first = nr, last = -1;
      std::vector<int> used(size_t(bins), 0);
      for (const auto &[i, b] : cells) {
        const RingRecord &r = rings[size_t(i)];
        const double e = r.bin_deviation[size_t(b)], s = r.bin_chainage[size_t(b)];
        d.start_mm = std::min(d.start_mm, s);
        d.end_mm = std::max(d.end_mm, s);
        first = std::min(first, i);
        last = std::max(last, i);
        used[size_t(b)] = 1;
        if (std::abs(e) > d.depth_mm) {
          d.depth_mm = std::abs(e);
          d.deviation_mm = e;
          d.angle_deg = r.bin_angle[size_t(b)];
          d.chainage_mm = s;
        }
      }
      d.length_mm = d.end_mm - d.start_mm;
      d.clock_deg = clock_from_angle(d.angle_deg);
      d.width_deg = 360.0 * std::accumulate(used.begin(), used.end(), 0) / bins;
      d.rings = last - first + 1;
      out.push_back(d); /* the label index: kept even when too small, dropped below */
      if (int(cells.size()) < kMinDefectCells) out.back().rings = 0;
    }
  std::vector<Defect> kept;
  for (const Defect &d : out)
    if (d.rings > 0) kept.push_back(d);
  std::sort(kept.begin(), kept.end(),
            [](const Defect &a, const Defect &b) { return a.chainage_mm < b.chainage_mm; });
  for (size_t k = 0; k < kept.size(); ++k) kept[k].id = int(k) + 1;
  return kept;
}

}  // namespace

Report build_report(std::vector<RingRecord> rings, const Settings &settings) {
  Report rep;
  std::stable_sort(rings.begin(), rings.end(), [](const RingRecord &a, const RingRecord &b) {
    return ring_position(a) < ring_position(b);
  });
  std::vector<double> diameters;
  for (const RingRecord &r : rings)
    if (r.valid && std::isfinite(r.diameter_mm)) diameters.push_back(r.diameter_mm);
  rep.nominal_diameter_mm =
      settings.nominal_diameter_mm > 0 ? settings.nominal_diameter_mm : median(diameters);
  const double nominal_area = kPi * rep.nominal_diameter_mm * rep.nominal_diameter_mm / 4;
  std::vector<double> magnitudes;
  for (RingRecord &r : rings) {
    if (r.valid && std::isfinite(r.area_mm2) && nominal_area > 0)
      r.capacity_loss_pct = 100.0 * (nominal_area - r.area_mm2) / nominal_area;
    for (float e : r.bin_deviation)
      if (std::isfinite(e)) magnitudes.push_back(std::abs(e));
  }
  /* auto colour range: the 99.5th percentile of |deviation|, at least twice the threshold */
  double range = settings.map_range_mm;
  if (!(range > 0)) {
    double p = 0;
    if (!magnitudes.empty()) {
      const size_t k = std::min(magnitudes.size() - 1, size_t(0.995 * double(magnitudes.size())));
      std::nth_element(magnitudes.begin(), magnitudes.begin() + long(k), magnitudes.end());
      p = magnitudes[k];
    }
    range = std::max(2 * settings.threshold_mm, p);
  }
  rep.map_range_mm = range;
  rep.defects = find_defects(rings, settings.threshold_mm, settings.angle_bins);
  rep.rings = std::move(rings);
  return rep;
}

}  // namespace laser3d::report
