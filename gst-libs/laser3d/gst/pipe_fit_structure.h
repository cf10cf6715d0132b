// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: the `pipe-fit` structure, conetriangulate's element message and the content of
 * its laser3d::kPipeFitMeta buffer meta: a geometry/pipe_fit.h PipeFit as GstStructure fields
 * (docs/elements/conetriangulate.md lists them with types and units). Keep the field names
 * stable: profileplot and host tools read them.
 */
#pragma once

#include <gst/gst.h>

#include <laser3d/geometry/pipe_fit.h>

#include <optional>

namespace laser3d {

/* Field names of the `pipe-fit` structure (element message name and meta content).
 * Types and units:                                                                          */
namespace pipe_fit_field {
inline constexpr const char *kMessageName = "pipe-fit";
/* guint64 ns: the cloud buffer's PTS (GST_CLOCK_TIME_NONE if it has none), its stream time,
 * running time (as the `level` element posts them) and duration. */
inline constexpr const char *kTimestamp = "timestamp";
inline constexpr const char *kStreamTime = "stream-time";
inline constexpr const char *kRunningTime = "running-time";
inline constexpr const char *kDuration = "duration";
/* boolean: a fit was obtained; when FALSE only the timestamps, counts, gap/outlier data and
 * `reason` are meaningful. */
inline constexpr const char *kValid = "valid";
inline constexpr const char *kReason = "reason";       /* string, "" when valid */
inline constexpr const char *kShape = "shape";         /* string: the model kept, "round" or "oval" */
inline constexpr const char *kRings = "rings";         /* int: rings in the fit window */
inline constexpr const char *kPoints = "points";       /* int: finite points used (all rings) */
inline constexpr const char *kInliers = "inliers";     /* int: points with Tukey weight > 0 */
inline constexpr const char *kSamples = "samples";     /* int: samples of the current ring */
/* double mm: the wall: diameter 2R and its 1-sigma uncertainty (residual scale x Jacobian). */
inline constexpr const char *kDiameter = "diameter";
inline constexpr const char *kDiameterError = "diameter-error";
inline constexpr const char *kRadius = "radius";
inline constexpr const char *kRadiusError = "radius-error";
/* double mm: the fitted axis at the ring's depth `ring-depth` (z_0, median depth of the points):
 * the centre of the wall in the camera's X-Y cross-section (what profileplot draws). */
inline constexpr const char *kCenterX = "center-x";
inline constexpr const char *kCenterY = "center-y";
inline constexpr const char *kRingDepth = "ring-depth";
/* double mm: where the axis crosses the camera plane z = 0 (camera frame). The camera centre
 * sits at (-axis-x, -axis-y) from the pipe axis: the sensor's offset in the pipe. */
inline constexpr const char *kAxisX = "axis-x";
inline constexpr const char *kAxisY = "axis-y";
/* double deg: axis direction R_y(tilt-y) R_x(tilt-x) e_z (tilt-x turns the axis about the camera
 * x axis, towards -y; tilt-y about y, towards +x); `tilt` = angle between the pipe axis and the
 * optical axis, `tilt-error` its 1-sigma uncertainty. */
inline constexpr const char *kTiltX = "tilt-x";
inline constexpr const char *kTiltY = "tilt-y";
inline constexpr const char *kTilt = "tilt";
inline constexpr const char *kTiltError = "tilt-error";
/* double mm: RMS of the current ring's inlier deviations; robust scale 1.4826 MAD. */
inline constexpr const char *kRms = "rms";
inline constexpr const char *kSigma = "sigma";
/* double: ovality (Dmax - Dmin) / Dnominal as a fraction (x 100 for percent); double mm:
 * Dmax, Dmin, the Dnominal used; double deg: direction of Dmax around the axis. */
inline constexpr const char *kOvality = "ovality";
inline constexpr const char *kDiameterMax = "diameter-max";
inline constexpr const char *kDiameterMin = "diameter-min";
inline constexpr const char *kNominalDiameter = "nominal-diameter";
inline constexpr const char *kOvalityAngle = "ovality-angle";
/* double: 1-sigma uncertainty of `ovality` (fraction); boolean: FALSE when the ovality cannot be
 * trusted (uncertainty above 0.001, or the ring covers less than 300 deg around the axis); double:
 * the evidence for the oval wall model, BIC(round) - BIC(oval) (0 unless pipe-shape=auto).
 * Optional when read (pipe_fit_from_structure): messages recorded before issue 13 lack them. */
inline constexpr const char *kOvalityError = "ovality-error";
inline constexpr const char *kOvalityValid = "ovality-valid";
inline constexpr const char *kOvalEvidence = "oval-evidence";
/* 002 III.D.1 regression of R_c(theta) (mm) and r_c(theta) (px): mean a_0 (double),
 * cosine/sine coefficients a_1..a_4, b_1..b_4 (GstValueArray of 4 doubles), sigma_est
 * (double). `fourier-*-px` only when the profile radii are known (always for conetriangulate). */
inline constexpr const char *kFourierMean = "fourier-mean";
inline constexpr const char *kFourierCos = "fourier-cos";
inline constexpr const char *kFourierSin = "fourier-sin";
inline constexpr const char *kFourierSigma = "fourier-sigma";
inline constexpr const char *kFourierMeanPx = "fourier-mean-px";
inline constexpr const char *kFourierCosPx = "fourier-cos-px";
inline constexpr const char *kFourierSinPx = "fourier-sin-px";
inline constexpr const char *kFourierSigmaPx = "fourier-sigma-px";
/* The most inward point after a 5-sample running median of the deviations: double mm (<= 0
 * when anything lies inside the wall), double deg (angle around the fitted axis, measured from
 * the camera x axis towards y: the image convention of the polar grid), int sample index. */
inline constexpr const char *kDeepestDeviation = "deepest-deviation";
inline constexpr const char *kDeepestAngle = "deepest-angle";
inline constexpr const char *kDeepestIndex = "deepest-index";
/* GBytes: one little-endian float32 per sample of the current ring (= per cloud point), the
 * deviation e_i in mm (negative inward), NaN where the sample has no point. */
inline constexpr const char *kDeviations = "deviations";
/* GstValueArray of doubles, flat pairs (start, end, start, end, ...), deg in [0, 360): polar
 * angles of the first and last sample of each run of >= 3 rejected samples / of >= 3 samples
 * without a point; a run goes from start to end with increasing angle and may wrap past 360. */
inline constexpr const char *kOutlierSectors = "outlier-sectors";
inline constexpr const char *kGapSectors = "gap-sectors";
/* Position along the pipe (conetriangulate's position-source, speed, mm-per-offset, start-time;
 * scan_travel.h): double mm, `travel` = how far the sensor has moved since the start (NaN when
 * the source has nothing for the buffer: timestamp source and no PTS); `chainage` = travel +
 * ring-depth, the axial position of the lit ring itself (NaN when either is unknown, e.g. no
 * valid fit). */
inline constexpr const char *kTravel = "travel";
inline constexpr const char *kChainage = "chainage";
}  // namespace pipe_fit_field

/* Sets `travel` and `chainage` (= travel + ring-depth when the structure holds a valid fit with a
 * ring depth, else NaN). */
void pipe_fit_set_position(GstStructure *s, double travel_mm);

/* Writes every field listed in pipe_fit_field (except the timestamps) into `s`. */
void pipe_fit_to_structure(const PipeFit &fit, GstStructure *s);
/* Sets the timestamp fields (ns; GST_CLOCK_TIME_NONE where unknown). */
void pipe_fit_set_times(GstStructure *s, GstClockTime pts, GstClockTime stream_time,
                        GstClockTime running_time, GstClockTime duration);
/* Reads the fields back (host tools, tests); nullopt when the structure is not a pipe fit.
 * Sectors, Fourier terms and deviations are read too. */
std::optional<PipeFit> pipe_fit_from_structure(const GstStructure *s);

}  // namespace laser3d
