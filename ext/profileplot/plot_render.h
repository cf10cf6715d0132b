// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* profileplot's renderer: draws profiles and point clouds into an 8-bit RGB-family image with
 * OpenCV (cv::Mat header over the mapped video frame). Nothing here knows GStreamer pads or
 * buffers; the element (gstprofileplot.cpp) maps the data and calls render().
 *
 * Geometry of the drawings (documented in docs/elements/profileplot.md, asserted by
 * tests/elements/test_profileplot.cpp):
 *  - cross-section: pixel = frame centre + (x, y) / scale, frame centre = ((W-1)/2, (H-1)/2),
 *    x right and y down as in the camera image (the camera frame of docs/formats.md), equal axes.
 *  - polar and line views: a plot area whose pixel columns kPlotLeft .. W-kPlotRight and rows
 *    kPlotTop .. H-kPlotBottom span the axis limits exactly.
 */
#pragma once

#include <laser3d/geometry/pipe_fit.h>
#include <laser3d/gst/media.h>

#include <opencv2/core.hpp>

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace laser3d::plot {

enum class View { Auto, CrossSection, Polar, Line };
enum class Theme { Light, Dark };

/* What arrives on the sink pad, as far as choosing a view goes. */
enum class InputKind { PolarProfile, PlainProfile, CameraCloud, ScanCloud };

const char *to_string(View view);
const char *to_string(InputKind kind);
/* The view `auto` picks: polar profiles -> polar, plain profiles -> line, camera-frame clouds ->
 * cross-section, scan-frame clouds -> line. */
View auto_view(InputKind kind);
bool view_supports(View view, InputKind kind);
/* One line naming what a view accepts, for refusals. */
std::string describe_view_inputs(View view);

/* Plot area margins of the polar and line views, px. */
inline constexpr int kPlotLeft = 56;
inline constexpr int kPlotRight = 16;
inline constexpr int kPlotTop = 24;
inline constexpr int kPlotBottom = 36;
/* Cross-section auto scale: `range` mm maps to half the smaller frame side minus this, px. */
inline constexpr int kCrossSectionInset = 8;
/* Values beyond these are treated as corrupt (hostile or broken input) and not drawn. */
inline constexpr double kAbsurdMm = 1e6;
inline constexpr double kAbsurdPx = 1e7;
/* Above this many points a point is one pixel instead of an anti-aliased dot. */
inline constexpr size_t kMaxDots = 20000;

struct Settings {
  View view = View::Auto;
  double scale_mm_per_px = 0;     /* 0 = auto (from range) */
  double range_mm = 0;            /* 0 = auto (from the data) */
  double nominal_diameter_mm = 0; /* 0 = no nominal circle */
  double deviation_range_mm = 0;  /* colour-map half range; 0 = auto */
  Theme theme = Theme::Light;
  bool show_text = true;
  bool show_legend = true; /* cross-section: the legend of the marks drawn, bottom right */
};

/* Byte offsets of red, green and blue within a pixel, the pixel size (3 or 4); any other byte
 * (alpha or padding) is written as 255. */
struct PixelLayout {
  int red = 0, green = 1, blue = 2;
  int channels = 3;
};

/* A 1-2-5 value not above v (the scale bar's length), and the smallest of
 * {1, 1.2, 1.5, 2, 2.5, 3, 4, 5, 6, 8} x 10^k not below v (auto ranges). */
double nice_floor_125(double v);
double nice_ceil_fine(double v);

/* The cross-section's scale, mm per output px, for these settings and data. */
double cross_section_scale(const Settings &settings, int width, int height,
                           const CloudPoint *points, size_t count, const PipeFit *fit);
/* A fit profileplot can draw: valid, with a finite, sane centre and radius. */
bool drawable(const PipeFit &fit);
/* The scale bar's length in mm: the largest 1-2-5 length not longer than a quarter of the
 * frame width. */
double scale_bar_mm(double scale_mm_per_px, int width);

struct Input {
  InputKind kind = InputKind::CameraCloud;
  const ProfileSample *samples = nullptr; /* profiles */
  const CloudPoint *points = nullptr;     /* clouds */
  size_t count = 0;
  const ProfileInfo *profile = nullptr;   /* profile caps (geometry, image size, polar grid) */
  bool organized = true;                  /* clouds: points are in profile order (join them) */
  const PipeFit *fit = nullptr;           /* clouds from conetriangulate: its pipe-fit meta */
  std::string fit_reason;                 /* why a pipe-fit meta carries no usable fit */
  GstClockTime pts = GST_CLOCK_TIME_NONE;
};

/* Draws `input` with `view` (resolved: not Auto, and view_supports(view, input.kind)) over the
 * whole image. image: CV_8UC3 or CV_8UC4 with the given layout. */
void render(cv::Mat &image, const PixelLayout &layout, View view, const Settings &settings,
            const Input &input);

}  // namespace laser3d::plot
