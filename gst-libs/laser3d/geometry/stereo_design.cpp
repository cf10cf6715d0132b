// SPDX-License-Identifier: LGPL-2.1-or-later
#include "stereo_design.h"

#include <cmath>

namespace laser3d {

double disparity_px(const StereoDesign &d, double depth_mm) { return d.baseline_mm * d.focal_px() / depth_mm; }

double depth_from_disparity_mm(const StereoDesign &d, double disparity) {
  return d.baseline_mm * d.focal_px() / disparity;
}

double lateral_step_mm(const StereoDesign &d, double depth_mm) { return depth_mm / d.focal_px(); }

double depth_step_mm(const StereoDesign &d, double depth_mm) {
  return depth_mm * depth_mm / (d.baseline_mm * d.focal_px());
}

double multi_baseline_gain(int pairs) { return std::sqrt(double(pairs)); }

double filling_focal_mm(const StereoDesign &d, double depth_mm) {
  return d.sensor_size_um * 1e-3 * depth_mm / d.object_mm;
}

double max_focal_mm(const StereoDesign &d) {
  const double ratio = d.sensor_size_um * 1e-3 / d.object_mm;
  return d.depth_step_mm * d.baseline_mm * d.pixels_per_mm() * ratio * ratio;
}

double optimal_distance_mm(const StereoDesign &d) {
  return max_focal_mm(d) * d.object_mm / (d.sensor_size_um * 1e-3);
}

double circle_of_confusion_mm(const StereoDesign &d, double s2_mm) {
  const double aperture = d.focal_mm / d.f_number; /* eq. 14 */
  return aperture * std::abs(s2_mm - d.focus_mm) / s2_mm * d.focal_mm / (d.focus_mm - d.focal_mm);
}

std::pair<double, std::optional<double>> depth_of_field_mm(const StereoDesign &d) {
  const double aperture = d.focal_mm / d.f_number;
  const double c = d.coc_um * 1e-3 / aperture, s1 = d.focus_mm, f = d.focal_mm;
  const double near = -s1 / (c * (1 - s1 / f) - 1);
  const double far_denominator = c * (s1 / f - 1) - 1;
  std::optional<double> far;
  if (far_denominator < 0) far = -s1 / far_denominator;
  return {near, far};
}

double min_frame_rate_hz(const StereoDesign &d) { return d.speed_mm_s / (d.tracking_k * d.min_spacing_mm); }

double max_time_offset_s(const StereoDesign &d) { return 1.0 / min_frame_rate_hz(d); }

double motion_during_mm(const StereoDesign &d, double skew_s) { return d.speed_mm_s * skew_s; }

}  // namespace laser3d
