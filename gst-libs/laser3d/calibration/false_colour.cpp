// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "false_colour.h"

#include <laser3d/core/atomic_file.h>
#include <laser3d/core/calib_error.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace laser3d {

namespace {

constexpr int kBar = 90;        /* columns right of the map: bar, ticks, labels */
constexpr int kMinRows = 120;   /* room for the title and three ticks */

/* Round tick steps (1, 2.5, 5 x 10^k) giving 3 to 10 ticks over the span. */
double tick_step(double span) {
  double step = std::pow(10.0, std::floor(std::log10(span / 5)));
  if (span / step > 10) step *= 2.5;
  if (span / step > 10) step *= 2;
  return step;
}

}  // namespace

FalseColourPicture false_colour_picture(const cv::Mat &values, double offset_mm, double scale_mm,
                                        double lo_mm, double hi_mm, const std::string &title) {
  CV_Assert(values.type() == CV_16UC1);
  FalseColourPicture out;
  std::vector<double> data;
  for (int y = 0; y < values.rows; ++y)
    for (int x = 0; x < values.cols; ++x)
      if (const uint16_t v = values.at<uint16_t>(y, x)) data.push_back(offset_mm + scale_mm * v);
  out.valid = data.size();
  if (!data.empty() && (!std::isfinite(lo_mm) || !std::isfinite(hi_mm))) {
    std::sort(data.begin(), data.end());
    if (!std::isfinite(lo_mm)) lo_mm = data[data.size() / 100];
    if (!std::isfinite(hi_mm)) hi_mm = data[data.size() - 1 - data.size() / 100];
  }
  if (!std::isfinite(lo_mm)) lo_mm = 0;
  if (!(hi_mm > lo_mm)) hi_mm = lo_mm + 1;
  out.lo_mm = lo_mm;
  out.hi_mm = hi_mm;

  const int rows = std::max(values.rows, kMinRows);
  out.bgr = cv::Mat(rows, values.cols + kBar, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat index(values.rows, values.cols, CV_8U), valid(values.rows, values.cols, CV_8U);
  for (int y = 0; y < values.rows; ++y)
    for (int x = 0; x < values.cols; ++x) {
      const uint16_t v = values.at<uint16_t>(y, x);
      const double d = offset_mm + scale_mm * v;
      index.at<uint8_t>(y, x) =
          uint8_t(std::lround(std::clamp((d - lo_mm) / (hi_mm - lo_mm) * 255.0, 0.0, 255.0)));
      valid.at<uint8_t>(y, x) = v ? 255 : 0;
    }
  cv::Mat colour;
  cv::applyColorMap(index, colour, cv::COLORMAP_TURBO);
  colour.copyTo(out.bgr(cv::Rect(0, 0, values.cols, values.rows)), valid);

  out.bar_top = 30;
  out.bar_bottom = rows - 20;
  out.bar_x = values.cols + 12;
  out.bar_width = 18;
  const int n = out.bar_bottom - out.bar_top;
  cv::Mat ramp(n, 1, CV_8U);
  for (int i = 0; i < n; ++i) ramp.at<uint8_t>(i) = uint8_t(std::lround(255.0 - 255.0 * i / (n - 1)));
  cv::Mat ramp_colour;
  cv::applyColorMap(ramp, ramp_colour, cv::COLORMAP_TURBO);
  cv::resize(ramp_colour, ramp_colour, cv::Size(out.bar_width, n), 0, 0, cv::INTER_NEAREST);
  ramp_colour.copyTo(out.bgr(cv::Rect(out.bar_x, out.bar_top, out.bar_width, n)));
  const cv::Scalar white(255, 255, 255);
  cv::putText(out.bgr, title, cv::Point(values.cols + 4, 18), cv::FONT_HERSHEY_SIMPLEX, 0.4, white,
              1, cv::LINE_AA);
  const double span = hi_mm - lo_mm, step = tick_step(span);
  for (double t = std::ceil(lo_mm / step) * step; t <= hi_mm + 1e-9 * span; t += step) {
    const int y = int(std::lround(out.bar_bottom - 1 - (t - lo_mm) / span * (n - 1)));
    if (std::abs(t) < 1e-9 * step) t = 0; /* no "-0" label */
    out.ticks.push_back({t, y});
    const int x1 = out.bar_x + out.bar_width;
    cv::line(out.bgr, cv::Point(x1, y), cv::Point(x1 + 5, y), white, 1);
    char label[32];
    std::snprintf(label, sizeof label, step < 1 ? "%.1f" : "%.0f", t);
    cv::putText(out.bgr, label, cv::Point(x1 + 8, y + 4), cv::FONT_HERSHEY_SIMPLEX, 0.38, white, 1,
                cv::LINE_AA);
  }
  return out;
}

void save_false_colour_png(const FalseColourPicture &picture, const std::string &path) {
  save_png_atomically(picture.bgr, path);
}

void save_png_atomically(const cv::Mat &image, const std::string &path) {
  std::vector<uchar> png;
  try {
    cv::imencode(".png", image, png);
  } catch (const cv::Exception &e) {
    throw CalibrationError(CalibrationError::Kind::WriteFailed, path, "", e.err);
  }
  std::string error;
  if (!write_file_atomically(
          path, [&](FILE *f) { return std::fwrite(png.data(), 1, png.size(), f) == png.size(); },
          &error))
    throw CalibrationError(CalibrationError::Kind::WriteFailed, path, "", error);
}

}  // namespace laser3d
