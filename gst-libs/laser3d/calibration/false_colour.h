// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: colour pictures of 16-bit maps (heightmap's range images, multiviewstereo's depth
 * maps), which look black in any viewer as they are: value v means offset + scale x v mm, 0 = no
 * data. The picture maps the values with OpenCV's TURBO colour map between `lo` and `hi` (no data
 * is black) and puts a bar on the right whose ticks, at round millimetre steps, are labelled. */
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace laser3d {

struct FalseColourTick {
  double value_mm = 0; /* the label */
  int y = 0;           /* its row in the picture */
};

struct FalseColourPicture {
  cv::Mat bgr;                       /* map + bar, CV_8UC3 */
  double lo_mm = 0, hi_mm = 0;       /* the values of the bar's bottom and top colours */
  int bar_x = 0, bar_width = 0;      /* the bar's columns */
  int bar_top = 0, bar_bottom = 0;   /* rows: hi at bar_top, lo at bar_bottom - 1 */
  std::vector<FalseColourTick> ticks;
  size_t valid = 0;                  /* cells with data */
};

/* `values`: CV_16UC1. lo/hi NaN: the 1st and 99th percentiles of the values with data (equal:
 * hi = lo + 1). The bar needs the map to be at least 60 rows high for three ticks: shorter maps
 * are padded at the bottom. */
FalseColourPicture false_colour_picture(const cv::Mat &values, double offset_mm, double scale_mm,
                                        double lo_mm, double hi_mm, const std::string &title);

/* The picture's PNG, written atomically; throws CalibrationError (WriteFailed). */
void save_false_colour_png(const FalseColourPicture &picture, const std::string &path);
/* Any image OpenCV encodes as PNG (8 or 16 bits, 1 or 3 channels), written atomically; throws
 * CalibrationError (WriteFailed). */
void save_png_atomically(const cv::Mat &image, const std::string &path);

}  // namespace laser3d
