// SPDX-License-Identifier: LGPL-2.1-or-later
/* laser3d-depth-view: a colour picture of a multiviewstereo depth map, with a scale bar in mm.
 *
 *   laser3d-depth-view --input depth.png --output depth-colour.png [--scale 0.02] [--offset 0]
 *                      [--min MM] [--max MM] [--title TEXT]
 *
 * The input is the element's GRAY16_LE output saved as a 16-bit PNG (pngenc after videoconvert
 * to GRAY16_BE): depth = offset + scale * value mm, 0 = no depth (multiviewstereo's depth-scale
 * and depth-offset; the caps carry them). Depths are mapped with OpenCV's TURBO colour map
 * between --min and --max (default: the 1st and 99th percentiles of the valid depths), no depth
 * is black; the bar on the right is labelled in mm. Written atomically.
 */
#include <laser3d/calib_file.h>

#include "tool_args.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace laser3d;

namespace {

void usage(FILE *out) {
  std::fprintf(out,
               "usage: laser3d-depth-view --input DEPTH.png --output PICTURE.png [options]\n"
               "  --input FILE     16-bit PNG of a multiviewstereo depth map (0 = no depth)\n"
               "  --output FILE    colour picture (PNG)\n"
               "  --scale MM       mm per level (multiviewstereo depth-scale, 0.02)\n"
               "  --offset MM      depth of level 0 (multiviewstereo depth-offset, 0)\n"
               "  --min MM         depth of the first colour (default: 1st percentile)\n"
               "  --max MM         depth of the last colour (default: 99th percentile)\n"
               "  --title TEXT     caption above the bar\n"
               "  -h, --help\n");
}

}  // namespace

int main(int argc, char **argv) {
  std::string input, output, title = "depth, mm";
  double scale = 0.02, offset = 0, lo = NAN, hi = NAN;
  tools::ArgParser args("laser3d-depth-view", usage);
  args.text("--input", &input)
      .text("--output", &output)
      .number("--scale",
              [&](double v) {
                if (!(v > 0)) throw tools::UsageError("--scale must be positive", true);
                scale = v;
              })
      .number("--offset", &offset)
      .number("--min", &lo)
      .number("--max", &hi)
      .text("--title", &title);
  if (const auto status = args.parse(argc, argv)) return *status;
  if (input.empty() || output.empty()) return args.usage_error("--input and --output are required");

  const cv::Mat raw = cv::imread(input, cv::IMREAD_UNCHANGED);
  if (raw.empty()) {
    std::fprintf(stderr, "laser3d-depth-view: %s: cannot read the image\n", input.c_str());
    return 1;
  }
  if (raw.type() != CV_16UC1) {
    std::fprintf(stderr, "laser3d-depth-view: %s: expected a 16-bit single-channel PNG, got %d channel(s) of %d bytes\n",
                 input.c_str(), raw.channels(), int(raw.elemSize1()));
    return 1;
  }
  std::vector<double> depths;
  for (int y = 0; y < raw.rows; ++y)
    for (int x = 0; x < raw.cols; ++x)
      if (const uint16_t v = raw.at<uint16_t>(y, x)) depths.push_back(offset + scale * v);
  if (depths.empty()) {
    std::fprintf(stderr, "laser3d-depth-view: %s: no pixel has a depth\n", input.c_str());
    return 1;
  }
  std::sort(depths.begin(), depths.end());
  if (!std::isfinite(lo)) lo = depths[depths.size() / 100];
  if (!std::isfinite(hi)) hi = depths[depths.size() - 1 - depths.size() / 100];
  if (!(hi > lo)) hi = lo + 1;

  /* the picture: the map, then a bar of 90 px on the right */
  const int bar = 90;
  cv::Mat picture(raw.rows, raw.cols + bar, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat index(raw.rows, raw.cols, CV_8U), valid(raw.rows, raw.cols, CV_8U);
  for (int y = 0; y < raw.rows; ++y)
    for (int x = 0; x < raw.cols; ++x) {
      const uint16_t v = raw.at<uint16_t>(y, x);
      const double d = offset + scale * v;
      index.at<uint8_t>(y, x) = uint8_t(std::clamp((d - lo) / (hi - lo) * 255.0, 0.0, 255.0));
      valid.at<uint8_t>(y, x) = v ? 255 : 0;
    }
  cv::Mat colour;
  cv::applyColorMap(index, colour, cv::COLORMAP_TURBO);
  colour.copyTo(picture(cv::Rect(0, 0, raw.cols, raw.rows)), valid);
  const int top = 30, bottom = raw.rows - 20, x0 = raw.cols + 12, w = 18;
  cv::Mat ramp(bottom - top, 1, CV_8U);
  for (int i = 0; i < ramp.rows; ++i) ramp.at<uint8_t>(i) = uint8_t(255 - 255 * i / std::max(1, ramp.rows - 1));
  cv::Mat ramp_colour;
  cv::applyColorMap(ramp, ramp_colour, cv::COLORMAP_TURBO);
  cv::resize(ramp_colour, ramp_colour, cv::Size(w, ramp.rows), 0, 0, cv::INTER_NEAREST);
  ramp_colour.copyTo(picture(cv::Rect(x0, top, w, ramp.rows)));
  cv::putText(picture, title, cv::Point(raw.cols + 4, 18), cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(255, 255, 255), 1,
              cv::LINE_AA);
  /* ticks at round millimetre steps */
  const double span = hi - lo;
  double step = std::pow(10.0, std::floor(std::log10(span / 5)));
  if (span / step > 10) step *= 2.5;
  if (span / step > 10) step *= 2;
  for (double t = std::ceil(lo / step) * step; t <= hi + 1e-9; t += step) {
    const int y = int(std::lround(bottom - 1 - (t - lo) / span * (ramp.rows - 1)));
    cv::line(picture, cv::Point(x0 + w, y), cv::Point(x0 + w + 5, y), cv::Scalar(255, 255, 255), 1);
    char label[32];
    std::snprintf(label, sizeof label, "%.0f", t);
    cv::putText(picture, label, cv::Point(x0 + w + 8, y + 4), cv::FONT_HERSHEY_SIMPLEX, 0.38,
                cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  std::vector<uchar> bytes;
  cv::imencode(".png", picture, bytes);
  std::string error;
  if (!write_file_atomically(
          output, [&](FILE *f) { return std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size(); }, &error)) {
    std::fprintf(stderr, "laser3d-depth-view: %s: %s\n", output.c_str(), error.c_str());
    return 1;
  }
  std::printf("%s: %zu pixels with depth, %.1f .. %.1f mm (colours %.1f .. %.1f mm)\n", output.c_str(), depths.size(),
              depths.front(), depths.back(), lo, hi);
  return 0;
}
