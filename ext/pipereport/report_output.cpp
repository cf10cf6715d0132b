// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* pipereport's output: the deviation map and the diameter/ovality plot (OpenCV drawing, the
 * map's colours and scale bar from calibration/false_colour.h), the CSV files and the one
 * self-contained HTML page (images as base64 data URIs). */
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
#include <string>

namespace laser3d::report {

namespace {

const cv::Scalar kInk(40, 40, 40), kGrid(215, 215, 215), kBlue(180, 90, 20), kRed(40, 40, 200);

/* "" for NaN (an empty CSV/HTML cell: not measured), else printf with `format` */
std::string num(double v, const char *format = "%.3f") {
  if (!std::isfinite(v)) return "";
  char text[64];
  std::snprintf(text, sizeof text, format, v);
  return text;
}

void label(cv::Mat &img, const std::string &text, cv::Point at, double size = 0.42,
           const cv::Scalar &colour = kInk) {
  cv::putText(img, text, at, cv::FONT_HERSHEY_SIMPLEX, size, colour, 1, cv::LINE_AA);
}

/* The chainage of a ring's map row (its own or the travel). */
double row_chainage(const RingRecord &r) {
  return std::isfinite(r.chainage_mm) ? r.chainage_mm : r.travel_mm;
}

/* A panel of one series against chainage: axes, 5 ticks each, the series as a polyline broken
 * at rings without a value, an optional reference line. */
void draw_panel(cv::Mat &img, cv::Rect area, const std::vector<double> &xs, const std::vector<double> &ys,
                double x0, double x1, double y0, double y1, const std::string &title,
                const char *y_format, double reference) {
  cv::rectangle(img, area, kInk, 1);
  auto px = [&](double x) { return area.x + int(std::lround((x - x0) / (x1 - x0) * (area.width - 1))); };
  auto py = [&](double y) {
    return area.y + area.height - 1 - int(std::lround((y - y0) / (y1 - y0) * (area.height - 1)));
  };
  for (int k = 0; k <= 4; ++k) {
    const double x = x0 + (x1 - x0) * k / 4, y = y0 + (y1 - y0) * k / 4;
    cv::line(img, {px(x), area.y}, {px(x), area.y + area.height - 1}, kGrid, 1);
    cv::line(img, {area.x, py(y)}, {area.x + area.width - 1, py(y)}, kGrid, 1);
    label(img, num(x, "%.0f"), {px(x) - 14, area.y + area.height + 16});
    label(img, num(y, y_format), {area.x - 62, py(y) + 4});
  }
  if (std::isfinite(reference))
    for (int x = area.x; x < area.x + area.width; x += 8)
      cv::line(img, {x, py(reference)}, {std::min(x + 4, area.x + area.width - 1), py(reference)}, kRed, 1);
  cv::rectangle(img, area, kInk, 1);
  for (size_t i = 1; i < xs.size(); ++i)
    if (std::isfinite(ys[i - 1]) && std::isfinite(ys[i]))
      cv::line(img, {px(xs[i - 1]), py(ys[i - 1])}, {px(xs[i]), py(ys[i])}, kBlue, 2, cv::LINE_AA);
  for (size_t i = 0; i < xs.size(); ++i)
    if (std::isfinite(ys[i])) cv::circle(img, {px(xs[i]), py(ys[i])}, 2, kBlue, cv::FILLED, cv::LINE_AA);
  label(img, title, {area.x, area.y - 8}, 0.5);
}

std::pair<double, double> finite_range(const std::vector<double> &v) {
  double lo = HUGE_VAL, hi = -HUGE_VAL;
  for (double x : v)
    if (std::isfinite(x)) {
      lo = std::min(lo, x);
      hi = std::max(hi, x);
    }
  return {lo, hi};
}

std::string data_uri(const cv::Mat &image) {
  std::vector<uchar> png;
  cv::imencode(".png", image, png);
  gchar *b64 = g_base64_encode(png.data(), png.size());
  std::string uri = std::string("data:image/png;base64,") + b64;
  g_free(b64);
  return uri;
}

std::string html_escape(const std::string &s) {
  gchar *e = g_markup_escape_text(s.c_str(), -1);
  std::string out = e;
  g_free(e);
  return out;
}

void write_text(const std::string &path, const std::string &text) {
  std::string error;
  if (!write_file_atomically(path, [&](FILE *f) { return std::fwrite(text.data(), 1, text.size(), f) == text.size(); },
                             &error))
    throw CalibrationError(CalibrationError::Kind::WriteFailed, path, "", error);
}

}  // namespace

cv::Mat deviation_map_picture(const Report &rep, const Settings &settings) {
  const int bins = std::max(1, settings.angle_bins), nr = std::max<int>(1, int(rep.rings.size()));
  const double range = rep.map_range_mm;
  /* value v means offset + scale v mm (false_colour.h), 0 = no data */
  const double scale = 2 * range / 60000.0, offset = -range - 1000 * scale;
  cv::Mat values(nr, bins, CV_16UC1, cv::Scalar(0));
  for (int i = 0; i < int(rep.rings.size()); ++i)
    for (int c = 0; c < bins; ++c) {
      /* column c = clock position c x 360/bins from 12 o'clock, clockwise */
      const double angle = std::fmod(c * 360.0 / bins - 90.0 + 720.0, 360.0);
      const int b = std::min(bins - 1, int(angle / 360.0 * bins));
      const float e = rep.rings[size_t(i)].bin_deviation[size_t(b)];
      if (!std::isfinite(e)) continue;
      const double v = std::round((std::clamp(double(e), -range, range) - offset) / scale);
      values.at<uint16_t>(i, c) = uint16_t(std::clamp(v, 1.0, 65535.0));
    }
  const int row_px = std::clamp(480 / nr, 1, 12), col_px = bins <= 360 ? 2 : 1;
  cv::Mat big;
  cv::resize(values, big, cv::Size(bins * col_px, nr * row_px), 0, 0, cv::INTER_NEAREST);
  const FalseColourPicture pic =
      false_colour_picture(big, offset, scale, -range, range, "dev. mm");
  const int left = 84, top = 40, bottom = 34;
  cv::Mat canvas(pic.bgr.rows + top + bottom, pic.bgr.cols + left + 10, CV_8UC3, cv::Scalar(255, 255, 255));
  pic.bgr.copyTo(canvas(cv::Rect(left, top, pic.bgr.cols, pic.bgr.rows)));
  const int map_w = big.cols;
  const char *clocks[] = {"12", "3", "6", "9", "12"};
  for (int k = 0; k <= 4; ++k) {
    const int x = left + k * (map_w - 1) / 4;
    cv::line(canvas, {x, top - 6}, {x, top - 1}, kInk, 1);
    label(canvas, clocks[k], {x - 6, top - 10});
  }
  label(canvas, "clock position (looking forward), o'clock", {left, 14}, 0.45);
  /* chainage ticks, every ~40 px of rows */
  const int every = std::max(1, 40 / row_px);
  for (int i = 0; i < int(rep.rings.size()); i += every) {
    const int y = top + i * row_px + row_px / 2;
    cv::line(canvas, {left - 6, y}, {left - 1, y}, kInk, 1);
    label(canvas, num(row_chainage(rep.rings[size_t(i)]), "%.0f"), {4, y + 4});
  }
  label(canvas, "chainage (mm), down", {4, canvas.rows - 10}, 0.42);
  return canvas;
}

cv::Mat diameter_ovality_picture(const Report &rep, const Settings &) {
  std::vector<double> xs, diameters, ovality_pct;
  for (const RingRecord &r : rep.rings) {
    xs.push_back(row_chainage(r));
    diameters.push_back(r.valid ? r.diameter_mm : NAN);
    ovality_pct.push_back(r.valid ? 100 * r.ovality : NAN);
  }
  auto [x0, x1] = finite_range(xs);
  if (!(x1 > x0)) {
    x0 = std::isfinite(x0) ? x0 - 1 : 0;
    x1 = x0 + 2;
  }
  auto [d0, d1] = finite_range(diameters);
  if (std::isfinite(rep.nominal_diameter_mm)) {
    d0 = std::min(d0, rep.nominal_diameter_mm);
    d1 = std::max(d1, rep.nominal_diameter_mm);
  }
  if (!std::isfinite(d0)) d0 = d1 = 0;
  const double pad = std::max(0.1, 0.1 * (d1 - d0));
  auto [o0, o1] = finite_range(ovality_pct);
  o1 = std::max(0.5, std::isfinite(o1) ? 1.1 * o1 : 0.5);
  cv::Mat img(600, 960, CV_8UC3, cv::Scalar(255, 255, 255));
  draw_panel(img, cv::Rect(84, 40, 850, 220), xs, diameters, x0, x1, d0 - pad, d1 + pad,
             "diameter (mm); dashed: nominal", "%.2f", rep.nominal_diameter_mm);
  draw_panel(img, cv::Rect(84, 330, 850, 220), xs, ovality_pct, x0, x1, 0, o1,
             "ovality (Dmax - Dmin) / Dnominal (%)", "%.2f", NAN);
  label(img, "chainage (mm)", {460, 592}, 0.45);
  return img;
}

ReportFiles report_files(const std::string &html_path) {
  std::string stem = html_path;
  for (const char *ext : {".html", ".htm"}) {
    const size_t n = std::string(ext).size();
    if (stem.size() > n && stem.compare(stem.size() - n, n, ext) == 0) {
      stem.resize(stem.size() - n);
      break;
    }
  }
  return ReportFiles{html_path, stem + ".csv", stem + "-defects.csv", stem + "-map.png", stem + "-plot.png"};
}

namespace {

std::string rings_csv(const Report &rep) {
  std::string out =
      "ring,pts_ns,travel_mm,chainage_mm,valid,diameter_mm,diameter_error_mm,ovality,ovality_pct,"
      "ovality_angle_deg,diameter_max_mm,diameter_min_mm,deepest_deviation_mm,deepest_angle_deg,"
      "deepest_clock,capacity_loss_pct,rms_mm,reason\n";
  for (const RingRecord &r : rep.rings) {
    std::string reason = r.reason;
    std::replace(reason.begin(), reason.end(), ',', ';');
    std::replace(reason.begin(), reason.end(), '\n', ' ');
    out += std::to_string(r.index) + "," + (r.pts_ns == UINT64_MAX ? "" : std::to_string(r.pts_ns)) + "," +
           num(r.travel_mm) + "," + num(r.chainage_mm) + "," + (r.valid ? "1" : "0") + "," +
           num(r.diameter_mm) + "," + num(r.diameter_error_mm, "%.4f") + "," + num(r.ovality, "%.5f") + "," +
           num(100 * r.ovality, "%.3f") + "," + num(r.ovality_angle_deg, "%.1f") + "," +
           num(r.diameter_max_mm) + "," + num(r.diameter_min_mm) + "," + num(r.deepest_deviation_mm) + "," +
           num(r.deepest_angle_deg, "%.1f") + "," +
           (std::isfinite(r.deepest_angle_deg) ? clock_text(clock_from_angle(r.deepest_angle_deg)) : "") + "," +
           num(r.capacity_loss_pct, "%.3f") + "," + num(r.rms_mm, "%.4f") + "," + reason + "\n";
  }
  return out;
}

std::string defects_csv(const Report &rep) {
  std::string out =
      "defect,kind,chainage_mm,start_mm,end_mm,length_mm,angle_deg,clock_deg,clock,depth_mm,"
      "deviation_mm,width_deg,rings\n";
  for (const Defect &d : rep.defects)
    out += std::to_string(d.id) + "," + d.kind + "," + num(d.chainage_mm, "%.1f") + "," +
           num(d.start_mm, "%.1f") + "," + num(d.end_mm, "%.1f") + "," + num(d.length_mm, "%.1f") + "," +
           num(d.angle_deg, "%.1f") + "," + num(d.clock_deg, "%.1f") + "," + clock_text(d.clock_deg) + "," +
           num(d.depth_mm) + "," + num(d.deviation_mm) + "," + num(d.width_deg, "%.0f") + "," +
           std::to_string(d.rings) + "\n";
  return out;
}

/* The run's headline figures (ASTM F3080: ovality, capacity, deflection along the pipe). */
std::string summary_table(const Report &rep) {
  size_t valid = 0;
  double worst_ovality = NAN, worst_ovality_at = NAN, worst_loss = NAN, worst_loss_at = NAN;
  double dmin = HUGE_VAL, dmax = -HUGE_VAL;
  for (const RingRecord &r : rep.rings) {
    if (!r.valid) continue;
    ++valid;
    dmin = std::min(dmin, r.diameter_mm);
    dmax = std::max(dmax, r.diameter_mm);
    if (!(r.ovality <= worst_ovality)) {
      worst_ovality = r.ovality;
      worst_ovality_at = row_chainage(r);
    }
    if (std::isfinite(r.capacity_loss_pct) && !(r.capacity_loss_pct <= worst_loss)) {
      worst_loss = r.capacity_loss_pct;
      worst_loss_at = row_chainage(r);
    }
  }
  const double c0 = rep.rings.empty() ? NAN : row_chainage(rep.rings.front());
  const double c1 = rep.rings.empty() ? NAN : row_chainage(rep.rings.back());
  auto row = [](const std::string &k, const std::string &v) { return "<tr><th>" + k + "</th><td>" + v + "</td></tr>\n"; };
  std::string t = "<table class=\"summary\">\n";
  t += row("Rings (valid / all)", std::to_string(valid) + " / " + std::to_string(rep.rings.size()));
  t += row("Chainage surveyed", num(c0, "%.1f") + " to " + num(c1, "%.1f") + " mm");
  t += row("Nominal diameter", num(rep.nominal_diameter_mm) + " mm");
  t += row("Measured diameter", valid ? num(dmin) + " to " + num(dmax) + " mm" : "none");
  t += row("Largest ovality (deflection)", num(100 * worst_ovality, "%.2f") + " % at " + num(worst_ovality_at, "%.1f") + " mm");
  t += row("Largest capacity loss", num(worst_loss, "%.2f") + " % at " + num(worst_loss_at, "%.1f") + " mm");
  t += row("Defects listed", std::to_string(rep.defects.size()));
  return t + "</table>\n";
}

std::string html_page(const Report &rep, const Settings &settings, const cv::Mat &map, const cv::Mat &plot) {
  std::string h =
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>" + html_escape(settings.title) +
      "</title>\n<style>\nbody{font-family:sans-serif;margin:2em;color:#222}"
      "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:2px 8px;"
      "text-align:right}th{background:#eee}table.summary th{text-align:left}"
      "img{max-width:100%;border:1px solid #ccc}\n</style>\n</head>\n<body>\n<h1>" +
      html_escape(settings.title) + "</h1>\n<p>Laser profiling of the pipe bore (gst-laser3d pipereport): "
      "ovality, capacity and deflection along the pipe as ASTM F3080 asks; defects deeper than " +
      num(settings.threshold_mm, "%.2f") + " mm from the fitted wall.</p>\n<h2>Summary</h2>\n" + summary_table(rep) +
      "<h2 id=\"map\">Unrolled deviation map</h2>\n<p>Clock position (12 o'clock = up) across, chainage down; "
      "colour = deviation from the fitted wall (negative inward), scale bar in mm (+-" +
      num(rep.map_range_mm, "%.2f") + " mm).</p>\n<img id=\"deviation-map\" alt=\"deviation map\" src=\"" +
      data_uri(map) + "\">\n<h2 id=\"plot\">Diameter and ovality along the pipe</h2>\n"
      "<img id=\"diameter-ovality\" alt=\"diameter and ovality against chainage\" src=\"" + data_uri(plot) +
      "\">\n<h2 id=\"defects\">Defects</h2>\n<table id=\"defect-table\">\n<tr><th>#</th><th>kind</th>"
      "<th>chainage mm</th><th>start mm</th><th>end mm</th><th>length mm</th><th>clock</th><th>angle deg</th>"
      "<th>depth mm</th><th>width deg</th></tr>\n";
  for (const Defect &d : rep.defects)
    h += "<tr><td>" + std::to_string(d.id) + "</td><td>" + d.kind + "</td><td>" + num(d.chainage_mm, "%.1f") +
         "</td><td>" + num(d.start_mm, "%.1f") + "</td><td>" + num(d.end_mm, "%.1f") + "</td><td>" +
         num(d.length_mm, "%.1f") + "</td><td>" + clock_text(d.clock_deg) + "</td><td>" + num(d.angle_deg, "%.1f") +
         "</td><td>" + num(d.depth_mm, "%.2f") + "</td><td>" + num(d.width_deg, "%.0f") + "</td></tr>\n";
  h += "</table>\n<h2 id=\"rings\">Rings</h2>\n<table id=\"ring-table\">\n<tr><th>ring</th><th>chainage mm</th>"
       "<th>valid</th><th>diameter mm</th><th>ovality %</th><th>deepest mm</th><th>clock</th>"
       "<th>capacity loss %</th></tr>\n";
  for (const RingRecord &r : rep.rings)
    h += "<tr><td>" + std::to_string(r.index) + "</td><td>" + num(row_chainage(r), "%.1f") + "</td><td>" +
         (r.valid ? "yes" : "no: " + html_escape(r.reason)) + "</td><td>" + num(r.diameter_mm) + "</td><td>" +
         num(100 * r.ovality, "%.2f") + "</td><td>" + num(r.deepest_deviation_mm, "%.2f") + "</td><td>" +
         (std::isfinite(r.deepest_angle_deg) ? clock_text(clock_from_angle(r.deepest_angle_deg)) : "") +
         "</td><td>" + num(r.capacity_loss_pct, "%.2f") + "</td></tr>\n";
  return h + "</table>\n</body>\n</html>\n";
}

}  // namespace

void write_report(const Report &rep, const Settings &settings, const ReportFiles &files) {
  const cv::Mat map = deviation_map_picture(rep, settings);
  const cv::Mat plot = diameter_ovality_picture(rep, settings);
  write_text(files.rings_csv, rings_csv(rep));
  write_text(files.defects_csv, defects_csv(rep));
  save_png_atomically(map, files.map_png);
  save_png_atomically(plot, files.plot_png);
  write_text(files.html, html_page(rep, settings, map, plot)); /* last: it says the run is complete */
}

}  // namespace laser3d::report
