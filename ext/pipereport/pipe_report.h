// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* pipereport's run report: what a pipe-inspection engineer hands on after a run (ASTM F3080
 * laser profiling: diameter, ovality, capacity and deflection along the pipe; the layout of
 * commercial sewer/water-main laser-profiling reports). Nothing here knows GStreamer pads: the
 * element turns each conetriangulate cloud + pipe-fit meta into a RingRecord (ring_from_cloud)
 * and calls write_report() at EOS. docs/elements/pipereport.md documents every figure.
 *
 * Angles: `angle` = the pipe-fit convention, around the fitted axis from the camera x axis
 * toward y (deg, [0, 360)); `clock` = the clock position looking forward along the pipe with
 * 12 o'clock at the camera's up (-y): clock_deg = angle + 90 (mod 360), 3 o'clock = +x.
 */
#pragma once

#include <laser3d/core/records.h>
#include <laser3d/geometry/pipe_fit.h>

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace laser3d::report {

struct RingRecord {
  uint64_t index = 0;             /* ring number in the run (0 = first buffer) */
  uint64_t pts_ns = UINT64_MAX;   /* GST_CLOCK_TIME_NONE when unknown */
  double travel_mm = NAN, chainage_mm = NAN;
  bool valid = false;
  std::string reason;             /* why not valid */
  double diameter_mm = NAN, diameter_error_mm = NAN, rms_mm = NAN;
  double ovality = NAN, ovality_angle_deg = NAN, diameter_max_mm = NAN, diameter_min_mm = NAN;
  double deepest_deviation_mm = NAN, deepest_angle_deg = NAN;
  double area_mm2 = NAN;          /* cross-section: pi x mean over the angle bins of r^2 */
  double capacity_loss_pct = NAN; /* set by finish_rings() */
  /* per angle bin (bins of 360/N deg from angle 0): the sample of largest |deviation|: its
   * deviation from the fitted wall (mm, negative inward), angle (deg) and chainage (travel + z:
   * the wall point's own position along the pipe); NaN where the bin has no point */
  std::vector<float> bin_deviation, bin_angle, bin_chainage;
};

/* One ring from conetriangulate's organised cloud and its pipe fit (deviation per point). */
RingRecord ring_from_cloud(const PipeFit &fit, double travel_mm, double chainage_mm,
                           const CloudPoint *points, size_t count, int angle_bins);

struct Settings {
  double threshold_mm = 1.0;      /* |deviation| of a defect */
  double nominal_diameter_mm = 0; /* 0: the median diameter of the valid rings */
  double map_range_mm = 0;        /* colour scale +-range; 0: auto */
  int angle_bins = 360;
  std::string title = "Pipe inspection report";
};

struct Defect {
  int id = 0;
  std::string kind;               /* "intrusion" (dent or deposit: inward), "expansion" (outward) */
  double chainage_mm = 0;         /* of the deepest point */
  double start_mm = 0, end_mm = 0, length_mm = 0;
  double angle_deg = 0, clock_deg = 0;
  double depth_mm = 0;            /* |deviation| of the deepest point */
  double deviation_mm = 0;        /* signed */
  double width_deg = 0;           /* angular extent */
  int rings = 0;                  /* rings it spans */
};

struct Report {
  std::vector<RingRecord> rings;  /* in chainage order */
  std::vector<Defect> defects;
  double nominal_diameter_mm = NAN;
  double map_range_mm = 0;
};

/* clock_deg = angle + 90 mod 360; "hh:mm" of a clock position (12:00 at 0 deg). */
double clock_from_angle(double angle_deg);
std::string clock_text(double clock_deg);

/* Sorts the rings by chainage (travel when no chainage), sets the nominal diameter and each
 * ring's capacity loss, finds the defects. */
Report build_report(std::vector<RingRecord> rings, const Settings &settings);

/* The pictures (BGR, CV_8UC3). */
cv::Mat deviation_map_picture(const Report &report, const Settings &settings);
cv::Mat diameter_ovality_picture(const Report &report, const Settings &settings);

/* The files next to `html_path` (report.html -> report.csv, report-defects.csv,
 * report-map.png, report-plot.png), each written atomically; the HTML holds everything, the
 * images inlined as base64 data URIs. Throws CalibrationError (WriteFailed) naming the file. */
struct ReportFiles {
  std::string html, rings_csv, defects_csv, map_png, plot_png;
};
ReportFiles report_files(const std::string &html_path);
void write_report(const Report &report, const Settings &settings, const ReportFiles &files);

}  // namespace laser3d::report
