// SPDX-License-Identifier: LGPL-2.1-or-later
/* gst-laser3d: design calculator of a passive multi-camera stereo rig, 001 section 2
 * (eq. 1-6 and 10-16; eq. 7-9 for the gain of several baselines).
 *
 * Units: lengths in mm (the focal length f too), the pixel scaling m in px per mm of sensor
 * (m = 1 / pixel size), disparities in px, speeds in mm/s, times in s.
 *
 *   eq. 1-2   x_m = X / Z f m + x_0                      (projection; X = Z (x_m - x_0) / (f m))
 *   eq. 3     Z = BW f m / d                              (depth from the disparity d)
 *   eq. 4-5   dX/dx_m = Z / (f m)                         (lateral step per pixel)
 *   eq. 6     dZ/dd = Z^2 / (BW f m)                      (depth step per pixel of disparity)
 *   eq. 7-9   std(all pairs) = std(one pair) / sqrt(pairs) (Okutomi-Kanade, equal baselines)
 *   eq. 10    f = size_im Z / size_obj                    (the object fills the sensor)
 *   eq. 11    f_max = dZ/dd BW m (size_im / size_obj)^2   (eq. 10 into eq. 6; the document
 *                                                          prints it without the square, see
 *                                                          the seeds README)
 *   eq. 12    Z_opt = f_max size_obj / size_im
 *   eq. 13    CoC = A |S2 - S1| / S2 f / (S1 - f)
 *   eq. 14    A = f / F-stop
 *   eq. 15    -S1 / ((CoC/A)(1 - S1/f) - 1) <= S2 <= -S1 / ((CoC/A)(S1/f - 1) - 1)
 *   eq. 16    fps > v_max / (K d_min), the largest time offset 1 / fps
 */
#pragma once

#include <optional>
#include <utility>

namespace laser3d {

struct StereoDesign {
  double baseline_mm = 75;           /* BW_x (001: 7.5 cm) */
  double focal_mm = 2.91;            /* f (001's chosen lens) */
  double pixel_um = 1.4;             /* 1 / m (001: m = 1 / 1.4 um) */
  double sensor_size_um = 2738.4;    /* size_im: the sensor height (001) */
  double object_mm = 216;            /* size_obj: the head (001: 21.6 cm) */
  double distance_mm = 400;          /* Z */
  double depth_step_mm = 0.2;        /* dZ/dd wanted (001: 0.2 mm) */
  double f_number = 2.72;            /* F-stop (001's lens) */
  double coc_um = 1.4;               /* acceptable circle of confusion: one pixel */
  double focus_mm = 400;             /* S1 */
  double speed_mm_s = 12600;         /* v_max (001: 12.6 m/s) */
  double min_spacing_mm = 0.2;       /* d_min (001: the depth resolution) */
  double tracking_k = 1;             /* K */
  int pairs = 4;                     /* baseline pairs (the '+': 4) */

  double pixels_per_mm() const { return 1000.0 / pixel_um; } /* m */
  double focal_px() const { return focal_mm * pixels_per_mm(); } /* f m */
};

/* eq. 3 */
double disparity_px(const StereoDesign &d, double depth_mm);
double depth_from_disparity_mm(const StereoDesign &d, double disparity_px);
/* eq. 4-5 */
double lateral_step_mm(const StereoDesign &d, double depth_mm);
/* eq. 6 */
double depth_step_mm(const StereoDesign &d, double depth_mm);
/* eq. 9: the factor by which `pairs` equal baselines shrink the standard deviation */
double multi_baseline_gain(int pairs);
/* eq. 10 */
double filling_focal_mm(const StereoDesign &d, double depth_mm);
/* eq. 11 (with the square) and eq. 12 */
double max_focal_mm(const StereoDesign &d);
double optimal_distance_mm(const StereoDesign &d);
/* eq. 13-14: the circle of confusion (mm) of an object at s2 with focus at s1 */
double circle_of_confusion_mm(const StereoDesign &d, double s2_mm);
/* eq. 15: the object distances whose circle of confusion stays below coc_um; nullopt for the
 * far bound when it is infinite (focus at or beyond the hyperfocal distance) */
std::pair<double, std::optional<double>> depth_of_field_mm(const StereoDesign &d);
/* eq. 16 */
double min_frame_rate_hz(const StereoDesign &d);
double max_time_offset_s(const StereoDesign &d);
/* how far a point moving at speed_mm_s travels during a capture skew (the error eq. 16 bounds) */
double motion_during_mm(const StereoDesign &d, double skew_s);

}  // namespace laser3d
