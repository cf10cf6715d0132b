// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: the stages of calibrate_polynomial (line_calibration.h, 000 section 3.1), each a
 * function of its inputs, in the order the calibration runs them. Internal to the library and
 * its unit tests (tests/unit/test_line_calibration.cpp).
 *
 *   1. fit_height_polynomial   eq. 1: Z = f(x_offset) over every sample, levels weighted equally
 *   2. x_direction             the sign of world x along the image line (handedness)
 *   3. slab_extents            the known x extent of every slab height
 *   4. slab_edges              the slab ends seen in each frame, at their known x
 *   5. reference_line          eq. 2: x0 and the reference along position, ratio per level
 *   6. ratio_polynomial        eq. 3: ratio(x_offset) through the ratio's linearity in Z
 *   7. level_reports           residuals per level
 */
#pragma once

#include "line_calibration.h"

#include <map>
#include <optional>
#include <utility>
#include <vector>

namespace laser3d::line_calibration_stages {

/* x_offset of (along, across) from the belt line of the segmentation. */
double x_offset(const LevelSegmentation &seg, const Eigen::Vector2d &along_across);

/* 1. Coefficients of eq. 1 and the range of x_offset the fit saw. */
struct HeightPolynomial {
  std::vector<double> coefficients;
  std::pair<double, double> x_offset_range;
};
HeightPolynomial fit_height_polynomial(const std::vector<CalibrationProfile> &profiles,
                                       const LevelSegmentation &seg, int degree);

/* 2. +1 or -1: the direction of world x along increasing `along`, from the sign of dZ/dx_offset
 * (image right x down = viewing direction; docs/calibration.md). */
double x_direction(const std::vector<double> &height_mm, ProfileGeometry geometry, CameraSide side);

/* 3. height -> (x_min, x_max); throws std::runtime_error when one height has two extents. */
std::map<double, std::pair<double, double>> slab_extents(const std::vector<CalibrationSlab> &slabs);

/* 4. A slab end: its along position (at half the stripe's median strength) and known x. */
struct Edge {
  double along, x;
};
/* Per level (belt = 0, no edges), the ends of its leftmost and rightmost runs in every frame,
 * except those at the profile border. */
std::vector<std::vector<Edge>> slab_edges(
    const std::vector<CalibrationProfile> &profiles, const LevelSegmentation &seg,
    const std::map<double, std::pair<double, double>> &extents, double x_direction);
/* The levels whose ends span >= 10 px along the line (both ends seen). */
std::vector<int> levels_with_both_ends(const std::vector<std::vector<Edge>> &edges);

/* 5. x = x0 + B_l (along - u0) per level l: with u0 given, one least-squares problem in
 * (x0, B_1..B_L); without, a line per level then A = x0 - u0 B over the levels (one level: u0
 * at the image centre). `ratio` holds B_l per level (NaN for unused ones). */
struct ReferenceLine {
  double x0 = 0, reference_along_px = 0;
  std::vector<double> ratio;
};
ReferenceLine reference_line(const std::vector<std::vector<Edge>> &edges,
                             const std::vector<int> &used_levels,
                             std::optional<double> reference_along_px, ProfileGeometry geometry,
                             int image_width, int image_height);

/* 6. eq. 3: the measured ratios fitted as ratio = a + b Z against the slab heights, so that
 * ratio(x_offset) = a + b Z(x_offset) has the degree of eq. 1 (extrapolating to the belt). */
std::vector<double> ratio_polynomial(const LevelSegmentation &seg,
                                     const std::vector<int> &used_levels,
                                     const ReferenceLine &line,
                                     const std::vector<std::vector<Edge>> &edges,
                                     const std::vector<double> &height_mm);

/* 7. Residuals of eq. 1 per level and of eq. 2-3 at its edges; fills out->levels and the RMS. */
void level_reports(const std::vector<CalibrationProfile> &profiles, const LevelSegmentation &seg,
                   const std::vector<std::vector<Edge>> &edges, const ReferenceLine &line,
                   PolyCalibration *out);

}  // namespace laser3d::line_calibration_stages
