// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "pipe_fit_structure.h"

#include "gst_util.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace laser3d {

namespace {

void set_double_array(GstStructure *s, const char *field, const double *values, size_t count) {
  set_structure_doubles(s, field, values, count);
}

/* Lenient: a message from an older sender without the field reads as empty. */
std::vector<double> get_double_array(const GstStructure *s, const char *field) {
  std::vector<double> out;
  if (!get_structure_doubles(s, field, &out)) out.clear();
  return out;
}

void set_sectors(GstStructure *s, const char *field, const std::vector<AngularSector> &sectors) {
  std::vector<double> flat;
  for (const AngularSector &a : sectors) {
    flat.push_back(a.start_deg);
    flat.push_back(a.end_deg);
  }
  set_double_array(s, field, flat.data(), flat.size());
}

void set_regression(GstStructure *s, const TrigRegression &t, const char *mean, const char *cos,
                    const char *sin, const char *sigma) {
  if (!t.valid) return;
  gst_structure_set(s, mean, G_TYPE_DOUBLE, t.mean, sigma, G_TYPE_DOUBLE, t.sigma_est, nullptr);
  set_double_array(s, cos, t.cos.data(), 4);
  set_double_array(s, sin, t.sin.data(), 4);
}

bool get_regression(const GstStructure *s, TrigRegression *t, const char *mean, const char *cos,
                    const char *sin, const char *sigma) {
  if (!gst_structure_get_double(s, mean, &t->mean) ||
      !gst_structure_get_double(s, sigma, &t->sigma_est))
    return false;
  const std::vector<double> c = get_double_array(s, cos), n = get_double_array(s, sin);
  if (c.size() != 4 || n.size() != 4) return false;
  std::copy(c.begin(), c.end(), t->cos.begin());
  std::copy(n.begin(), n.end(), t->sin.begin());
  t->valid = true;
  return true;
}

}  // namespace

void pipe_fit_to_structure(const PipeFit &f, GstStructure *s) {
  namespace k = pipe_fit_field;
  gst_structure_set(s, k::kValid, G_TYPE_BOOLEAN, gboolean(f.valid), k::kReason, G_TYPE_STRING,
                    f.reason.c_str(), k::kShape, G_TYPE_STRING, to_string(f.shape), k::kRings,
                    G_TYPE_INT, f.rings, k::kPoints, G_TYPE_INT, f.points, k::kInliers,
                    G_TYPE_INT, f.inliers, k::kSamples, G_TYPE_INT, f.samples, nullptr);
  if (f.valid) {
    gst_structure_set(
        s, k::kDiameter, G_TYPE_DOUBLE, f.diameter_mm(), k::kDiameterError, G_TYPE_DOUBLE,
        2 * f.radius_error_mm, k::kRadius, G_TYPE_DOUBLE, f.radius_mm, k::kRadiusError,
        G_TYPE_DOUBLE, f.radius_error_mm, k::kCenterX, G_TYPE_DOUBLE, f.center_x_mm, k::kCenterY,
        G_TYPE_DOUBLE, f.center_y_mm, k::kRingDepth, G_TYPE_DOUBLE, f.ring_depth_mm, k::kAxisX,
        G_TYPE_DOUBLE, f.axis_x_mm, k::kAxisY, G_TYPE_DOUBLE, f.axis_y_mm, k::kTiltX,
        G_TYPE_DOUBLE, f.tilt_x_deg, k::kTiltY, G_TYPE_DOUBLE, f.tilt_y_deg, k::kTilt,
        G_TYPE_DOUBLE, f.tilt_deg, k::kTiltError, G_TYPE_DOUBLE, f.tilt_error_deg, k::kRms,
        G_TYPE_DOUBLE, f.rms_mm, k::kSigma, G_TYPE_DOUBLE, f.sigma_mm, k::kOvality,
        G_TYPE_DOUBLE, f.ovality, k::kDiameterMax, G_TYPE_DOUBLE, f.diameter_max_mm,
        k::kDiameterMin, G_TYPE_DOUBLE, f.diameter_min_mm, k::kNominalDiameter, G_TYPE_DOUBLE,
        f.nominal_diameter_mm, k::kOvalityAngle, G_TYPE_DOUBLE, f.ovality_angle_deg,
        k::kOvalityError, G_TYPE_DOUBLE, f.ovality_error, k::kOvalityValid, G_TYPE_BOOLEAN,
        gboolean(f.ovality_valid), k::kOvalEvidence, G_TYPE_DOUBLE, f.oval_evidence,
        k::kDeepestDeviation, G_TYPE_DOUBLE, f.deepest_deviation_mm, k::kDeepestAngle,
        G_TYPE_DOUBLE, f.deepest_angle_deg, k::kDeepestIndex, G_TYPE_INT, f.deepest_index,
        nullptr);
    set_regression(s, f.fourier_mm, k::kFourierMean, k::kFourierCos, k::kFourierSin,
                   k::kFourierSigma);
    set_regression(s, f.fourier_px, k::kFourierMeanPx, k::kFourierCosPx, k::kFourierSinPx,
                   k::kFourierSigmaPx);
  }
  GBytes *bytes = g_bytes_new(f.deviation_mm.data(), f.deviation_mm.size() * sizeof(float));
  gst_structure_set(s, k::kDeviations, G_TYPE_BYTES, bytes, nullptr);
  g_bytes_unref(bytes);
  set_sectors(s, k::kOutlierSectors, f.outlier_sectors);
  set_sectors(s, k::kGapSectors, f.gap_sectors);
}

void pipe_fit_set_times(GstStructure *s, GstClockTime pts, GstClockTime stream_time,
                        GstClockTime running_time, GstClockTime duration) {
  namespace k = pipe_fit_field;
  gst_structure_set(s, k::kTimestamp, G_TYPE_UINT64, guint64(pts), k::kStreamTime,
                    G_TYPE_UINT64, guint64(stream_time), k::kRunningTime, G_TYPE_UINT64,
                    guint64(running_time), k::kDuration, G_TYPE_UINT64, guint64(duration),
                    nullptr);
}

std::optional<PipeFit> pipe_fit_from_structure(const GstStructure *s) {
  namespace k = pipe_fit_field;
  if (!s) return std::nullopt;
  PipeFit f;
  gboolean valid = FALSE;
  if (!gst_structure_get_boolean(s, k::kValid, &valid)) return std::nullopt;
  f.valid = valid;
  if (const char *reason = gst_structure_get_string(s, k::kReason)) f.reason = reason;
  const char *shape = gst_structure_get_string(s, k::kShape);
  f.shape = shape && std::string(shape) == "oval" ? PipeShape::Oval : PipeShape::Round;
  gst_structure_get_int(s, k::kRings, &f.rings);
  gst_structure_get_int(s, k::kPoints, &f.points);
  gst_structure_get_int(s, k::kInliers, &f.inliers);
  gst_structure_get_int(s, k::kSamples, &f.samples);
  if (f.valid) {
    const std::pair<const char *, double *> doubles[] = {
        {k::kRadius, &f.radius_mm},
        {k::kRadiusError, &f.radius_error_mm},
        {k::kCenterX, &f.center_x_mm},
        {k::kCenterY, &f.center_y_mm},
        {k::kRingDepth, &f.ring_depth_mm},
        {k::kAxisX, &f.axis_x_mm},
        {k::kAxisY, &f.axis_y_mm},
        {k::kTiltX, &f.tilt_x_deg},
        {k::kTiltY, &f.tilt_y_deg},
        {k::kTilt, &f.tilt_deg},
        {k::kTiltError, &f.tilt_error_deg},
        {k::kRms, &f.rms_mm},
        {k::kSigma, &f.sigma_mm},
        {k::kOvality, &f.ovality},
        {k::kDiameterMax, &f.diameter_max_mm},
        {k::kDiameterMin, &f.diameter_min_mm},
        {k::kNominalDiameter, &f.nominal_diameter_mm},
        {k::kOvalityAngle, &f.ovality_angle_deg},
        {k::kDeepestDeviation, &f.deepest_deviation_mm},
        {k::kDeepestAngle, &f.deepest_angle_deg},
    };
    for (const auto &d : doubles)
      if (!gst_structure_get_double(s, d.first, d.second)) return std::nullopt;
    /* added in issue 13: optional, so that messages recorded before still read (ovality then
     * not flagged valid) */
    gboolean ovality_valid = FALSE;
    gst_structure_get_boolean(s, k::kOvalityValid, &ovality_valid);
    f.ovality_valid = ovality_valid;
    gst_structure_get_double(s, k::kOvalityError, &f.ovality_error);
    gst_structure_get_double(s, k::kOvalEvidence, &f.oval_evidence);
    gst_structure_get_int(s, k::kDeepestIndex, &f.deepest_index);
    get_regression(s, &f.fourier_mm, k::kFourierMean, k::kFourierCos, k::kFourierSin,
                   k::kFourierSigma);
    get_regression(s, &f.fourier_px, k::kFourierMeanPx, k::kFourierCosPx, k::kFourierSinPx,
                   k::kFourierSigmaPx);
  }
  const GValue *dev = gst_structure_get_value(s, k::kDeviations);
  if (dev && G_VALUE_HOLDS(dev, G_TYPE_BYTES)) {
    GBytes *bytes = static_cast<GBytes *>(g_value_get_boxed(dev));
    gsize size = 0;
    const float *data = bytes ? static_cast<const float *>(g_bytes_get_data(bytes, &size)) : nullptr;
    if (data) f.deviation_mm.assign(data, data + size / sizeof(float));
  }
  for (const auto &field : {std::make_pair(k::kOutlierSectors, &f.outlier_sectors),
                            std::make_pair(k::kGapSectors, &f.gap_sectors)}) {
    const std::vector<double> flat = get_double_array(s, field.first);
    for (size_t i = 0; i + 1 < flat.size(); i += 2) field.second->push_back({flat[i], flat[i + 1], 0});
  }
  return f;
}

void pipe_fit_set_position(GstStructure *s, double travel_mm) {
  namespace k = pipe_fit_field;
  gboolean valid = FALSE;
  double depth = 0;
  const bool known = gst_structure_get_boolean(s, k::kValid, &valid) && valid &&
                     gst_structure_get_double(s, k::kRingDepth, &depth) && std::isfinite(depth);
  gst_structure_set(s, k::kTravel, G_TYPE_DOUBLE, travel_mm, k::kChainage, G_TYPE_DOUBLE,
                    known ? travel_mm + depth : std::nan(""), nullptr);
}

}  // namespace laser3d
