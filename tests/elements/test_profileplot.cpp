// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* profileplot: known inputs are drawn and the pixels are measured.
 *
 * Geometry under test (docs/elements/profileplot.md):
 *  - cross-section: pixel = ((W-1)/2, (H-1)/2) + (x, y) / scale, x right, y down; auto scale
 *    maps nice_ceil(1.1 * reach) mm to min(W, H)/2 - 8 px; scale bar = the largest 1-2-5 length
 *    not longer than W/4.
 *  - polar and line views: the axis limits span pixel columns 56 .. W-17 and rows 24 .. H-37.
 */
#include <laser3d/geometry/pipe_fit.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>
#include <laser3d/gst/meta.h>
#include <laser3d/gst/pipe_fit_structure.h>

#include <gst/check/gstharness.h>
#include <gst/video/video.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "test_util.h"

using namespace laser3d;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/* The documented plot area of the polar and line views. */
constexpr int kLeft = 56, kRight = 16, kTop = 24, kBottom = 36;

struct Rgb {
  int r, g, b;
};

/* An output frame as plain RGB, whatever the negotiated format. */
struct Image {
  int width = 0, height = 0;
  std::string format;
  std::vector<Rgb> pixels;
  const Rgb &at(int x, int y) const { return pixels[size_t(y) * size_t(width) + size_t(x)]; }
};

Image image_from(GstBuffer *buffer, GstCaps *caps) {
  Image img;
  GstVideoInfo info;
  EXPECT_TRUE(gst_video_info_from_caps(&info, caps));
  GstVideoFrame frame;
  if (!gst_video_frame_map(&frame, &info, buffer, GST_MAP_READ)) {
    ADD_FAILURE() << "cannot map the output frame";
    return img;
  }
  img.width = GST_VIDEO_INFO_WIDTH(&info);
  img.height = GST_VIDEO_INFO_HEIGHT(&info);
  img.format = GST_VIDEO_INFO_NAME(&info);
  const GstVideoFormatInfo *f = info.finfo;
  const int pstride = GST_VIDEO_FORMAT_INFO_PSTRIDE(f, 0);
  const int ro = GST_VIDEO_FORMAT_INFO_POFFSET(f, GST_VIDEO_COMP_R);
  const int go = GST_VIDEO_FORMAT_INFO_POFFSET(f, GST_VIDEO_COMP_G);
  const int bo = GST_VIDEO_FORMAT_INFO_POFFSET(f, GST_VIDEO_COMP_B);
  const auto *data = static_cast<const uint8_t *>(GST_VIDEO_FRAME_PLANE_DATA(&frame, 0));
  const int stride = GST_VIDEO_FRAME_PLANE_STRIDE(&frame, 0);
  img.pixels.resize(size_t(img.width) * size_t(img.height));
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const uint8_t *p = data + size_t(y) * size_t(stride) + size_t(x) * size_t(pstride);
      img.pixels[size_t(y) * size_t(img.width) + size_t(x)] = {p[ro], p[go], p[bo]};
    }
  gst_video_frame_unmap(&frame);
  return img;
}

/* Light theme colours are told apart by hue, never by exact value (anti-aliasing). */
bool is_data_blue(const Rgb &c) { return c.b > c.r + 60 && c.b > 120; }
bool is_wall_green(const Rgb &c) { return c.g > c.r + 50 && c.g > c.b + 50; }
bool is_grey(const Rgb &c) {
  return std::abs(c.r - c.g) < 12 && std::abs(c.g - c.b) < 12 && c.r > 90 && c.r < 215;
}
bool is_orange(const Rgb &c) { return c.r > 200 && c.g > 80 && c.g < 190 && c.b < 110; }

/* A harness around one profileplot. Errors and warnings it posts are collected. */
class Plot {
 public:
  explicit Plot(const std::string &props, const char *sink_caps = "video/x-raw,format=RGB") {
    h_ = gst_harness_new_parse(("profileplot " + props).c_str());
    bus_ = gst_bus_new();
    gst_element_set_bus(h_->element, bus_);
    if (sink_caps) gst_harness_set_sink_caps_str(h_, sink_caps);
  }
  ~Plot() {
    h_.reset();
    gst_bus_set_flushing(bus_, TRUE);
    gst_object_unref(bus_);
  }
  Plot(const Plot &) = delete;
  Plot &operator=(const Plot &) = delete;

  GstHarness *harness() { return h_; }
  GstElement *element() { return test::harness_element(h_, "profileplot"); }
  void set_caps(GstCaps *caps) { gst_harness_set_src_caps(h_, caps); }

  GstFlowReturn push(GstBuffer *buffer) { return gst_harness_push(h_, buffer); }

  /* Pushes one buffer and returns the frame it became. */
  Image render(GstBuffer *buffer) {
    EXPECT_EQ(push(buffer), GST_FLOW_OK) << errors();
    return pull();
  }
  Image pull() {
    BufferPtr out(gst_harness_pull(h_));
    if (!out) {
      ADD_FAILURE() << "no output frame";
      return {};
    }
    CapsPtr caps(gst_pad_get_current_caps(h_->sinkpad));
    return image_from(out.get(), caps.get());
  }

  /* Text of every ERROR (or WARNING) message posted so far. */
  std::string messages(GstMessageType type) {
    while (GstMessage *m = gst_bus_pop(bus_)) {
      if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR || GST_MESSAGE_TYPE(m) == GST_MESSAGE_WARNING) {
        GError *err = nullptr;
        gchar *debug = nullptr;
        if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR)
          gst_message_parse_error(m, &err, &debug);
        else
          gst_message_parse_warning(m, &err, &debug);
        (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR ? errors_ : warnings_) +=
            std::string(err->message) + "\n";
        g_error_free(err);
        g_free(debug);
      }
      gst_message_unref(m);
    }
    return type == GST_MESSAGE_ERROR ? errors_ : warnings_;
  }
  std::string errors() { return messages(GST_MESSAGE_ERROR); }
  std::string warnings() { return messages(GST_MESSAGE_WARNING); }

 private:
  test::HarnessPtr h_;
  GstBus *bus_;
  std::string errors_, warnings_;
};

GstCaps *cloud_caps(int points, CloudFrame frame = CloudFrame::Camera, bool organized = true) {
  CloudInfo info;
  info.organized = organized;
  info.points = organized ? points : 0;
  info.frame = frame;
  info.fps_n = 30;
  return info.to_caps();
}

ProfileInfo polar_profile_info(int samples) {
  ProfileInfo info;
  info.samples = samples;
  info.geometry = ProfileGeometry::Polar;
  info.image_width = samples;
  info.image_height = 256;
  info.polar = PolarGrid{319.5, 239.5, 40.0, 0.75, -180.0, 360.0 / samples};
  return info;
}

/* Ring of n points of radius r around (cx, cy), z = 80 mm; `nan_from..nan_to` (deg, image
 * convention) left empty. */
GstBuffer *ring_cloud(int n, double r, double cx = 0, double cy = 0, double nan_from = 1e9,
                      double nan_to = -1e9) {
  GstBuffer *b = new_cloud_buffer(n);
  CloudView v(b, GST_MAP_WRITE);
  for (int i = 0; i < n; ++i) {
    const double a_deg = -180.0 + 360.0 * i / n;
    if (a_deg >= nan_from && a_deg < nan_to) continue;
    const double a = a_deg * kPi / 180;
    v[size_t(i)] = CloudPoint{float(cx + r * std::cos(a)), float(cy + r * std::sin(a)), 80.0f,
                              100.0f, 0};
  }
  return b;
}

GstBuffer *profile_buffer(const std::vector<float> &positions,
                          const std::vector<uint32_t> &flags = {}) {
  GstBuffer *b = new_profile_buffer(int(positions.size()));
  ProfileView v(b, GST_MAP_WRITE);
  for (size_t i = 0; i < positions.size(); ++i) {
    v[i].position = positions[i];
    v[i].strength = std::isfinite(positions[i]) ? 80.0f : 0.0f;
    v[i].width = 3.0f;
    v[i].flags = flags.empty() ? 0u : flags[i];
  }
  return b;
}

void attach_fit(GstBuffer *buffer, const PipeFit &fit) {
  GstStructure *s = add_structure_meta(buffer, kPipeFitMeta);
  ASSERT_NE(s, nullptr);
  pipe_fit_to_structure(fit, s);
}

PipeFit round_fit(double cx, double cy, double radius, int samples) {
  PipeFit fit;
  fit.valid = true;
  fit.shape = PipeShape::Round;
  fit.samples = samples;
  fit.points = fit.inliers = samples;
  fit.radius_mm = radius;
  fit.radius_error_mm = 0.01;
  fit.center_x_mm = cx;
  fit.center_y_mm = cy;
  fit.nominal_diameter_mm = 2 * radius;
  fit.sigma_mm = fit.rms_mm = 0.05;
  return fit;
}

/* Algebraic (Kasa) circle fit of pixel centres: x^2 + y^2 + D x + E y + F = 0. */
struct Circle {
  double cx = 0, cy = 0, r = 0;
  size_t n = 0;
};
Circle fit_circle(const std::vector<Eigen::Vector2d> &pts) {
  Circle c;
  c.n = pts.size();
  if (pts.size() < 3) return c;
  Eigen::MatrixXd a(pts.size(), 3);
  Eigen::VectorXd rhs(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) {
    a(Eigen::Index(i), 0) = pts[i].x();
    a(Eigen::Index(i), 1) = pts[i].y();
    a(Eigen::Index(i), 2) = 1;
    rhs(Eigen::Index(i)) = -(pts[i].squaredNorm());
  }
  const Eigen::Vector3d def = a.colPivHouseholderQr().solve(rhs);
  c.cx = -def(0) / 2;
  c.cy = -def(1) / 2;
  c.r = std::sqrt(c.cx * c.cx + c.cy * c.cy - def(2));
  return c;
}

/* Pixels selected by `pick` whose distance from (cx, cy) lies in [r0, r1]. */
template <class Pick>
std::vector<Eigen::Vector2d> pixels_in_annulus(const Image &img, double cx, double cy, double r0,
                                               double r1, Pick pick) {
  std::vector<Eigen::Vector2d> out;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const double d = std::hypot(x - cx, y - cy);
      if (d >= r0 && d <= r1 && pick(img.at(x, y))) out.emplace_back(x, y);
    }
  return out;
}

/* Ink-weighted mean distance of ink from the centre within [r0, r1]. */
double mean_ink_radius(const Image &img, double cx, double cy, double r0, double r1) {
  double sum = 0, weight = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const double d = std::hypot(x - cx, y - cy);
      if (d < r0 || d > r1) continue;
      const Rgb &c = img.at(x, y);
      const double ink = 255.0 * 3 - (c.r + c.g + c.b);
      sum += ink * d;
      weight += ink;
    }
  return weight > 0 ? sum / weight : 0;
}

/* The mean row of data-coloured pixels in column x of the plot area (NaN: none). */
double data_row(const Image &img, int x) {
  double sum = 0;
  int n = 0;
  for (int y = kTop + 1; y < img.height - kBottom - 1; ++y)
    if (is_data_blue(img.at(x, y))) {
      sum += y;
      ++n;
    }
  return n ? sum / n : std::nan("");
}

double plot_x(const Image &img, double v, double lo, double hi) {
  return kLeft + (v - lo) / (hi - lo) * (img.width - 1 - kRight - kLeft);
}
double plot_y_down(const Image &img, double v, double lo, double hi) {
  return kTop + (v - lo) / (hi - lo) * (img.height - 1 - kBottom - kTop);
}

/* The scale-bar rule written independently: the largest of 1, 2, 5 x 10^k mm whose length in
 * px is at most a quarter of the frame width. */
double expected_bar_mm(double scale, int width) {
  double best = 0;
  for (int k = -4; k <= 6; ++k)
    for (double m : {1.0, 2.0, 5.0}) {
      const double mm = m * std::pow(10.0, k);
      if (mm / scale <= width / 4.0 + 1e-9) best = std::max(best, mm);
    }
  return best;
}

/* ---- cross-section ---------------------------------------------------------------------- */

TEST(ProfilePlot, RingOfPointsAtExpectedPixelRadius) {
  for (double scale : {0.25, 0.5}) {
    Plot plot("scale=" + std::to_string(scale) + " show-text=false");
    plot.set_caps(cloud_caps(720));
    const Image img = plot.render(ring_cloud(720, 50.0));
    ASSERT_EQ(img.width, 640);
    ASSERT_EQ(img.height, 480);
    const double cx = 319.5, cy = 239.5, expected = 50.0 / scale;
    const double measured = mean_ink_radius(img, cx, cy, 0.5 * expected, 1.5 * expected);
    EXPECT_NEAR(measured, expected, 0.5) << "scale " << scale;
    const Circle c = fit_circle(pixels_in_annulus(img, cx, cy, 0.5 * expected, 1.5 * expected,
                                                  is_data_blue));
    EXPECT_NEAR(c.cx, cx, 0.3);
    EXPECT_NEAR(c.cy, cy, 0.3);
    EXPECT_NEAR(c.r, expected, 0.5);
    /* The ring is closed: ink in every 10-degree sector. */
    for (int sector = 0; sector < 36; ++sector) {
      const double a = (sector * 10 + 5) * kPi / 180;
      bool ink = false;
      for (double d = expected - 3; d <= expected + 3; d += 0.5)
        ink |= is_data_blue(img.at(int(std::lround(cx + d * std::cos(a))),
                                   int(std::lround(cy + d * std::sin(a)))));
      EXPECT_TRUE(ink) << "sector " << sector;
    }
  }
}

TEST(ProfilePlot, CrossSectionAxesFollowTheCameraImage) {
  /* x right, y down: a ring centred at (+20, -10) mm lies right of and above the centre. */
  Plot plot("scale=0.25 show-text=false");
  plot.set_caps(cloud_caps(720));
  const Image img = plot.render(ring_cloud(720, 30.0, 20.0, -10.0));
  const Circle c = fit_circle(pixels_in_annulus(img, 319.5 + 80, 239.5 - 40, 60, 180,
                                                is_data_blue));
  EXPECT_NEAR(c.cx, 319.5 + 80, 0.3);
  EXPECT_NEAR(c.cy, 239.5 - 40, 0.3);
  EXPECT_NEAR(c.r, 120, 0.5);
}

TEST(ProfilePlot, AutoScaleUsesARoundRange) {
  /* reach 50 mm -> 1.1 x 50 = 55 -> range 60 mm over 480/2 - 8 = 232 px. */
  Plot plot("show-text=false");
  plot.set_caps(cloud_caps(720));
  const Image img = plot.render(ring_cloud(720, 50.0));
  const double expected = 50.0 * 232.0 / 60.0;
  EXPECT_NEAR(mean_ink_radius(img, 319.5, 239.5, 0.5 * expected, 1.5 * expected), expected, 0.5);
  /* range=100: 100 mm over 232 px, whatever the data. */
  Plot ranged("range=100 show-text=false");
  ranged.set_caps(cloud_caps(720));
  const Image img2 = ranged.render(ring_cloud(720, 50.0));
  const double expected2 = 50.0 * 232.0 / 100.0;
  EXPECT_NEAR(mean_ink_radius(img2, 319.5, 239.5, 0.5 * expected2, 1.5 * expected2), expected2,
              0.5);
}

/* The longest run of dark pixels in one row of the bottom-left corner: the scale bar. */
int scale_bar_run(const Image &img) {
  int best = 0;
  for (int y = img.height - 30; y < img.height; ++y) {
    int run = 0;
    for (int x = 0; x < img.width / 2; ++x) {
      const Rgb &c = img.at(x, y);
      run = (c.r < 90 && c.g < 90 && c.b < 90) ? run + 1 : 0;
      best = std::max(best, run);
    }
  }
  return best;
}

TEST(ProfilePlot, ScaleBarLengthIsItsLabelTimesScale) {
  /* Scales on both sides of the rule's boundaries (W/4 vs W/3 or W/5 give other lengths). */
  for (double scale : {0.3, 0.33, 0.05, 0.07, 1.4, 1.7}) {
    Plot plot("scale=" + std::to_string(scale));
    plot.set_caps(cloud_caps(720));
    const Image img = plot.render(ring_cloud(720, 20.0));
    const double bar_mm = expected_bar_mm(scale, img.width);
    ASSERT_GT(bar_mm, 0);
    EXPECT_NEAR(scale_bar_run(img), bar_mm / scale, 1.0) << "scale " << scale;
  }
  /* 0.3 mm/px: 20 mm = 66.7 px; 0.33: 50 mm = 151.5 px; 0.05: 5 mm = 100 px; 0.07: 10 mm =
   * 142.9 px; 1.4: 200 mm = 142.9 px; 1.7: 200 mm = 117.6 px. */
  EXPECT_EQ(expected_bar_mm(0.3, 640), 20.0);
  EXPECT_EQ(expected_bar_mm(0.33, 640), 50.0);
  EXPECT_EQ(expected_bar_mm(0.05, 640), 5.0);
  EXPECT_EQ(expected_bar_mm(0.07, 640), 10.0);
  EXPECT_EQ(expected_bar_mm(1.4, 640), 200.0);
  EXPECT_EQ(expected_bar_mm(1.7, 640), 200.0);
}

TEST(ProfilePlot, FittedWallAndNominalCircleDrawnWhereTheFitSays) {
  Plot plot("scale=0.25 show-text=false nominal-diameter=100");
  plot.set_caps(cloud_caps(720));
  GstBuffer *b = new_cloud_buffer(720); /* no points: only the overlay */
  attach_fit(b, round_fit(6.0, -4.0, 45.0, 720));
  const Image img = plot.render(b);
  const double fx = 319.5 + 6.0 / 0.25, fy = 239.5 - 4.0 / 0.25;
  const Circle wall = fit_circle(pixels_in_annulus(img, fx, fy, 150, 195, is_wall_green));
  ASSERT_GT(wall.n, 500u) << "the wall is drawn all around";
  EXPECT_NEAR(wall.cx, fx, 0.3);
  EXPECT_NEAR(wall.cy, fy, 0.3);
  EXPECT_NEAR(wall.r, 45.0 / 0.25, 0.5);
  /* The nominal 100 mm pipe: dashed, around the fitted centre, radius 200 px. */
  const auto dashes = pixels_in_annulus(img, fx, fy, 190, 210, is_grey);
  ASSERT_GT(dashes.size(), 300u);
  const Circle nominal = fit_circle(dashes);
  EXPECT_NEAR(nominal.cx, fx, 0.5);
  EXPECT_NEAR(nominal.cy, fy, 0.5);
  EXPECT_NEAR(nominal.r, 200, 0.7);
  /* Dashed: about half of the circle is ink. */
  int inked = 0;
  for (int k = 0; k < 720; ++k) {
    const double a = k * kPi / 360;
    bool ink = false;
    for (double d = 198.5; d <= 201.5; d += 0.5)
      ink |= is_grey(img.at(int(std::lround(fx + d * std::cos(a))),
                            int(std::lround(fy + d * std::sin(a)))));
    inked += ink;
  }
  EXPECT_GT(inked, 720 * 0.35);
  EXPECT_LT(inked, 720 * 0.75);
}

TEST(ProfilePlot, WithoutAFitNoWallIsDrawn) {
  Plot plot("scale=0.25 show-text=false");
  plot.set_caps(cloud_caps(720));
  GstBuffer *b = new_cloud_buffer(720);
  PipeFit invalid;
  invalid.valid = false;
  invalid.reason = "too few points";
  attach_fit(b, invalid);
  const Image img = plot.render(b);
  size_t green = 0;
  for (const Rgb &c : img.pixels) green += is_wall_green(c);
  EXPECT_EQ(green, 0u);
}

/* ---- the cross-section legend ---------------------------------------------------------------- */

/* Where the documented legend may lie at 640x480: bottom right, below the deviation bar
 * (0.7 H + 10), right of the frame's middle and outside the circle auto scale keeps the data in
 * ((min(W, H) / 2 - 8) / 1.1 px around the centre). */
bool in_legend_corner(const Image &img, int x, int y) {
  const double ring = (std::min(img.width, img.height) / 2.0 - 8) / 1.1;
  return x >= img.width / 2 && y >= int(img.height * 0.7) + 10 &&
         std::hypot(x - (img.width - 1) / 2.0, y - (img.height - 1) / 2.0) >= ring;
}

/* The legend's frame: the bounding box of the light grid colour in the corner. */
struct Box {
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
  bool empty() const { return x1 < x0; }
};
Box legend_frame(const Image &img) {
  Box b;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const Rgb &c = img.at(x, y);
      if (in_legend_corner(img, x, y) && c.r == 226 && c.g == 226 && c.b == 226) {
        b.x0 = std::min(b.x0, x), b.y0 = std::min(b.y0, y);
        b.x1 = std::max(b.x1, x), b.y1 = std::max(b.y1, y);
      }
    }
  return b;
}

/* Pixels of the swatch column (left 4 .. 22 px inside the frame, left of the labels). */
template <class Pick>
size_t swatch_pixels(const Image &img, const Box &b, Pick pick) {
  size_t n = 0;
  for (int y = b.y0 + 1; y < b.y1; ++y)
    for (int x = b.x0 + 3; x <= std::min(b.x1 - 1, b.x0 + 23); ++x) n += pick(img.at(x, y));
  return n;
}

bool is_white(const Rgb &c) { return c.r == 255 && c.g == 255 && c.b == 255; }

/* Renders `make()` with and without the legend; asserts that the legend changes nothing
 * outside its corner and that without it the corner is empty. Returns the frame with it. */
template <class Make>
Image render_with_and_without_legend(const std::string &props, Make make) {
  Plot with(props), without(props + " legend=false");
  with.set_caps(cloud_caps(720));
  without.set_caps(cloud_caps(720));
  const Image a = with.render(make()), b = without.render(make());
  EXPECT_EQ(a.width, 640);
  EXPECT_EQ(a.height, 480);
  size_t outside_changed = 0, corner_changed = 0, corner_ink_without = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      const Rgb &p = a.at(x, y), &q = b.at(x, y);
      const bool same = p.r == q.r && p.g == q.g && p.b == q.b;
      if (in_legend_corner(a, x, y)) {
        corner_changed += !same;
        corner_ink_without += !is_white(q);
      } else {
        outside_changed += !same;
      }
    }
  EXPECT_EQ(outside_changed, 0u) << "the legend must not touch the data area";
  EXPECT_EQ(corner_ink_without, 0u) << "legend=false draws nothing in the corner";
  EXPECT_GT(corner_changed, 300u) << "the legend is drawn in the corner";
  return a;
}

GstBuffer *fit_only() {
  GstBuffer *b = new_cloud_buffer(720); /* no points: only the overlay */
  attach_fit(b, round_fit(6.0, -4.0, 40.0, 720));
  return b;
}

TEST(ProfilePlot, LegendNamesTheWallAndNominalCircleWhenDrawn) {
  const Image with_nominal = render_with_and_without_legend(
      "scale=0.25 show-text=false nominal-diameter=85", [] { return fit_only(); });
  const Image no_nominal =
      render_with_and_without_legend("scale=0.25 show-text=false", [] { return fit_only(); });
  const Box a = legend_frame(with_nominal), b = legend_frame(no_nominal);
  ASSERT_FALSE(a.empty());
  ASSERT_FALSE(b.empty());
  /* Rows: camera axis, wall, nominal against camera axis, wall: one row more. */
  EXPECT_GT(a.y1 - a.y0, b.y1 - b.y0 + 8);
  EXPECT_GT(swatch_pixels(with_nominal, a, is_wall_green), 20u) << "the wall's green swatch";
  EXPECT_GT(swatch_pixels(no_nominal, b, is_wall_green), 20u);
  /* The dashed grey swatch (3 dashes of 5-6 px) on top of the axis cross's anti-aliasing. */
  EXPECT_GE(swatch_pixels(with_nominal, a, is_grey), swatch_pixels(no_nominal, b, is_grey) + 12)
      << "the nominal circle's grey swatch";
  /* No points: no point swatch (data blue, deviation blue/red). */
  EXPECT_EQ(swatch_pixels(with_nominal, a, is_data_blue), 0u);
}

TEST(ProfilePlot, LegendWithoutAFitHasNoWallEntry) {
  const Image img = render_with_and_without_legend("scale=0.25 show-text=false", [] {
    GstBuffer *b = ring_cloud(720, 40.0, 6.0, -4.0);
    PipeFit invalid;
    invalid.valid = false;
    invalid.reason = "too few points";
    attach_fit(b, invalid);
    return b;
  });
  const Box box = legend_frame(img);
  ASSERT_FALSE(box.empty());
  size_t green = 0;
  for (const Rgb &c : img.pixels) green += is_wall_green(c);
  EXPECT_EQ(green, 0u) << "no wall, no wall entry";
  EXPECT_GT(swatch_pixels(img, box, is_data_blue), 4u) << "the point swatch";
}

TEST(ProfilePlot, LegendLeftOutOfTinyFramesWithoutHarm) {
  for (const char *size : {"width=64 height=64", "width=64 height=480", "width=200 height=150"}) {
    Plot with(std::string("show-text=false nominal-diameter=85 ") + size);
    Plot without(std::string("show-text=false nominal-diameter=85 legend=false ") + size);
    with.set_caps(cloud_caps(720));
    without.set_caps(cloud_caps(720));
    const Image a = with.render(fit_only()), b = without.render(fit_only());
    ASSERT_EQ(a.pixels.size(), b.pixels.size()) << size;
    size_t differ = 0;
    for (size_t i = 0; i < a.pixels.size(); ++i)
      differ += a.pixels[i].r != b.pixels[i].r || a.pixels[i].g != b.pixels[i].g ||
                a.pixels[i].b != b.pixels[i].b;
    EXPECT_EQ(differ, 0u) << size << ": no room, no legend";
  }
}

TEST(ProfilePlot, DeviationsColouredBySign) {
  /* Ring of radius 50 with +1 mm (outward) for 0..90 deg and -1 mm (inward) for 180..270. */
  const int n = 720;
  GstBuffer *b = new_cloud_buffer(n);
  std::vector<double> dev(n, 0.0);
  {
    CloudView v(b, GST_MAP_WRITE);
    for (int i = 0; i < n; ++i) {
      const double a_deg = -180.0 + 0.5 * i, a = a_deg * kPi / 180;
      const double a360 = a_deg < 0 ? a_deg + 360 : a_deg;
      if (a360 >= 0 && a360 < 90) dev[size_t(i)] = 1.0;
      if (a360 >= 180 && a360 < 270) dev[size_t(i)] = -1.0;
      const double r = 50 + dev[size_t(i)];
      v[size_t(i)] = CloudPoint{float(r * std::cos(a)), float(r * std::sin(a)), 80, 100, 0};
    }
  }
  attach_fit(b, round_fit(0, 0, 50, n)); /* no deviation array: profileplot measures them */
  Plot plot("scale=0.2 show-text=false deviation-range=1");
  plot.set_caps(cloud_caps(n));
  const Image img = plot.render(b);
  auto colour_at = [&](double a_deg, double r_mm) {
    const double a = a_deg * kPi / 180;
    return img.at(int(std::lround(319.5 + r_mm / 0.2 * std::cos(a))),
                  int(std::lround(239.5 + r_mm / 0.2 * std::sin(a))));
  };
  const Rgb out = colour_at(45, 51), in = colour_at(225, 49), on = colour_at(135, 50);
  EXPECT_GT(out.r, out.b + 80) << "outward is red";
  EXPECT_GT(in.b, in.r + 80) << "inward is blue";
  EXPECT_LT(std::abs(on.r - on.b), 30) << "on the wall is neutral";

  /* The fit's own deviation array wins over the geometry: all points say "inward". */
  GstBuffer *b2 = ring_cloud(n, 50.0);
  PipeFit fit = round_fit(0, 0, 50, n);
  fit.deviation_mm.assign(size_t(n), -0.8f);
  attach_fit(b2, fit);
  const Image img2 = plot.render(b2);
  const Rgb p = img2.at(int(std::lround(319.5 + 250 * std::cos(kPi / 4))),
                        int(std::lround(239.5 + 250 * std::sin(kPi / 4))));
  EXPECT_GT(p.b, p.r + 60);
  /* The legend: outward (red) at the top, inward (blue) at the bottom. */
  const Rgb top = img.at(640 - 52, int(480 * 0.3) + 2), bottom = img.at(640 - 52, int(480 * 0.7) - 2);
  EXPECT_GT(top.r, top.b + 80);
  EXPECT_GT(bottom.b, bottom.r + 80);
}

TEST(ProfilePlot, RejectedPointsGreyWithoutAFitColouredWithIt) {
  const int n = 720;
  auto flagged_ring = [&] {
    GstBuffer *b = ring_cloud(n, 50.0);
    CloudView v(b, GST_MAP_WRITE);
    for (int i = 0; i < 60; ++i) v[size_t(i)].flags = kFlagOutlier; /* -180 .. -150.5 deg */
    return b;
  };
  Plot plot("scale=0.2 show-text=false deviation-range=1");
  plot.set_caps(cloud_caps(n));
  const double a = -165 * kPi / 180;
  const int px = int(std::lround(319.5 + 250 * std::cos(a))),
            py = int(std::lround(239.5 + 250 * std::sin(a)));
  const Image plain = plot.render(flagged_ring());
  EXPECT_TRUE(is_grey(plain.at(px, py))) << "rejected, no fit: grey";
  EXPECT_TRUE(is_data_blue(plain.at(int(std::lround(319.5 + 250)), 240)) ||
              is_data_blue(plain.at(int(std::lround(319.5 + 250)), 239)))
      << "the others keep the data colour";
  /* With a fit whose deviation array says -1 mm there (a dent the fit rejected): blue. */
  GstBuffer *b = flagged_ring();
  PipeFit fit = round_fit(0, 0, 50, n);
  fit.deviation_mm.assign(size_t(n), 0.0f);
  for (int i = 0; i < 60; ++i) fit.deviation_mm[size_t(i)] = -1.0f;
  attach_fit(b, fit);
  const Image fitted = plot.render(b);
  EXPECT_GT(fitted.at(px, py).b, fitted.at(px, py).r + 80);
}

TEST(ProfilePlot, NanPointsLeaveAGapInTheRing) {
  Plot plot("scale=0.25 show-text=false");
  plot.set_caps(cloud_caps(720));
  const Image img = plot.render(ring_cloud(720, 50.0, 0, 0, 90.0, 120.0));
  for (int a_deg = -175; a_deg < 180; a_deg += 5) {
    const double a = a_deg * kPi / 180;
    bool ink = false;
    for (double d = 196; d <= 204; d += 0.5)
      ink |= is_data_blue(img.at(int(std::lround(319.5 + d * std::cos(a))),
                                 int(std::lround(239.5 + d * std::sin(a)))));
    if (a_deg >= 92 && a_deg <= 118) {
      EXPECT_FALSE(ink) << a_deg << " deg is in the gap";
    } else if (a_deg <= 88 || a_deg >= 122) {
      EXPECT_TRUE(ink) << a_deg << " deg has points";
    }
  }
}

/* ---- polar view ------------------------------------------------------------------------- */

/* Profile positions for radius r px on the grid of polar_profile_info (40 + 0.75 * row). */
float row_for_radius(double r) { return float((r - 40.0) / 0.75); }

TEST(ProfilePlot, PolarStepAppearsAtTheRightAngle) {
  const int n = 720; /* -180 .. 179.5 deg, 0.5 deg per sample */
  std::vector<float> pos(n);
  for (int i = 0; i < n; ++i) pos[size_t(i)] = row_for_radius(-180.0 + 0.5 * i < 30.0 ? 171 : 178);
  Plot plot("show-text=false");
  ProfileInfo info = polar_profile_info(n);
  plot.set_caps(info.to_caps());
  const Image img = plot.render(profile_buffer(pos));
  const double x_step = plot_x(img, 29.75, -180.0, 179.5);
  const int left_probe = int(x_step) - 6, right_probe = int(x_step) + 7;
  const double y_low = data_row(img, left_probe), y_high = data_row(img, right_probe);
  ASSERT_TRUE(std::isfinite(y_low) && std::isfinite(y_high));
  EXPECT_GT(y_low, y_high + 100) << "178 px is drawn above 171 px";
  /* The jump: first column whose curve is nearer the high level. */
  int jump = -1;
  for (int x = kLeft + 1; x < img.width - kRight - 1; ++x) {
    const double y = data_row(img, x);
    if (std::isfinite(y) && std::abs(y - y_high) < std::abs(y - y_low)) {
      jump = x;
      break;
    }
  }
  EXPECT_NEAR(jump, x_step, 1.5);
  /* Levels are flat away from the step. */
  for (int x : {kLeft + 5, int(x_step) - 30})
    EXPECT_NEAR(data_row(img, x), y_low, 1.0);
  for (int x : {int(x_step) + 30, img.width - kRight - 5})
    EXPECT_NEAR(data_row(img, x), y_high, 1.0);
}

TEST(ProfilePlot, PolarNanSamplesLeaveGapsAndInterpolatedAreMarked) {
  const int n = 720;
  std::vector<float> pos(n);
  std::vector<uint32_t> flags(n, 0);
  for (int i = 0; i < n; ++i) {
    const double a = -180.0 + 0.5 * i;
    pos[size_t(i)] = row_for_radius(172 + 2 * std::cos(a * kPi / 180));
    if (a >= -80 && a < -50) pos[size_t(i)] = kNaN; /* samples 200..259 */
    if (a >= 60 && a < 63) flags[size_t(i)] = kFlagInterpolated;
  }
  Plot plot("show-text=false");
  plot.set_caps(polar_profile_info(n).to_caps());
  const Image img = plot.render(profile_buffer(pos, flags));
  const double gap_first = plot_x(img, -80.5, -180, 179.5), gap_last = plot_x(img, -50, -180, 179.5);
  for (int x = kLeft + 2; x < img.width - kRight - 2; ++x) {
    const bool has = std::isfinite(data_row(img, x));
    if (x > gap_first + 1.5 && x < gap_last - 1.5) {
      EXPECT_FALSE(has) << "column " << x << " lies in the NaN gap";
    } else if (x < gap_first - 1.5 || x > gap_last + 1.5) {
      EXPECT_TRUE(has) << "column " << x;
    }
  }
  /* Orange rings around the interpolated samples only. */
  double sum = 0;
  int count = 0;
  for (int y = kTop; y < img.height - kBottom; ++y)
    for (int x = kLeft; x < img.width - kRight; ++x)
      if (is_orange(img.at(x, y))) {
        sum += x;
        ++count;
      }
  ASSERT_GT(count, 10);
  EXPECT_NEAR(sum / count, plot_x(img, 61.25, -180, 179.5), 2.0);
}

TEST(ProfilePlot, PolarViewOfCloudShowsRadiusAndFittedWall) {
  /* Off-centre pipe (centre 4 mm along x): the radius around the camera axis is
   * r(theta) = c.u + sqrt(R^2 - |c|^2 + (c.u)^2), 54 mm at 0 deg, 46 mm at 180 deg. */
  const int n = 720;
  const double cx = 4, cy = 0, radius = 50;
  GstBuffer *b = new_cloud_buffer(n);
  {
    CloudView v(b, GST_MAP_WRITE);
    for (int i = 0; i < n; ++i) {
      const double phi = (-180.0 + 0.5 * i) * kPi / 180;
      v[size_t(i)] = CloudPoint{float(cx + radius * std::cos(phi)),
                                float(cy + radius * std::sin(phi)), 80, 100, 0};
    }
  }
  /* A fit 2 mm wider than the points, so wall and points are told apart. */
  attach_fit(b, round_fit(cx, cy, radius + 2, n));
  Plot plot("view=polar show-text=false");
  plot.set_caps(cloud_caps(n));
  const Image img = plot.render(b);
  const int x0 = int(std::lround(plot_x(img, 0, -180, 180)));
  const int x90 = int(std::lround(plot_x(img, 90, -180, 180)));
  const double y0 = data_row(img, x0), y180 = data_row(img, kLeft + 2);
  ASSERT_TRUE(std::isfinite(y0) && std::isfinite(y180));
  EXPECT_LT(y0, y180 - 200) << "54 mm is drawn far above 46 mm";
  /* Linear radius axis: y(r) through the two measured levels predicts the others. */
  auto wall_r = [&](double theta_deg, double rr) {
    const double cu = cx * std::cos(theta_deg * kPi / 180) + cy * std::sin(theta_deg * kPi / 180);
    return cu + std::sqrt(rr * rr - cx * cx - cy * cy + cu * cu);
  };
  const double theta_left = -180.0 + (kLeft + 2 - kLeft) * 360.0 / (img.width - 1 - kRight - kLeft);
  const double r_left = wall_r(theta_left, radius);
  auto y_of = [&](double r) { return y180 + (y0 - y180) * (r - r_left) / (54.0 - r_left); };
  EXPECT_NEAR(data_row(img, x90), y_of(wall_r(90, radius)), 2.0);
  /* The fitted wall (green) at 0 deg: 56 mm. */
  double sum = 0;
  int count = 0;
  for (int y = kTop + 1; y < img.height - kBottom - 1; ++y)
    if (is_wall_green(img.at(x0, y))) {
      sum += y;
      ++count;
    }
  ASSERT_GT(count, 0);
  EXPECT_NEAR(sum / count, y_of(wall_r(0, radius + 2)), 1.5);
}

/* ---- line view -------------------------------------------------------------------------- */

TEST(ProfilePlot, LineProfileDrawnWhereTheStripeLiesInTheImage) {
  /* geometry=columns, 640x480 image: stripe at row 300, row 240 for columns 200..319. */
  ProfileInfo info;
  info.samples = 640;
  info.geometry = ProfileGeometry::Columns;
  info.image_width = 640;
  info.image_height = 480;
  std::vector<float> pos(640);
  for (int i = 0; i < 640; ++i) pos[size_t(i)] = (i >= 200 && i < 320) ? 240.0f : 300.0f;
  Plot plot("show-text=false");
  plot.set_caps(info.to_caps());
  const Image img = plot.render(profile_buffer(pos));
  for (int column : {20, 150, 260, 400, 600}) {
    const double x = plot_x(img, column, 0, 639);
    const double expected = plot_y_down(img, (column >= 200 && column < 320) ? 240 : 300, 0, 479);
    EXPECT_NEAR(data_row(img, int(std::lround(x))), expected, 1.0) << "column " << column;
  }
}

TEST(ProfilePlot, LineViewOfCloudHasEqualAxesAtTheScale) {
  /* A 30 mm high, 40 mm wide block on the belt (z = 0), x from -100 to 100 mm. */
  const int n = 401;
  GstBuffer *b = new_cloud_buffer(n);
  {
    CloudView v(b, GST_MAP_WRITE);
    for (int i = 0; i < n; ++i) {
      const double x = -100 + 0.5 * i;
      v[size_t(i)] = CloudPoint{float(x), 500.0f, float(std::abs(x) <= 20 ? 30 : 0), 100, 0};
    }
  }
  Plot plot("scale=0.5 show-text=false");
  plot.set_caps(cloud_caps(n, CloudFrame::Scan));
  const Image img = plot.render(b);
  const int x_belt = int(std::lround(plot_x(img, 0, -142, 141.5))) - 60; /* x = -30 mm */
  const int x_top = int(std::lround(plot_x(img, 0, -142, 141.5)));      /* x = 0 */
  const double belt = data_row(img, x_belt), top = data_row(img, x_top);
  ASSERT_TRUE(std::isfinite(belt) && std::isfinite(top));
  EXPECT_NEAR(belt - top, 30 / 0.5, 1.0) << "30 mm up = 60 px at 0.5 mm/px";
  /* The plateau is 40 mm = 80 px wide. */
  int plateau = 0;
  for (int x = kLeft + 1; x < img.width - kRight - 1; ++x) {
    const double y = data_row(img, x);
    plateau += std::isfinite(y) && std::abs(y - top) < 2;
  }
  EXPECT_NEAR(plateau, 80, 3);
}

/* ---- stream behaviour ------------------------------------------------------------------- */

TEST(ProfilePlot, TimestampsAndFlagsPassThrough) {
  Plot plot("");
  plot.set_caps(cloud_caps(720));
  for (int k = 0; k < 3; ++k) {
    GstBuffer *b = ring_cloud(720, 40.0);
    GST_BUFFER_PTS(b) = 1234567890 + k * GST_SECOND / 30;
    GST_BUFFER_DTS(b) = 1234567000 + k * GST_SECOND / 30;
    GST_BUFFER_DURATION(b) = GST_SECOND / 30;
    GST_BUFFER_OFFSET(b) = 17 + k;
    if (k == 0) GST_BUFFER_FLAG_SET(b, GST_BUFFER_FLAG_DISCONT);
    ASSERT_EQ(plot.push(b), GST_FLOW_OK);
    BufferPtr out(gst_harness_pull(plot.harness()));
    ASSERT_TRUE(out);
    EXPECT_EQ(GST_BUFFER_PTS(out.get()), 1234567890 + k * GST_SECOND / 30);
    EXPECT_EQ(GST_BUFFER_DTS(out.get()), 1234567000 + k * GST_SECOND / 30);
    EXPECT_EQ(GST_BUFFER_DURATION(out.get()), GST_SECOND / 30);
    EXPECT_EQ(GST_BUFFER_OFFSET(out.get()), guint64(17 + k));
    EXPECT_EQ(GST_BUFFER_FLAG_IS_SET(out.get(), GST_BUFFER_FLAG_DISCONT), k == 0);
  }
  EXPECT_EQ(gst_harness_buffers_received(plot.harness()), 3u) << "one frame per buffer";
  CapsPtr caps(gst_pad_get_current_caps(plot.harness()->sinkpad));
  int n = 0, d = 0;
  ASSERT_TRUE(gst_structure_get_fraction(gst_caps_get_structure(caps.get(), 0), "framerate", &n, &d));
  EXPECT_EQ(n, 30) << "the input frame rate is kept";
  EXPECT_EQ(d, 1);
}

TEST(ProfilePlot, SizeFromPropertiesOrDownstream) {
  {
    Plot plot("width=320 height=200", "video/x-raw,format=RGB");
    plot.set_caps(cloud_caps(720));
    const Image img = plot.render(ring_cloud(720, 40.0));
    EXPECT_EQ(img.width, 320);
    EXPECT_EQ(img.height, 200);
    EXPECT_EQ(img.format, "RGB");
  }
  {
    Plot plot("width=320 height=200", "video/x-raw,format=BGRx,width=800,height=600");
    plot.set_caps(cloud_caps(720));
    const Image img = plot.render(ring_cloud(720, 40.0));
    EXPECT_EQ(img.width, 800) << "downstream caps that fix the size win";
    EXPECT_EQ(img.height, 600);
    EXPECT_EQ(img.format, "BGRx");
  }
  {
    /* Without downstream preference the first format is BGRx (ximagesink's). */
    Plot plot("", nullptr);
    plot.set_caps(cloud_caps(720));
    const Image img = plot.render(ring_cloud(720, 40.0));
    EXPECT_EQ(img.format, "BGRx");
    EXPECT_EQ(img.width, 640);
    EXPECT_EQ(img.height, 480);
  }
}

TEST(ProfilePlot, EveryFormatDrawsTheSamePicture) {
  Image reference;
  for (const char *format : {"RGB", "BGRx", "RGBA", "BGRA", "xRGB", "ABGR", "BGR"}) {
    Plot plot("width=200 height=150 theme=dark",
              (std::string("video/x-raw,format=") + format).c_str());
    plot.set_caps(cloud_caps(720));
    GstBuffer *b = ring_cloud(720, 40.0);
    attach_fit(b, round_fit(2, 1, 40.5, 720));
    GST_BUFFER_PTS(b) = GST_SECOND;
    const Image img = plot.render(b);
    ASSERT_EQ(img.format, format);
    if (reference.pixels.empty()) {
      reference = img;
      continue;
    }
    ASSERT_EQ(img.pixels.size(), reference.pixels.size());
    size_t differing = 0;
    for (size_t i = 0; i < img.pixels.size(); ++i)
      differing += img.pixels[i].r != reference.pixels[i].r ||
                   img.pixels[i].g != reference.pixels[i].g ||
                   img.pixels[i].b != reference.pixels[i].b;
    EXPECT_EQ(differing, 0u) << format;
  }
}

TEST(ProfilePlot, SettingsChangeWhilePlaying) {
  Plot plot("width=320 height=240", nullptr);
  plot.set_caps(cloud_caps(720));
  Image img = plot.render(ring_cloud(720, 40.0));
  EXPECT_EQ(img.at(2, 2).r, 255) << "light theme";
  g_object_set(plot.element(), "theme", 1 /* dark */, "width", 400, nullptr);
  img = plot.render(ring_cloud(720, 40.0));
  EXPECT_LT(img.at(2, 2).r, 40) << "dark theme from the next frame on";
  EXPECT_EQ(img.width, 400) << "renegotiated to the new width";
  EXPECT_EQ(img.height, 240);
  /* show-text=false: the text block's corner is empty. */
  auto text_ink = [](const Image &i) {
    int ink = 0;
    for (int y = 0; y < 60; ++y)
      for (int x = 0; x < 100; ++x) ink += i.at(x, y).r > 100;
    return ink;
  };
  EXPECT_GT(text_ink(img), 20);
  g_object_set(plot.element(), "show-text", FALSE, nullptr);
  img = plot.render(ring_cloud(720, 40.0));
  EXPECT_EQ(text_ink(img), 0);
}

/* ---- refusals --------------------------------------------------------------------------- */

TEST(ProfilePlot, UnsupportedViewIsRefusedAtNegotiation) {
  Plot plot("view=cross-section");
  plot.set_caps(polar_profile_info(720).to_caps());
  EXPECT_EQ(plot.push(profile_buffer(std::vector<float>(720, 100.0f))),
            GST_FLOW_NOT_NEGOTIATED);
  const std::string errors = plot.errors();
  EXPECT_NE(errors.find("view=cross-section cannot draw a polar laser profile"),
            std::string::npos)
      << errors;
  EXPECT_NE(errors.find("frame=camera"), std::string::npos) << "names what it accepts";

  Plot line("view=polar");
  line.set_caps(cloud_caps(10, CloudFrame::Scan));
  EXPECT_EQ(line.push(new_cloud_buffer(10)), GST_FLOW_NOT_NEGOTIATED);
  EXPECT_NE(line.errors().find("view=polar cannot draw a point cloud (frame=scan)"),
            std::string::npos);
}

TEST(ProfilePlot, MalformedCapsAreRefusedWithTheReason) {
  Plot plot("");
  GstCaps *caps = gst_caps_from_string(
      "application/x-laser-profile, version=(int)1, samples=(int)720, geometry=(string)polar, "
      "width=(int)720, height=(int)256");
  plot.set_caps(caps);
  EXPECT_NE(plot.push(profile_buffer(std::vector<float>(720, 1.0f))), GST_FLOW_OK);
  EXPECT_NE(plot.errors().find("polar profile caps need center-x"), std::string::npos);

  Plot version("");
  version.set_caps(gst_caps_from_string("application/x-point-cloud, version=(int)2"));
  EXPECT_NE(version.push(new_cloud_buffer(3)), GST_FLOW_OK);
  EXPECT_NE(version.errors().find("version 2 is not supported"), std::string::npos);
}

TEST(ProfilePlot, BufferSizeDisagreeingWithCapsIsAnError) {
  Plot plot("");
  plot.set_caps(polar_profile_info(720).to_caps());
  EXPECT_EQ(plot.push(profile_buffer(std::vector<float>(719, 100.0f))), GST_FLOW_ERROR);
  EXPECT_NE(plot.errors().find("caps say 720 samples"), std::string::npos);

  Plot cloud("");
  cloud.set_caps(cloud_caps(720));
  EXPECT_EQ(cloud.push(new_cloud_buffer(700)), GST_FLOW_ERROR);
  EXPECT_NE(cloud.errors().find("caps say 720"), std::string::npos);

  Plot partial("");
  partial.set_caps(cloud_caps(0, CloudFrame::Camera, false));
  EXPECT_EQ(partial.push(gst_buffer_new_allocate(nullptr, 30, nullptr)), GST_FLOW_ERROR);
  EXPECT_NE(partial.errors().find("not a whole number"), std::string::npos);
}

TEST(ProfilePlot, DownstreamWithoutRgbIsRefusedClearly) {
  Plot plot("", "video/x-raw,format=GRAY8");
  plot.set_caps(cloud_caps(720));
  EXPECT_EQ(plot.push(ring_cloud(720, 40.0)), GST_FLOW_NOT_NEGOTIATED);
  const std::string errors = plot.errors();
  EXPECT_NE(errors.find("downstream accepts none of the frames profileplot draws"),
            std::string::npos)
      << errors;
  EXPECT_NE(errors.find("videoconvert"), std::string::npos);
}

TEST(ProfilePlot, UnsupportedViewWhilePlayingWarnsOnceAndKeepsDrawing) {
  Plot plot("show-text=false");
  plot.set_caps(polar_profile_info(720).to_caps());
  std::vector<float> pos(720, row_for_radius(172));
  const Image before = plot.render(profile_buffer(pos));
  g_object_set(plot.element(), "view", 1 /* cross-section */, nullptr);
  const Image after1 = plot.render(profile_buffer(pos));
  const Image after2 = plot.render(profile_buffer(pos));
  const std::string warnings = plot.warnings();
  EXPECT_NE(warnings.find("view=cross-section cannot draw a polar laser profile; drawing "
                          "view=polar"),
            std::string::npos)
      << warnings;
  EXPECT_EQ(std::count(warnings.begin(), warnings.end(), '\n'), 1) << "warned once";
  EXPECT_TRUE(plot.errors().empty());
  size_t differing = 0;
  for (size_t i = 0; i < before.pixels.size(); ++i)
    differing += before.pixels[i].b != after2.pixels[i].b;
  EXPECT_EQ(differing, 0u) << "still drawn as the polar view";
  EXPECT_EQ(after1.width, 640);
}

/* ---- hostile input ---------------------------------------------------------------------- */

TEST(ProfilePlot, HostileValuesNeverCrash) {
  std::mt19937 rng(7);
  const float specials[] = {kNaN,  INFINITY, -INFINITY, 1e30f, -1e30f, 3e6f, -3e6f,
                            1e-30f, 0.0f,    -0.0f,     5e5f,  2e9f,   -2e9f};
  std::uniform_int_distribution<int> pick(0, int(std::size(specials)) - 1);
  std::uniform_real_distribution<float> normal(-80, 80);
  for (int view = 0; view < 4; ++view) {
    for (CloudFrame frame : {CloudFrame::Camera, CloudFrame::Scan}) {
      if (view == 1 && frame == CloudFrame::Scan) continue; /* refused, tested above */
      if (view == 2 && frame == CloudFrame::Scan) continue;
      Plot plot("view=" + std::to_string(view) + " width=160 height=120");
      plot.set_caps(cloud_caps(500, frame));
      GstBuffer *b = new_cloud_buffer(500);
      {
        CloudView v(b, GST_MAP_WRITE);
        for (size_t i = 0; i < 500; ++i) {
          auto value = [&] { return (rng() % 3 == 0) ? specials[pick(rng)] : normal(rng); };
          v[i] = CloudPoint{value(), value(), value(), value(), uint32_t(rng())};
        }
      }
      PipeFit absurd = round_fit(1e30, -1e30, 1e30, 500);
      absurd.deviation_mm.assign(500, INFINITY);
      absurd.outlier_sectors.push_back({350, 10, 5});
      attach_fit(b, absurd);
      const Image img = plot.render(b);
      EXPECT_EQ(img.width, 160);
    }
  }
  /* Polar profiles: absurd positions and absurd (but caps-valid) grids. */
  for (double radius_step : {0.75, 1e30}) {
    for (double angle_step : {0.5, 1e-9, 1e7, -3.0}) {
      ProfileInfo info = polar_profile_info(300);
      info.polar->radius_step = radius_step;
      info.polar->angle_step_deg = angle_step;
      Plot plot("width=160 height=120");
      plot.set_caps(info.to_caps());
      std::vector<float> pos(300);
      std::vector<uint32_t> flags(300);
      for (size_t i = 0; i < 300; ++i) {
        pos[i] = (rng() % 2) ? specials[pick(rng)] : normal(rng) + 100;
        flags[i] = uint32_t(rng());
      }
      const Image img = plot.render(profile_buffer(pos, flags));
      EXPECT_EQ(img.height, 120);
    }
  }
  /* Plain profile, 1 sample; empty and huge clouds. */
  {
    ProfileInfo info;
    info.samples = 1;
    info.geometry = ProfileGeometry::Rows;
    info.image_width = 1;
    info.image_height = 1;
    Plot plot("");
    plot.set_caps(info.to_caps());
    plot.render(profile_buffer({1e30f}));
  }
  {
    Plot plot("");
    plot.set_caps(cloud_caps(0, CloudFrame::Camera, false));
    const Image img = plot.render(gst_buffer_new());
    EXPECT_EQ(img.width, 640) << "an empty cloud is an empty graph";
  }
  {
    Plot plot("width=64 height=64");
    plot.set_caps(cloud_caps(0, CloudFrame::Camera, false));
    plot.render(ring_cloud(200000, 30.0)); /* above the dot limit: single pixels */
  }
}

}  // namespace
