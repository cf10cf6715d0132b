// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "plot_render.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace laser3d::plot {

/* ---- views ----------------------------------------------------------------------------------- */

const char *to_string(View view) {
  switch (view) {
    case View::Auto: return "auto";
    case View::CrossSection: return "cross-section";
    case View::Polar: return "polar";
    case View::Line: return "line";
  }
  return "auto";
}

const char *to_string(InputKind kind) {
  switch (kind) {
    case InputKind::PolarProfile: return "polar laser profile";
    case InputKind::PlainProfile: return "rows/columns laser profile";
    case InputKind::CameraCloud: return "point cloud (frame=camera)";
    case InputKind::ScanCloud: return "point cloud (frame=scan)";
  }
  return "?";
}

View auto_view(InputKind kind) {
  switch (kind) {
    case InputKind::PolarProfile: return View::Polar;
    case InputKind::PlainProfile: return View::Line;
    case InputKind::CameraCloud: return View::CrossSection;
    case InputKind::ScanCloud: return View::Line;
  }
  return View::Line;
}

bool view_supports(View view, InputKind kind) {
  switch (view) {
    case View::Auto: return true;
    case View::CrossSection: return kind == InputKind::CameraCloud;
    case View::Polar: return kind == InputKind::PolarProfile || kind == InputKind::CameraCloud;
    case View::Line:
      return kind == InputKind::PlainProfile || kind == InputKind::CameraCloud ||
             kind == InputKind::ScanCloud;
  }
  return false;
}

std::string describe_view_inputs(View view) {
  switch (view) {
    case View::Auto: return "view=auto draws every input";
    case View::CrossSection:
      return "view=cross-section draws application/x-point-cloud with frame=camera";
    case View::Polar:
      return "view=polar draws application/x-laser-profile with geometry=polar and "
             "application/x-point-cloud with frame=camera";
    case View::Line:
      return "view=line draws application/x-laser-profile with geometry=rows or columns and "
             "application/x-point-cloud";
  }
  return "";
}

/* ---- numbers --------------------------------------------------------------------------------- */

double nice_floor_125(double v) {
  if (!(v > 0) || !std::isfinite(v)) return 0;
  const double decade = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * decade <= v * (1 + 1e-9)) return m * decade;
  return decade;
}

double nice_ceil_fine(double v) {
  if (!(v > 0) || !std::isfinite(v)) return 1;
  const double decade = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {1.0, 1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0})
    if (m * decade >= v * (1 - 1e-9)) return m * decade;
  return 10 * decade;
}

namespace {

/* Smallest 1-2-5 value not below v: tick steps. */
double nice_ceil_125(double v) {
  if (!(v > 0) || !std::isfinite(v)) return 1;
  const double decade = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * decade >= v * (1 - 1e-9)) return m * decade;
  return 10 * decade;
}

bool sane_mm(const CloudPoint &p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
         std::abs(p.x) < kAbsurdMm && std::abs(p.y) < kAbsurdMm && std::abs(p.z) < kAbsurdMm;
}

/* ---- colours --------------------------------------------------------------------------------- */

struct Rgb {
  double r, g, b;
};

struct Palette {
  Rgb background, axis, grid, text, data, wall, nominal, interpolated, outlier;
  Rgb negative, neutral, positive; /* diverging deviation map: inward, on the wall, outward */
};

const Palette &palette_for(Theme theme) {
  static const Palette light{{255, 255, 255}, {60, 60, 60},    {226, 226, 226},
                             {25, 25, 25},    {31, 119, 180},  {44, 160, 44},
                             {140, 140, 140}, {255, 127, 14},  {175, 175, 175},
                             {33, 102, 172},  {160, 160, 160}, {178, 24, 43}};
  static const Palette dark{{18, 18, 18},    {170, 170, 170}, {52, 52, 52},
                            {230, 230, 230}, {90, 170, 255},  {90, 220, 90},
                            {150, 150, 150}, {255, 165, 50},  {105, 105, 105},
                            {80, 150, 255},  {215, 215, 215}, {255, 75, 75}};
  return theme == Theme::Dark ? dark : light;
}

Rgb mix(const Rgb &a, const Rgb &b, double t) {
  return {a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t};
}

/* t in [-1, 1]: negative (inward) .. neutral .. positive (outward). */
Rgb diverging(const Palette &p, double t) {
  t = std::clamp(std::isfinite(t) ? t : 0.0, -1.0, 1.0);
  return t < 0 ? mix(p.neutral, p.negative, -t) : mix(p.neutral, p.positive, t);
}

/* ---- drawing helpers ------------------------------------------------------------------------- */

constexpr int kShift = 4; /* fractional bits of drawing coordinates: 1/16 px */
constexpr double kOne = 1 << kShift;
constexpr double kMaxPx = 1e6; /* coordinates are clamped here before the int conversion */
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kFontScale = 0.4;
constexpr int kLineHeight = 15;
/* Cross-section legend: margin to the frame edge, inner padding, swatch width, swatch-text gap, px. */
constexpr int kLegendMargin = 4;
constexpr int kLegendPad = 4;
constexpr int kLegendSwatch = 18;
constexpr int kLegendGap = 6;

enum class Align { Left, Right, Center };

class Canvas {
 public:
  Canvas(cv::Mat &image, const PixelLayout &layout, Theme theme)
      : image_(image), layout_(layout), palette_(palette_for(theme)) {}

  cv::Mat &image() { return image_; }
  int width() const { return image_.cols; }
  int height() const { return image_.rows; }
  const Palette &palette() const { return palette_; }

  cv::Scalar color(const Rgb &c) const {
    cv::Scalar s(255, 255, 255, 255);
    s[layout_.red] = std::lround(c.r);
    s[layout_.green] = std::lround(c.g);
    s[layout_.blue] = std::lround(c.b);
    return s;
  }

  void clear() { image_.setTo(color(palette_.background)); }

  static cv::Point fixed(double x, double y) {
    x = std::clamp(std::isfinite(x) ? x : -kMaxPx, -kMaxPx, kMaxPx);
    y = std::clamp(std::isfinite(y) ? y : -kMaxPx, -kMaxPx, kMaxPx);
    return {int(std::lround(x * kOne)), int(std::lround(y * kOne))};
  }
  static cv::Point fixed(const cv::Point2d &p) { return fixed(p.x, p.y); }

  void text(cv::Mat &target, const std::string &s, double x, double baseline, const Rgb &c,
            Align align = Align::Left, double font_scale = kFontScale) const {
    int base = 0;
    const cv::Size size = cv::getTextSize(s, kFont, font_scale, 1, &base);
    double left = x;
    if (align == Align::Right) left = x - size.width;
    if (align == Align::Center) left = x - size.width / 2.0;
    cv::putText(target, s, cv::Point(int(std::lround(left)), int(std::lround(baseline))), kFont,
                font_scale, color(c), 1, cv::LINE_AA);
  }
  void text(const std::string &s, double x, double baseline, const Rgb &c,
            Align align = Align::Left, double font_scale = kFontScale) {
    text(image_, s, x, baseline, c, align, font_scale);
  }

  /* A data point: an anti-aliased dot, or one pixel when there are very many. */
  void dot(cv::Mat &target, const cv::Point2d &p, const cv::Scalar &c, bool tiny) const {
    if (tiny) {
      const double x = std::round(p.x), y = std::round(p.y);
      if (!(x >= 0 && y >= 0 && x < target.cols && y < target.rows)) return;
      uint8_t *px = target.ptr<uint8_t>(int(y)) + int(x) * target.channels();
      for (int ch = 0; ch < target.channels(); ++ch) px[ch] = cv::saturate_cast<uint8_t>(c[ch]);
      return;
    }
    if (!(std::abs(p.x) < kMaxPx && std::abs(p.y) < kMaxPx)) return;
    cv::circle(target, fixed(p), int(1.6 * kOne), c, cv::FILLED, cv::LINE_AA, kShift);
  }

  void ring_marker(cv::Mat &target, const cv::Point2d &p, const cv::Scalar &c) const {
    if (!(std::abs(p.x) < kMaxPx && std::abs(p.y) < kMaxPx)) return;
    cv::circle(target, fixed(p), int(3.5 * kOne), c, 1, cv::LINE_AA, kShift);
  }

  void circle(cv::Mat &target, const cv::Point2d &centre, double radius, const cv::Scalar &c,
              int thickness, bool dashed) const {
    /* A circle much larger than the frame is not drawable usefully (and costs a huge polygon). */
    const double limit = 4.0 * std::max(target.cols, target.rows);
    if (!(radius > 0) || radius > limit || std::abs(centre.x) > limit ||
        std::abs(centre.y) > limit)
      return;
    const cv::Point cf = fixed(centre);
    const int rf = int(std::lround(radius * kOne));
    if (!dashed) {
      cv::circle(target, cf, rf, c, thickness, cv::LINE_AA, kShift);
      return;
    }
    for (int a = 0; a < 360; a += 12)
      cv::ellipse(target, cf, cv::Size(rf, rf), 0, a, a + 6, c, thickness, cv::LINE_AA, kShift);
  }

  void line(cv::Mat &target, const cv::Point2d &a, const cv::Point2d &b, const cv::Scalar &c,
            int thickness = 1) const {
    cv::line(target, fixed(a), fixed(b), c, thickness, cv::LINE_AA, kShift);
  }

  void polyline(cv::Mat &target, const std::vector<cv::Point> &run, const cv::Scalar &c) const {
    if (run.size() < 2) return;
    const cv::Point *pts = run.data();
    const int n = int(run.size());
    cv::polylines(target, &pts, &n, 1, false, c, 1, cv::LINE_AA, kShift);
  }

 private:
  cv::Mat &image_;
  PixelLayout layout_;
  const Palette &palette_;
};

std::string format_pts(GstClockTime pts) {
  if (!GST_CLOCK_TIME_IS_VALID(pts)) return "t --:--:--.---";
  const guint64 ms = pts / GST_MSECOND;
  char text[64];
  std::snprintf(text, sizeof text, "t %u:%02u:%02u.%03u", unsigned(ms / 3600000),
                unsigned(ms / 60000 % 60), unsigned(ms / 1000 % 60), unsigned(ms % 1000));
  return text;
}

std::string format_number(double v, int decimals) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", std::clamp(decimals, 0, 6), v);
  /* "-0" looks like a bug on an axis. */
  if (!std::strcmp(text, "-0") || !std::strncmp(text, "-0.0", 4)) {
    bool all_zero = true;
    for (const char *c = text + 1; *c; ++c)
      if (*c != '0' && *c != '.') all_zero = false;
    if (all_zero) return text + 1;
  }
  return text;
}

/* Decimals that show a step of this size. */
int decimals_for(double step) {
  if (!(step > 0)) return 0;
  return std::max(0, int(std::ceil(-std::log10(step) - 1e-9)));
}

std::string format_length_mm(double mm) {
  char text[64];
  std::snprintf(text, sizeof text, "%g mm", mm);
  return text;
}

/* ---- axes ------------------------------------------------------------------------------------ */

struct Axis {
  double lo = 0, hi = 1;       /* value limits */
  double px_lo = 0, px_hi = 1; /* pixel positions of lo and hi (px_hi < px_lo: pointing up) */
  double step = 0.2;           /* tick spacing */
  double map(double v) const { return px_lo + (v - lo) / (hi - lo) * (px_hi - px_lo); }
};

/* Limits snapped to ticks around [dmin, dmax]. */
Axis nice_axis(double dmin, double dmax, int max_ticks) {
  Axis a;
  if (!(dmin <= dmax) || !std::isfinite(dmin) || !std::isfinite(dmax)) {
    dmin = 0;
    dmax = 1;
  }
  if (dmax - dmin < 1e-9 * std::max(1.0, std::abs(dmin))) {
    const double pad = dmin != 0 ? std::abs(dmin) * 0.05 : 1.0;
    dmin -= pad;
    dmax += pad;
  }
  /* 3 % headroom so extreme samples do not sit on the frame. */
  const double pad = 0.03 * (dmax - dmin);
  dmin -= pad;
  dmax += pad;
  a.step = nice_ceil_125((dmax - dmin) / std::max(1, max_ticks));
  a.lo = std::floor(dmin / a.step + 1e-9) * a.step;
  a.hi = std::ceil(dmax / a.step - 1e-9) * a.step;
  if (a.hi <= a.lo) a.hi = a.lo + a.step;
  return a;
}

/* Fixed limits, ticks at multiples of a 1-2-5 step (or of `steps` when given). */
Axis fixed_axis(double lo, double hi, int max_ticks, const std::vector<double> &steps = {}) {
  Axis a;
  a.lo = std::min(lo, hi);
  a.hi = std::max(lo, hi);
  if (!(a.hi > a.lo)) a.hi = a.lo + 1;
  const double raw = (a.hi - a.lo) / std::max(1, max_ticks);
  a.step = nice_ceil_125(raw);
  for (double s : steps)
    if (s >= raw) {
      a.step = s;
      break;
    }
  return a;
}

struct PlotArea {
  int left, top, right, bottom; /* inclusive pixel bounds */
  int width() const { return right - left + 1; }
  int height() const { return bottom - top + 1; }
  cv::Rect rect() const { return {left, top, width(), height()}; }
};

PlotArea plot_area(int width, int height) {
  PlotArea a;
  a.left = std::min(kPlotLeft, width - 2);
  a.top = std::min(kPlotTop, height - 2);
  a.right = std::max(a.left + 1, width - 1 - kPlotRight);
  a.bottom = std::max(a.top + 1, height - 1 - kPlotBottom);
  return a;
}

/* Frame, grid lines and tick labels. y_labels_up: values increase upwards. */
void draw_axes(Canvas &c, const PlotArea &area, const Axis &x, const Axis &y,
               const std::string &x_title, const std::string &y_title) {
  const Palette &p = c.palette();
  cv::Mat &img = c.image();
  const cv::Scalar grid = c.color(p.grid), axis = c.color(p.axis);
  const int xdec = decimals_for(x.step), ydec = decimals_for(y.step);
  /* Ticks: at most 200 of them whatever the data say. */
  for (int pass = 0; pass < 2; ++pass) {
    const Axis &a = pass == 0 ? x : y;
    const double first = std::ceil(a.lo / a.step - 1e-9) * a.step;
    for (int k = 0; k < 200; ++k) {
      const double v = first + k * a.step;
      if (v > a.hi + 1e-9 * a.step) break;
      const double px = a.map(v);
      if (pass == 0) {
        c.line(img, {px, double(area.top)}, {px, double(area.bottom)}, grid);
        c.line(img, {px, double(area.bottom)}, {px, area.bottom + 4.0}, axis);
        c.text(format_number(v, xdec), px, area.bottom + 16.0, p.text, Align::Center);
      } else {
        c.line(img, {double(area.left), px}, {double(area.right), px}, grid);
        c.line(img, {area.left - 4.0, px}, {double(area.left), px}, axis);
        c.text(format_number(v, ydec), area.left - 6.0, px + 4.0, p.text, Align::Right);
      }
    }
  }
  cv::rectangle(img, cv::Point(area.left, area.top), cv::Point(area.right, area.bottom), axis, 1,
                cv::LINE_8);
  c.text(x_title, area.right, c.height() - 4.0, p.text, Align::Right);
  c.text(y_title, 4.0, 14.0, p.text, Align::Left);
}

/* Status line at the top right of the plot views: the longest of timestamp + counts +
 * interpolated, timestamp + counts, timestamp that does not run into the y-axis title. */
void draw_status(Canvas &c, const std::string &y_title, GstClockTime pts, size_t valid,
                 size_t total, size_t interpolated) {
  const std::string stamp = format_pts(pts);
  const std::string counts =
      stamp + "   " + std::to_string(valid) + "/" + std::to_string(total) + " valid";
  const std::string full =
      interpolated ? counts + ", " + std::to_string(interpolated) + " interpolated" : counts;
  const double right = c.width() - double(kPlotRight);
  const double title_end = 4.0 + cv::getTextSize(y_title, kFont, kFontScale, 1, nullptr).width;
  for (const std::string *s : {&full, &counts, &stamp}) {
    const double width = cv::getTextSize(*s, kFont, kFontScale, 1, nullptr).width;
    if (right - width >= title_end + 12) {
      c.text(*s, right, 14.0, c.palette().text, Align::Right);
      return;
    }
  }
}

/* Polylines of consecutive drawable points (breaks where `connect` says no). */
class RunBuilder {
 public:
  RunBuilder(Canvas &c, cv::Mat &target, const cv::Scalar &colour)
      : canvas_(c), target_(target), colour_(colour) {}
  ~RunBuilder() { flush(); }
  void add(const cv::Point2d &p) { run_.push_back(Canvas::fixed(p)); }
  void flush() {
    canvas_.polyline(target_, run_, colour_);
    run_.clear();
  }

 private:
  Canvas &canvas_;
  cv::Mat &target_;
  cv::Scalar colour_;
  std::vector<cv::Point> run_;
};

/* ---- cross-section --------------------------------------------------------------------------- */

/* Deviation of point i from the fitted wall, mm, negative inward (pipe_fit.h item 4): the
 * fit's own value when it has one for this sample, else measured here from the fitted wall. */
double point_deviation(const CloudPoint &pt, size_t index, const PipeFit &fit) {
  if (fit.deviation_mm.size() > index && std::isfinite(fit.deviation_mm[index]))
    return fit.deviation_mm[index];
  const double dx = pt.x - fit.center_x_mm, dy = pt.y - fit.center_y_mm;
  return std::hypot(dx, dy) - fit.wall_radius(std::atan2(dy, dx));
}

bool rejected(const CloudPoint &pt, size_t index, const PipeFit *fit) {
  return (pt.flags & kFlagOutlier) || (fit && fit->outlier.size() > index && fit->outlier[index]);
}

/* The fitted wall in the camera's X-Y cross-section, mm: 720 points around the axis. */
std::vector<cv::Point2d> wall_outline(const PipeFit &fit) {
  std::vector<cv::Point2d> outline;
  outline.reserve(721);
  for (int k = 0; k <= 720; ++k) {
    const double phi = k * CV_PI / 360;
    const double r = fit.wall_radius(phi);
    outline.emplace_back(fit.center_x_mm + r * std::cos(phi), fit.center_y_mm + r * std::sin(phi));
  }
  return outline;
}

/* Millimetres of the camera's X-Y cross-section -> pixels: the camera axis at the picture's
 * centre, `scale` mm per pixel. */
struct CrossSectionFrame {
  cv::Point2d centre;
  double scale;
  cv::Point2d to_px(double x_mm, double y_mm) const {
    return cv::Point2d(centre.x + x_mm / scale, centre.y + y_mm / scale);
  }
};

/* The nominal pipe (dashed, around the fitted wall's centre, else around the camera axis), the
 * fitted wall with its centre, and the camera axis. */
void draw_walls(Canvas &c, const CrossSectionFrame &f, const PipeFit *fit, double nominal) {
  const Palette &p = c.palette();
  cv::Mat &img = c.image();
  if (nominal > 0) {
    const cv::Point2d nc = fit ? f.to_px(fit->center_x_mm, fit->center_y_mm) : f.centre;
    c.circle(img, nc, nominal / 2 / f.scale, c.color(p.nominal), 1, true);
  }
  if (fit) {
    const cv::Point2d fc = f.to_px(fit->center_x_mm, fit->center_y_mm);
    const cv::Scalar wall = c.color(p.wall);
    if (fit->shape == PipeShape::Round) {
      c.circle(img, fc, fit->radius_mm / f.scale, wall, 2, false);
    } else {
      std::vector<cv::Point> outline;
      for (const cv::Point2d &q : wall_outline(*fit)) outline.push_back(Canvas::fixed(f.to_px(q.x, q.y)));
      const cv::Point *pts = outline.data();
      const int count = int(outline.size());
      cv::polylines(img, &pts, &count, 1, true, wall, 2, cv::LINE_AA, kShift);
    }
    c.line(img, fc + cv::Point2d(-4, -4), fc + cv::Point2d(4, 4), wall);
    c.line(img, fc + cv::Point2d(-4, 4), fc + cv::Point2d(4, -4), wall);
  }
}

/* Sectors the fit rejected (the camera wiring of 002 Fig. 7): arcs just outside the wall,
 * around the camera axis, at the samples' polar angles. */
void draw_outlier_sectors(Canvas &c, const CrossSectionFrame &f, const PipeFit &fit) {
  const int w = c.width(), h = c.height();
  const double reach = (std::hypot(fit.center_x_mm, fit.center_y_mm) + fit.radius_mm) / f.scale;
  const int rf = int(std::lround((reach + 10) * kOne));
  if (!(reach + 10 < 4.0 * std::max(w, h))) return;
  for (const AngularSector &sector : fit.outlier_sectors) {
    if (!std::isfinite(sector.start_deg) || !std::isfinite(sector.end_deg)) continue;
    double end = sector.end_deg;
    while (end < sector.start_deg) end += 360;
    if (end - sector.start_deg > 360) end = sector.start_deg + 360;
    cv::ellipse(c.image(), Canvas::fixed(f.centre), cv::Size(rf, rf), 0, sector.start_deg, end,
                c.color(c.palette().outlier), 3, cv::LINE_AA, kShift);
  }
}

/* The deviation colour range: the setting, else a round number above the largest deviation of
 * the points the fit kept. */
double deviation_range(const Settings &s, const Input &in, const PipeFit &fit) {
  if (s.deviation_range_mm > 0) return s.deviation_range_mm;
  double max_dev = 0;
  for (size_t i = 0; i < in.count; ++i) {
    const CloudPoint &pt = in.points[i];
    if (!sane_mm(pt) || rejected(pt, i, &fit)) continue;
    const double d = std::abs(point_deviation(pt, i, fit));
    if (std::isfinite(d) && d < kAbsurdMm) max_dev = std::max(max_dev, d);
  }
  return nice_ceil_fine(std::max(max_dev, 0.01));
}

/* The points. With a fit every point shows its deviation, the rejected ones too: a dent deeper
 * than the fit's rejection threshold is exactly what the inspection is for (it saturates the
 * map; the text gives its depth). Without a fit rejected points are grey. Returns (valid,
 * rejected) counts. */
std::pair<size_t, size_t> draw_cross_section_points(Canvas &c, const CrossSectionFrame &f,
                                                    const Input &in, double dev_range) {
  const Palette &p = c.palette();
  const PipeFit *fit = in.fit;
  const bool tiny = in.count > kMaxDots;
  const cv::Scalar data = c.color(p.data), outlier = c.color(p.outlier),
                   interpolated = c.color(p.interpolated);
  size_t valid = 0, rejected_count = 0;
  for (size_t i = 0; i < in.count; ++i) {
    const CloudPoint &pt = in.points[i];
    if (!sane_mm(pt)) continue;
    ++valid;
    const cv::Point2d px = f.to_px(pt.x, pt.y);
    const bool is_rejected = rejected(pt, i, fit);
    rejected_count += is_rejected;
    cv::Scalar colour = is_rejected ? outlier : data;
    if (fit) {
      const double d = point_deviation(pt, i, *fit);
      if (std::isfinite(d)) colour = c.color(diverging(p, d / dev_range));
    }
    c.dot(c.image(), px, colour, tiny);
    if ((pt.flags & kFlagInterpolated) && !tiny) c.ring_marker(c.image(), px, interpolated);
  }
  return {valid, rejected_count};
}

/* Scale bar: bottom left, a round length. */
void draw_scale_bar(Canvas &c, double scale) {
  const int w = c.width(), h = c.height();
  const double bar_mm = scale_bar_mm(scale, w);
  const double bar_px = bar_mm / scale;
  if (!(bar_px >= 1 && bar_px < w)) return;
  const Palette &p = c.palette();
  cv::Mat &img = c.image();
  const cv::Scalar ink = c.color(p.text);
  const int x0 = 12, y0 = h - 16;
  const int x1 = x0 + int(std::lround(bar_px)) - 1;
  cv::rectangle(img, cv::Point(x0, y0), cv::Point(x1, y0 + 3), ink, cv::FILLED, cv::LINE_8);
  cv::rectangle(img, cv::Point(x0, y0 - 4), cv::Point(x0, y0 + 3), ink, cv::FILLED, cv::LINE_8);
  cv::rectangle(img, cv::Point(x1, y0 - 4), cv::Point(x1, y0 + 3), ink, cv::FILLED, cv::LINE_8);
  c.text(format_length_mm(bar_mm), (x0 + x1) / 2.0, y0 - 6.0, p.text, Align::Center);
}

/* Deviation legend: a vertical diverging bar at the right edge. */
void draw_deviation_legend(Canvas &c, double dev_range) {
  const Palette &p = c.palette();
  cv::Mat &img = c.image();
  const int w = c.width(), h = c.height();
  const int bx0 = w - 58, bx1 = w - 47;
  const int by0 = int(h * 0.3), by1 = int(h * 0.7);
  for (int y = by0; y <= by1; ++y) {
    const double t = 1.0 - 2.0 * (y - by0) / std::max(1, by1 - by0); /* top = outward */
    cv::line(img, cv::Point(bx0, y), cv::Point(bx1, y), c.color(diverging(p, t)), 1, cv::LINE_8);
  }
  cv::rectangle(img, cv::Point(bx0, by0), cv::Point(bx1, by1), c.color(p.axis), 1, cv::LINE_8);
  const int dec = decimals_for(dev_range / 2) + 1;
  c.text("+" + format_number(dev_range, dec), bx1 + 4.0, by0 + 4.0, p.text);
  c.text("0", bx1 + 4.0, (by0 + by1) / 2.0 + 4.0, p.text);
  c.text("-" + format_number(dev_range, dec), bx1 + 4.0, by1 + 4.0, p.text);
  c.text("dev mm", (bx0 + bx1) / 2.0, by0 - 8.0, p.text, Align::Center);
}

/* The fit's figures, the point counts and the timestamp, top left. */
void draw_cross_section_text(Canvas &c, const Input &in, double nominal, size_t valid,
                             size_t rejected_count) {
  const PipeFit *fit = in.fit;
  std::vector<std::string> lines;
  char text[160];
  if (fit) {
    std::snprintf(text, sizeof text, "D %.2f +- %.2f mm%s", fit->diameter_mm(),
                  2 * fit->radius_error_mm, fit->shape == PipeShape::Oval ? " (oval)" : "");
    lines.push_back(text);
    if (nominal > 0) {
      std::snprintf(text, sizeof text, "nominal %.2f mm", nominal);
      lines.push_back(text);
    }
    std::snprintf(text, sizeof text, "ovality %.2f %%", fit->ovality * 100);
    lines.push_back(text);
    std::snprintf(text, sizeof text, "sigma %.3f mm  rms %.3f mm", fit->sigma_mm, fit->rms_mm);
    lines.push_back(text);
    if (fit->deepest_index >= 0) {
      std::snprintf(text, sizeof text, "deepest %.2f mm at %.1f deg", fit->deepest_deviation_mm,
                    fit->deepest_angle_deg);
      lines.push_back(text);
    }
  } else {
    lines.push_back(in.fit_reason.empty() ? "no pipe fit" : "no pipe fit: " + in.fit_reason);
  }
  if (rejected_count)
    std::snprintf(text, sizeof text, "points %zu/%zu, %zu rejected", valid, in.count,
                  rejected_count);
  else
    std::snprintf(text, sizeof text, "points %zu/%zu", valid, in.count);
  lines.push_back(text);
  lines.push_back(format_pts(in.pts));
  for (size_t i = 0; i < lines.size(); ++i)
    c.text(lines[i], 8.0, 16.0 + double(i) * kLineHeight, c.palette().text);
}

/* ---- cross-section legend --------------------------------------------------------------------- */

/* What one cross-section frame draws, so that its legend names exactly that. */
struct CrossSectionMarks {
  bool wall = false;          /* fitted wall (green) and its centre (x) */
  bool nominal = false;       /* dashed nominal circle */
  bool sectors = false;       /* grey arcs of the sectors the fit rejected */
  bool points = false;        /* at least one drawable point */
  bool coloured = false;      /* points coloured by deviation (a fit) */
  bool rejected_grey = false; /* grey rejected points (no fit) */
  bool interpolated = false;  /* orange rings of interpolated points */
};

CrossSectionMarks cross_section_marks(const Settings &s, const Input &in) {
  CrossSectionMarks m;
  const PipeFit *fit = in.fit;
  m.wall = fit != nullptr;
  m.nominal = s.nominal_diameter_mm > 0;
  m.sectors = fit && !fit->outlier_sectors.empty();
  m.coloured = fit != nullptr;
  const bool tiny = in.count > kMaxDots;
  for (size_t i = 0; i < in.count; ++i) {
    const CloudPoint &pt = in.points[i];
    if (!sane_mm(pt)) continue;
    m.points = true;
    m.rejected_grey |= !fit && rejected(pt, i, fit);
    m.interpolated |= !tiny && (pt.flags & kFlagInterpolated) != 0;
  }
  return m;
}

enum class Swatch { Axis, Wall, Nominal, Sector, Dot, DeviationDots, RejectedDot, Ring };

struct LegendEntry {
  Swatch swatch;
  const char *label;
};

std::vector<LegendEntry> legend_entries(const CrossSectionMarks &m) {
  std::vector<LegendEntry> e{{Swatch::Axis, "camera axis"}};
  if (m.wall) e.push_back({Swatch::Wall, "fitted wall"});
  if (m.nominal) e.push_back({Swatch::Nominal, "nominal pipe"});
  if (m.sectors) e.push_back({Swatch::Sector, "rejected sector"});
  if (m.points) {
    if (m.coloured)
      e.push_back({Swatch::DeviationDots, "point: in/on/out"});
    else
      e.push_back({Swatch::Dot, "point"});
  }
  if (m.rejected_grey) e.push_back({Swatch::RejectedDot, "rejected point"});
  if (m.interpolated) e.push_back({Swatch::Ring, "interpolated"});
  return e;
}

void draw_swatch(Canvas &c, Swatch swatch, const cv::Point2d &left_mid) {
  const Palette &p = c.palette();
  cv::Mat &img = c.image();
  const cv::Point2d mid = left_mid + cv::Point2d(kLegendSwatch / 2.0, 0);
  const cv::Point2d a = left_mid, b = left_mid + cv::Point2d(kLegendSwatch, 0);
  switch (swatch) {
    case Swatch::Axis:
      c.line(img, mid + cv::Point2d(-5, 0), mid + cv::Point2d(5, 0), c.color(p.axis));
      c.line(img, mid + cv::Point2d(0, -5), mid + cv::Point2d(0, 5), c.color(p.axis));
      break;
    case Swatch::Wall: /* the wall and its centre's x, as drawn on the wall */
      c.line(img, a, b, c.color(p.wall), 2);
      c.line(img, mid + cv::Point2d(-4, -4), mid + cv::Point2d(4, 4), c.color(p.wall));
      c.line(img, mid + cv::Point2d(-4, 4), mid + cv::Point2d(4, -4), c.color(p.wall));
      break;
    case Swatch::Nominal:
      c.line(img, a, a + cv::Point2d(5, 0), c.color(p.nominal));
      c.line(img, mid + cv::Point2d(-2, 0), mid + cv::Point2d(3, 0), c.color(p.nominal));
      c.line(img, b - cv::Point2d(5, 0), b, c.color(p.nominal));
      break;
    case Swatch::Sector:
      c.line(img, a, b, c.color(p.outlier), 3);
      break;
    case Swatch::Dot:
      c.dot(img, mid, c.color(p.data), false);
      break;
    case Swatch::DeviationDots:
      c.dot(img, a + cv::Point2d(2, 0), c.color(p.negative), false);
      c.dot(img, mid, c.color(p.neutral), false);
      c.dot(img, b - cv::Point2d(2, 0), c.color(p.positive), false);
      break;
    case Swatch::RejectedDot:
      c.dot(img, mid, c.color(p.outlier), false);
      break;
    case Swatch::Ring:
      c.dot(img, mid, c.color(p.data), false);
      c.ring_marker(img, mid, c.color(p.interpolated));
      break;
  }
}

/* The legend's box at the bottom right, or nothing when it does not fit: it must stay right of
 * the scale bar (at most a quarter of the width from x = 12), below the deviation bar (which
 * ends at 0.7 H) and the frame's middle, and outside the circle that auto scale keeps every
 * point, wall and nominal circle in (range >= 1.1 x their reach, so radius
 * (min(W, H) / 2 - kCrossSectionInset) / 1.1 around the centre). */
std::optional<cv::Rect> legend_box(int w, int h, int box_w, int box_h, bool deviation_bar) {
  const int left = w - kLegendMargin - box_w, top = h - kLegendMargin - box_h;
  if (left < w / 4 + 20 || top < h / 2) return std::nullopt;
  if (deviation_bar && top < int(h * 0.7) + 10) return std::nullopt;
  const double cx = (w - 1) / 2.0, cy = (h - 1) / 2.0;
  const double nx = std::max(double(left), cx), ny = std::max(double(top), cy);
  const double ring = (std::min(w, h) / 2.0 - kCrossSectionInset) / 1.1;
  if (std::hypot(nx - cx, ny - cy) < ring + 2) return std::nullopt;
  return cv::Rect(left, top, box_w, box_h);
}

/* The legend: one row per kind of mark this frame draws. Drawn first, so that data never hides
 * under it; at the regular font if it fits, else at a smaller one, else not at all. */
void draw_cross_section_legend(Canvas &c, const CrossSectionMarks &marks) {
  const std::vector<LegendEntry> entries = legend_entries(marks);
  struct Size {
    double font;
    int row;
  };
  for (const Size size : {Size{kFontScale, 13}, Size{0.3, 10}}) {
    int text_w = 0, base = 0;
    for (const LegendEntry &e : entries)
      text_w = std::max(text_w, cv::getTextSize(e.label, kFont, size.font, 1, &base).width);
    const int box_w = 2 * kLegendPad + kLegendSwatch + kLegendGap + text_w;
    const int box_h = 2 * kLegendPad + size.row * int(entries.size());
    const auto box = legend_box(c.width(), c.height(), box_w, box_h, marks.coloured);
    if (!box) continue;
    cv::rectangle(c.image(), *box, c.color(c.palette().grid), 1, cv::LINE_8);
    for (size_t i = 0; i < entries.size(); ++i) {
      /* Whole-pixel rows: the 1 px swatch lines keep their colour. */
      const double mid_y = box->y + kLegendPad + size.row * int(i) + size.row / 2;
      draw_swatch(c, entries[i].swatch, cv::Point2d(box->x + kLegendPad, mid_y));
      c.text(entries[i].label, box->x + kLegendPad + kLegendSwatch + kLegendGap,
             mid_y + size.row * 0.3, c.palette().text, Align::Left, size.font);
    }
    return;
  }
}

void render_cross_section(Canvas &c, const Settings &s, const Input &in) {
  const int w = c.width(), h = c.height();
  const CrossSectionFrame frame{cv::Point2d((w - 1) / 2.0, (h - 1) / 2.0),
                                cross_section_scale(s, w, h, in.points, in.count, in.fit)};
  const PipeFit *fit = in.fit;
  if (s.show_legend) draw_cross_section_legend(c, cross_section_marks(s, in));
  draw_walls(c, frame, fit, s.nominal_diameter_mm);
  if (fit && !fit->outlier_sectors.empty()) draw_outlier_sectors(c, frame, *fit);
  /* Camera axis. */
  const cv::Scalar axis = c.color(c.palette().axis);
  c.line(c.image(), frame.centre + cv::Point2d(-6, 0), frame.centre + cv::Point2d(6, 0), axis);
  c.line(c.image(), frame.centre + cv::Point2d(0, -6), frame.centre + cv::Point2d(0, 6), axis);
  const double dev_range = fit ? deviation_range(s, in, *fit) : s.deviation_range_mm;
  const auto counts = draw_cross_section_points(c, frame, in, dev_range);
  draw_scale_bar(c, frame.scale);
  if (fit) draw_deviation_legend(c, dev_range);
  if (s.show_text) draw_cross_section_text(c, in, s.nominal_diameter_mm, counts.first, counts.second);
}

/* ---- polar view ------------------------------------------------------------------------------ */

/* Distance from the camera axis to the fitted wall along direction theta (the wall's r(theta)
 * as 002 Fig. 7 plots it): |t u - c| = rho(phi) with the positive root; for the oval model rho
 * depends on the wall angle phi of the hit, refined by a few fixed-point steps. */
double wall_radius_at(const PipeFit &fit, double theta_rad) {
  const double ux = std::cos(theta_rad), uy = std::sin(theta_rad);
  const double cu = fit.center_x_mm * ux + fit.center_y_mm * uy;
  const double c2 = fit.center_x_mm * fit.center_x_mm + fit.center_y_mm * fit.center_y_mm;
  double rho = fit.wall_radius(theta_rad), t = std::nan("");
  for (int iteration = 0; iteration < (fit.shape == PipeShape::Round ? 1 : 4); ++iteration) {
    const double disc = cu * cu - c2 + rho * rho;
    if (disc < 0) return std::nan("");
    t = cu + std::sqrt(disc);
    rho = fit.wall_radius(std::atan2(t * uy - fit.center_y_mm, t * ux - fit.center_x_mm));
  }
  return t;
}

constexpr double kDegPerRad = 57.29577951308232;

/* The angle span [a_lo, a_hi] of an n-sample polar profile, in degrees: absurd or non-finite
 * grids fall back to 0 .. 360, an empty span widens to +-1 degree. */
void profile_angle_span(const PolarGrid &grid, size_t n, double &a_lo, double &a_hi) {
  a_lo = grid.angle_deg_at(0);
  a_hi = grid.angle_deg_at(double(n > 0 ? n - 1 : 0));
  if (!std::isfinite(a_lo) || !std::isfinite(a_hi) || std::abs(a_lo) > 1e6 ||
      std::abs(a_hi) > 1e6) {
    a_lo = 0;
    a_hi = 360;
  }
  if (a_hi < a_lo) std::swap(a_lo, a_hi);
  if (a_hi - a_lo < 1e-6) {
    a_lo -= 1;
    a_hi += 1;
  }
}

/* The fitted wall's r(theta) every half degree from -180 to 180, as (angle deg, radius mm);
 * its finite radii widen [rmin, rmax] so the fit stays in view. */
std::vector<cv::Point2d> fitted_wall_curve(const PipeFit &fit, double &rmin, double &rmax) {
  std::vector<cv::Point2d> wall;
  for (int k = 0; k <= 720; ++k) {
    const double a = -180.0 + k * 0.5;
    const double r = wall_radius_at(fit, a / kDegPerRad);
    wall.emplace_back(a, r);
    if (std::isfinite(r)) {
      rmin = std::min(rmin, r);
      rmax = std::max(rmax, r);
    }
  }
  return wall;
}

void render_polar(Canvas &c, const Settings &s, const Input &in) {
  const Palette &p = c.palette();
  const PlotArea area = plot_area(c.width(), c.height());
  const bool profile = in.kind == InputKind::PolarProfile;
  const size_t n = in.count;

  /* Angle and radius of every sample (NaN: no sample). */
  std::vector<double> angle(n), radius(n);
  size_t valid = 0, interpolated_count = 0;
  double rmin = INFINITY, rmax = -INFINITY;
  const PolarGrid grid = profile && in.profile && in.profile->polar ? *in.profile->polar
                                                                     : PolarGrid{};
  for (size_t i = 0; i < n; ++i) {
    double a = NAN, r = NAN;
    uint32_t flags = 0;
    if (profile) {
      const ProfileSample &smp = in.samples[i];
      a = grid.angle_deg_at(double(i));
      if (std::isfinite(smp.position)) r = grid.radius_at(smp.position);
      flags = smp.flags;
    } else {
      const CloudPoint &pt = in.points[i];
      if (sane_mm(pt)) {
        a = std::atan2(double(pt.y), double(pt.x)) * kDegPerRad;
        r = std::hypot(double(pt.x), double(pt.y));
      }
      flags = pt.flags;
    }
    if (!std::isfinite(r) || std::abs(r) > (profile ? kAbsurdPx : kAbsurdMm) ||
        !std::isfinite(a))
      r = NAN;
    angle[i] = a;
    radius[i] = r;
    if (std::isfinite(r)) {
      ++valid;
      if (flags & kFlagInterpolated) ++interpolated_count;
      rmin = std::min(rmin, r);
      rmax = std::max(rmax, r);
    }
  }

  /* x: the profile's angle span (clouds: -180 .. 180, image convention). */
  double a_lo = -180, a_hi = 180;
  if (profile) profile_angle_span(grid, n, a_lo, a_hi);
  const int x_ticks = std::max(2, area.width() / 70), y_ticks = std::max(2, area.height() / 45);
  Axis x = fixed_axis(a_lo, a_hi, x_ticks, {1, 2, 5, 10, 15, 30, 45, 90, 180, 360});

  /* The fitted wall's r(theta) joins the radius range, so the fit stays in view. */
  const PipeFit *fit = profile ? nullptr : in.fit;
  const std::vector<cv::Point2d> wall = fit ? fitted_wall_curve(*fit, rmin, rmax)
                                             : std::vector<cv::Point2d>{};
  const double nominal_r = profile ? 0 : s.nominal_diameter_mm / 2;
  if (nominal_r > 0) {
    rmin = std::min(rmin, nominal_r);
    rmax = std::max(rmax, nominal_r);
  }
  Axis y = nice_axis(std::isfinite(rmin) ? rmin : 0, std::isfinite(rmax) ? rmax : 1, y_ticks);
  x.px_lo = area.left;
  x.px_hi = area.right;
  y.px_lo = area.bottom;
  y.px_hi = area.top;

  const std::string y_title = profile ? "r (px)" : "r (mm)";
  draw_axes(c, area, x, y, "angle (deg)", y_title);

  cv::Mat plot = c.image()(area.rect());
  const cv::Point2d origin(area.left, area.top);
  auto to_px = [&](double a, double r) { return cv::Point2d(x.map(a), y.map(r)) - origin; };

  if (nominal_r > 0) {
    const double py = y.map(nominal_r) - area.top;
    for (double px = 0; px < area.width(); px += 10)
      c.line(plot, {px, py}, {std::min(px + 5, double(area.width() - 1)), py},
             c.color(p.nominal));
  }
  if (fit) {
    RunBuilder run(c, plot, c.color(p.wall));
    for (const cv::Point2d &wpt : wall) {
      if (std::isfinite(wpt.y))
        run.add(to_px(wpt.x, wpt.y));
      else
        run.flush();
    }
  }

  /* Interpolated samples: rings under the curve (drawn first so the curve stays whole). */
  const cv::Scalar interpolated = c.color(p.interpolated);
  if (n <= kMaxDots)
    for (size_t i = 0; i < n; ++i)
      if (std::isfinite(radius[i]) &&
          ((profile ? in.samples[i].flags : in.points[i].flags) & kFlagInterpolated))
        c.ring_marker(plot, to_px(angle[i], radius[i]), interpolated);
  /* The measured curve: consecutive samples joined, NaN leaves a gap. Clouds wrap at +-180:
   * a jump of more than 20 degrees between neighbours is a gap too. */
  const cv::Scalar data = c.color(p.data);
  if (profile || in.organized) {
    RunBuilder run(c, plot, data);
    double last_a = NAN;
    for (size_t i = 0; i < n; ++i) {
      if (!std::isfinite(radius[i])) {
        run.flush();
        last_a = NAN;
        continue;
      }
      if (!profile && std::isfinite(last_a) && std::abs(angle[i] - last_a) > 20) run.flush();
      run.add(to_px(angle[i], radius[i]));
      last_a = angle[i];
    }
  }
  const bool tiny = n > kMaxDots;
  const bool dots = !profile || n <= size_t(area.width() / 3);
  const cv::Scalar outlier = c.color(p.outlier);
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(radius[i])) continue;
    const uint32_t flags = profile ? in.samples[i].flags : in.points[i].flags;
    const cv::Point2d px = to_px(angle[i], radius[i]);
    const bool is_rejected = profile ? bool(flags & kFlagOutlier)
                                     : rejected(in.points[i], i, fit);
    if (is_rejected)
      c.dot(plot, px, outlier, tiny);
    else if (dots)
      c.dot(plot, px, data, tiny);
  }

  if (s.show_text) {
    draw_status(c, y_title, in.pts, valid, n, interpolated_count);
    if (fit) {
      char text[64];
      std::snprintf(text, sizeof text, "D %.2f mm", fit->diameter_mm());
      c.text(text, area.left + 6.0, area.top + 16.0, p.text);
    }
  }
}

/* ---- line view ------------------------------------------------------------------------------- */

void render_line(Canvas &c, const Settings &s, const Input &in) {
  const Palette &p = c.palette();
  const PlotArea area = plot_area(c.width(), c.height());
  const bool profile = in.kind == InputKind::PlainProfile;
  const size_t n = in.count;
  const int x_ticks = std::max(2, area.width() / 70), y_ticks = std::max(2, area.height() / 45);
  if (profile && !in.profile) return;

  /* Horizontal and vertical value of every sample (NaN: none). */
  std::vector<cv::Point2d> v(n, cv::Point2d(NAN, NAN));
  size_t valid = 0, interpolated_count = 0;
  Axis x, y;
  std::string x_title, y_title;
  if (profile) {
    /* Drawn where the stripe lies in the analysed image: columns -> (index, position),
     * rows -> (position, index); image axes, y down. */
    const bool columns = in.profile->geometry == ProfileGeometry::Columns;
    const double iw = in.profile->image_width, ih = in.profile->image_height;
    for (size_t i = 0; i < n; ++i) {
      const float pos = in.samples[i].position;
      if (!std::isfinite(pos) || std::abs(pos) > kAbsurdPx) continue;
      v[i] = columns ? cv::Point2d(double(i), pos) : cv::Point2d(pos, double(i));
      ++valid;
      if (in.samples[i].flags & kFlagInterpolated) ++interpolated_count;
    }
    const double x_extent = columns ? std::max(iw, double(n)) : iw;
    const double y_extent = columns ? ih : std::max(ih, double(n));
    x = fixed_axis(0, std::max(1.0, x_extent - 1), x_ticks);
    y = fixed_axis(0, std::max(1.0, y_extent - 1), y_ticks);
    x.px_lo = area.left;
    x.px_hi = area.right;
    y.px_lo = area.top; /* image rows grow downwards */
    y.px_hi = area.bottom;
    x_title = columns ? "column (px)" : "position x (px)";
    y_title = columns ? "position y (px)" : "row (px)";
  } else {
    double xmin = INFINITY, xmax = -INFINITY, zmin = INFINITY, zmax = -INFINITY;
    for (size_t i = 0; i < n; ++i) {
      const CloudPoint &pt = in.points[i];
      if (!sane_mm(pt)) continue;
      v[i] = cv::Point2d(pt.x, pt.z);
      ++valid;
      if (pt.flags & kFlagInterpolated) ++interpolated_count;
      xmin = std::min(xmin, double(pt.x));
      xmax = std::max(xmax, double(pt.x));
      zmin = std::min(zmin, double(pt.z));
      zmax = std::max(zmax, double(pt.z));
    }
    if (!valid) {
      xmin = zmin = 0;
      xmax = zmax = 1;
    }
    if (s.scale_mm_per_px > 0) {
      /* Equal axes at the requested scale: x centred on the line's axis (x = 0), z from the
       * lowest tick under the data. */
      const double half = area.width() * s.scale_mm_per_px / 2;
      x = fixed_axis(-half, half, x_ticks);
      const double z_step = nice_ceil_125(area.height() * s.scale_mm_per_px / y_ticks);
      /* The lowest point stays at least 5 % of a tick step above the bottom. */
      const double z_lo = std::floor((zmin - 0.05 * z_step) / z_step) * z_step;
      y = fixed_axis(z_lo, z_lo + area.height() * s.scale_mm_per_px, y_ticks);
      /* Pixel spans, not value spans, are equal: (W - 1) px between limits. */
      x.hi = x.lo + (area.width() - 1) * s.scale_mm_per_px;
      y.hi = y.lo + (area.height() - 1) * s.scale_mm_per_px;
    } else {
      x = s.range_mm > 0 ? fixed_axis(-s.range_mm / 2, s.range_mm / 2, x_ticks)
                         : nice_axis(xmin, xmax, x_ticks);
      y = nice_axis(std::min(zmin, zmax), zmax, y_ticks);
    }
    x.px_lo = area.left;
    x.px_hi = area.right;
    y.px_lo = area.bottom; /* height up */
    y.px_hi = area.top;
    x_title = "x (mm)";
    y_title = "z (mm)";
  }

  draw_axes(c, area, x, y, x_title, y_title);
  cv::Mat plot = c.image()(area.rect());
  const cv::Point2d origin(area.left, area.top);
  auto to_px = [&](const cv::Point2d &q) { return cv::Point2d(x.map(q.x), y.map(q.y)) - origin; };

  const cv::Scalar interpolated = c.color(p.interpolated);
  if (n <= kMaxDots)
    for (size_t i = 0; i < n; ++i)
      if (std::isfinite(v[i].x) &&
          ((profile ? in.samples[i].flags : in.points[i].flags) & kFlagInterpolated))
        c.ring_marker(plot, to_px(v[i]), interpolated);
  const cv::Scalar data = c.color(p.data);
  if (profile || in.organized) { /* organized clouds keep the order along the line */
    RunBuilder run(c, plot, data);
    for (size_t i = 0; i < n; ++i) {
      if (std::isfinite(v[i].x))
        run.add(to_px(v[i]));
      else
        run.flush();
    }
  }
  const bool tiny = n > kMaxDots;
  const bool dots = !profile || n <= size_t(area.width() / 3);
  const cv::Scalar outlier = c.color(p.outlier);
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i].x)) continue;
    const uint32_t flags = profile ? in.samples[i].flags : in.points[i].flags;
    const cv::Point2d px = to_px(v[i]);
    if (flags & kFlagOutlier)
      c.dot(plot, px, outlier, tiny);
    else if (dots)
      c.dot(plot, px, data, tiny);
  }

  if (s.show_text) draw_status(c, y_title, in.pts, valid, n, interpolated_count);
}

}  // namespace

bool drawable(const PipeFit &fit) {
  return fit.valid && std::isfinite(fit.center_x_mm) && std::isfinite(fit.center_y_mm) &&
         std::isfinite(fit.radius_mm) && fit.radius_mm > 0 && fit.radius_mm < kAbsurdMm &&
         std::abs(fit.center_x_mm) < kAbsurdMm && std::abs(fit.center_y_mm) < kAbsurdMm &&
         std::isfinite(fit.oval_cos_mm) && std::isfinite(fit.oval_sin_mm) &&
         std::abs(fit.oval_cos_mm) + std::abs(fit.oval_sin_mm) < fit.radius_mm;
}

double cross_section_scale(const Settings &settings, int width, int height,
                           const CloudPoint *points, size_t count, const PipeFit *fit) {
  if (settings.scale_mm_per_px > 0) return settings.scale_mm_per_px;
  double range = settings.range_mm;
  if (!(range > 0)) {
    double reach = 0;
    for (size_t i = 0; i < count; ++i)
      if (sane_mm(points[i]))
        reach = std::max(reach, std::hypot(double(points[i].x), double(points[i].y)));
    double cx = 0, cy = 0;
    if (fit) {
      cx = fit->center_x_mm;
      cy = fit->center_y_mm;
      double rho = 0;
      for (int k = 0; k < 360; ++k) rho = std::max(rho, fit->wall_radius(k * CV_PI / 180));
      reach = std::max(reach, std::hypot(cx, cy) + rho);
    }
    const double nominal = settings.nominal_diameter_mm;
    if (nominal > 0) reach = std::max(reach, std::hypot(cx, cy) + nominal / 2);
    /* 10 % margin, then a round number so the scale does not twitch from frame to frame. */
    range = reach > 0 ? nice_ceil_fine(1.1 * reach) : 100.0;
  }
  const double half_px = std::max(1.0, 0.5 * std::min(width, height) - kCrossSectionInset);
  return range / half_px;
}

double scale_bar_mm(double scale_mm_per_px, int width) {
  return nice_floor_125(scale_mm_per_px * width / 4.0);
}

void render(cv::Mat &image, const PixelLayout &layout, View view, const Settings &settings,
            const Input &input) {
  Canvas canvas(image, layout, settings.theme);
  canvas.clear();
  if (input.count > 0 && !input.samples && !input.points) return;
  switch (view) {
    case View::CrossSection: render_cross_section(canvas, settings, input); break;
    case View::Polar: render_polar(canvas, settings, input); break;
    case View::Line: render_line(canvas, settings, input); break;
    case View::Auto: break;
  }
}

}  // namespace laser3d::plot
