// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* heightmap: clouds sampled from known surfaces (a tilted plane, a block on the belt) are
 * resampled onto the grid; every cell is decoded with the documented formula and compared with
 * the surface at the cell centre; caps fields, sidecar YAML, timestamps, periodic maps, the
 * big-endian path through pngenc, refusals. */
#include <laser3d/calibration/model_files.h>
#include <laser3d/geometry/line_models.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/line_scan.h>
#include <laser3d/gst/media.h>

#include <gst/check/gstharness.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <functional>

#include "test_util.h"

using namespace laser3d;
using laser3d::test::TempDir;

namespace {

using Surface = std::function<double(double, double)>;

/* An organized profile at scan y = y: samples x = x0 + i * dx, z = surface(x, y); NaN where the
 * surface function returns NaN. */
GstBuffer *profile_cloud(const Surface &surface, double y, double x0, double dx, int n,
                         GstClockTime pts) {
  GstBuffer *b = new_cloud_buffer(n);
  {
    CloudView v(b, GST_MAP_WRITE);
    for (int i = 0; i < n; ++i) {
      const double x = x0 + i * dx, z = surface(x, y);
      if (std::isnan(z)) continue;
      v[size_t(i)] = CloudPoint{float(x), float(y), float(z), 100.0f, 0};
    }
  }
  GST_BUFFER_PTS(b) = pts;
  GST_BUFFER_DURATION(b) = GST_SECOND / 10;
  return b;
}

test::HarnessPtr make_harness(const std::string &element, int points, bool organized = true) {
  test::HarnessPtr h = gst_harness_new_parse(element.c_str());
  CloudInfo info;
  info.organized = organized;
  info.points = organized ? points : 0;
  info.frame = CloudFrame::Scan;
  gst_harness_set_src_caps(h, info.to_caps());
  return h;
}

struct Map {
  HeightMapGrid grid;
  std::vector<uint16_t> values;
  std::string format;
  GstClockTime pts = GST_CLOCK_TIME_NONE, duration = GST_CLOCK_TIME_NONE;
  uint16_t at(int c, int r) const { return values[size_t(r) * size_t(grid.width) + size_t(c)]; }
  double z(int c, int r) const { return grid.z_of_value(at(c, r)); }
};

Map pull_map(GstHarness *h) {
  Map m;
  GstBuffer *b = gst_harness_pull(h);
  EXPECT_TRUE(b);
  if (!b) return m;
  GstCaps *caps = gst_pad_get_current_caps(h->sinkpad);
  const GstStructure *s = gst_caps_get_structure(caps, 0);
  m.format = gst_structure_get_string(s, "format");
  const auto grid = height_map_grid_from_caps_fields(s);
  EXPECT_TRUE(grid.has_value());
  if (grid) m.grid = *grid;
  gst_caps_unref(caps);
  GstMapInfo map;
  gst_buffer_map(b, &map, GST_MAP_READ);
  /* rows at GStreamer's default GRAY16 stride: 2 x width rounded up to 4 bytes */
  const size_t width = size_t(m.grid.width), stride = (2 * width + 3) / 4 * 4;
  EXPECT_EQ(map.size, stride * size_t(m.grid.height));
  m.values.resize(width * size_t(m.grid.height));
  const bool be = m.format == "GRAY16_BE";
  for (size_t i = 0; i < m.values.size() && (i / width) * stride + 2 * (i % width) + 1 < map.size; ++i) {
    const uint8_t *cell = map.data + (i / width) * stride + 2 * (i % width);
    m.values[i] = be ? uint16_t(cell[0] << 8 | cell[1]) : uint16_t(cell[1] << 8 | cell[0]);
  }
  gst_buffer_unmap(b, &map);
  m.pts = GST_BUFFER_PTS(b);
  m.duration = GST_BUFFER_DURATION(b);
  gst_buffer_unref(b);
  return m;
}

double tilted(double x, double y) { return 5.0 + 0.1 * x + 0.05 * y; }

}  // namespace

TEST(HeightMap, TiltedPlaneEveryCell) {
  /* profiles 1.5 mm apart along y, samples 0.4 mm apart along x, grid 0.5 mm: a plane is
   * reproduced exactly by the linear triangles, so every covered cell decodes to the plane at
   * its centre within half a count (0.005 mm) plus float rounding */
  TempDir dir;
  const std::string yaml = dir.file("map.yaml");
  test::HarnessPtr h = make_harness("heightmap pixel-size=0.5 x-min=-20 x-max=20 y-min=-40 y-max=0 "
                               "location=" + yaml,
                               151);
  for (int k = 0; k < 30; ++k)
    ASSERT_EQ(gst_harness_push(h, profile_cloud(tilted, -1.5 * k, -30, 0.4, 151,
                                                GST_SECOND + k * GST_SECOND / 10)),
              GST_FLOW_OK);
  EXPECT_EQ(gst_harness_buffers_received(h), 0u) << "nothing before EOS";
  ASSERT_TRUE(gst_harness_push_event(h, gst_event_new_eos()));
  const Map m = pull_map(h);
  EXPECT_EQ(m.format, "GRAY16_LE");
  EXPECT_EQ(m.grid.width, 80);
  EXPECT_EQ(m.grid.height, 80);
  EXPECT_DOUBLE_EQ(m.grid.x_first_mm, -19.75);
  EXPECT_DOUBLE_EQ(m.grid.y_first_mm, -0.25);
  EXPECT_DOUBLE_EQ(m.grid.z_offset_mm, -10.0);
  EXPECT_DOUBLE_EQ(m.grid.z_scale_mm, 0.01);
  EXPECT_EQ(m.pts, GST_SECOND);
  EXPECT_EQ(m.duration, 30 * GST_SECOND / 10) << "first PTS to the end of the last cloud";
  int checked = 0;
  for (int r = 0; r < m.grid.height; ++r)
    for (int c = 0; c < m.grid.width; ++c) {
      const double x = m.grid.x_of_column(c), y = m.grid.y_of_row(r);
      if (y < -43.5) continue; /* beyond the last profile */
      ASSERT_NE(m.at(c, r), 0) << "cell " << c << "," << r << " covered";
      EXPECT_NEAR(m.z(c, r), tilted(x, y), 0.0051) << "cell " << c << "," << r;
      ++checked;
    }
  EXPECT_EQ(checked, 80 * 80);
  /* the sidecar says the same */
  const HeightMapGrid file = load_height_map_grid(yaml);
  EXPECT_EQ(file.width, 80);
  EXPECT_DOUBLE_EQ(file.x_first_mm, m.grid.x_first_mm);
  EXPECT_DOUBLE_EQ(file.y_first_mm, m.grid.y_first_mm);
  EXPECT_DOUBLE_EQ(file.pixel_mm, 0.5);
  EXPECT_NE(test::read_file(yaml).find("no_data_value: 0"), std::string::npos);
  guint maps = 0;
  g_object_get(test::harness_element(h, "heightmap"), "maps-emitted", &maps, nullptr);
  EXPECT_EQ(maps, 1u);
  h.reset();
}

/* Issue 18 item 6: automatic extents used to keep every point of the scan (12 bytes each) to
 * rasterise them once the extent was known; the grid now grows with the data. A scan that
 * outgrows its grid to every side (profiles further out in x, y first falling then rising past
 * its start) gives the same map as the same scan on fixed extents equal to the data's, and the
 * plane at every cell. */
TEST(HeightMap, AutomaticExtentsGrowWithTheDataLosingNothing) {
  std::vector<GstBuffer *> clouds;
  double x_lo = 1e9, x_hi = -1e9, y_lo = 1e9, y_hi = -1e9;
  for (int k = 0; k < 120; ++k) {
    /* y: 0 down to -88.5, then up to +57.5 mm; x: 0.4 mm further left per profile, then right */
    const double y = k < 60 ? -1.5 * k : -90 + 2.5 * (k - 60);
    const double x0 = k < 60 ? -30 - 0.4 * k : -54 + 0.6 * (k - 60);
    clouds.push_back(profile_cloud(tilted, y, x0, 0.4, 151, GST_SECOND + k * GST_SECOND / 10));
    x_lo = std::min(x_lo, x0), x_hi = std::max(x_hi, x0 + 150 * 0.4);
    y_lo = std::min(y_lo, y), y_hi = std::max(y_hi, y);
  }
  auto run = [&](const std::string &extents) {
    test::HarnessPtr h = make_harness("heightmap pixel-size=0.5 " + extents, 151);
    for (GstBuffer *b : clouds) EXPECT_EQ(gst_harness_push(h, gst_buffer_ref(b)), GST_FLOW_OK);
    EXPECT_TRUE(gst_harness_push_event(h, gst_event_new_eos()));
    Map m = pull_map(h);
    h.reset();
    return m;
  };
  const Map automatic = run("");
  const HeightMapGrid &g = automatic.grid;
  /* the data's extent rounded out to whole pixels (docs/elements/heightmap.md) */
  const double left = std::floor(x_lo / 0.5) * 0.5, top = (std::floor(y_hi / 0.5) + 1) * 0.5;
  EXPECT_DOUBLE_EQ(g.x_first_mm, left + 0.25);
  EXPECT_EQ(g.width, int(std::floor(x_hi / 0.5) + 1 - std::floor(x_lo / 0.5)));
  EXPECT_DOUBLE_EQ(g.y_first_mm, top - 0.25);
  EXPECT_EQ(g.height, int(std::floor(y_hi / 0.5) + 1 - std::floor(y_lo / 0.5)));
  char extents[200];
  std::snprintf(extents, sizeof extents, "x-min=%.17g x-max=%.17g y-min=%.17g y-max=%.17g", left,
                left + 0.5 * g.width, top - 0.5 * g.height, top);
  const Map fixed = run(extents);
  ASSERT_EQ(fixed.grid.width, g.width);
  ASSERT_EQ(fixed.grid.height, g.height);
  EXPECT_DOUBLE_EQ(fixed.grid.x_first_mm, g.x_first_mm);
  EXPECT_DOUBLE_EQ(fixed.grid.y_first_mm, g.y_first_mm);
  size_t differ = 0, filled = 0;
  for (int r = 0; r < g.height; ++r)
    for (int c = 0; c < g.width; ++c) {
      if (automatic.at(c, r) != fixed.at(c, r)) ++differ;
      if (automatic.at(c, r) != 0) ++filled;
    }
  EXPECT_EQ(differ, 0u) << "grown and fixed grids give the same map";
  EXPECT_GT(filled, size_t(g.width) * size_t(g.height) / 3);
  for (GstBuffer *b : clouds) gst_buffer_unref(b);
}

/* ... and its memory is the grid's, not the points': 1500 clouds of 2000 points scanned back
 * and forth over the same 100 x 60 mm (3 million points: 36 MB kept before) add less than 4 MB
 * once the grid exists. */
TEST(HeightMap, AutomaticExtentsMemoryIsTheGridsNotThePoints) {
  test::HarnessPtr h = make_harness("heightmap pixel-size=0.5", 0, false);
  auto cloud = [](int k) {
    GstBuffer *b = new_cloud_buffer(2000);
    {
      CloudView v(b, GST_MAP_WRITE);
      const float y = float(30.0 * std::sin(0.05 * k));
      for (int i = 0; i < 2000; ++i)
        v[size_t(i)] = CloudPoint{-50.0f + 0.05f * float(i), y, 3.0f, 100.0f, 0};
    }
    GST_BUFFER_PTS(b) = GstClockTime(k) * GST_SECOND / 100;
    return b;
  };
  for (int k = 0; k < 100; ++k) ASSERT_EQ(gst_harness_push(h, cloud(k)), GST_FLOW_OK);
  const size_t before = test::heap_bytes_in_use();
  for (int k = 100; k < 1500; ++k) ASSERT_EQ(gst_harness_push(h, cloud(k)), GST_FLOW_OK);
  const size_t after = test::heap_bytes_in_use();
  EXPECT_LT(after, before + (size_t(4) << 20)) << "grew by " << (after - before) << " bytes";
  ASSERT_TRUE(gst_harness_push_event(h, gst_event_new_eos()));
  const Map m = pull_map(h);
  EXPECT_EQ(m.grid.width, 200); /* x -50 .. 49.95 mm */
  EXPECT_NEAR(m.z(100, m.grid.height / 2), 3.0, 0.0051);
  h.reset();
}

TEST(HeightMap, BlockEdgesAreNotBridged) {
  /* a 20 mm block (x in [-10, 10], y in [-25, -5]) on the belt: no cell between belt and top
   * heights, and its width and length measured on the map within one pixel */
  auto block = [](double x, double y) {
    return (std::abs(x) <= 10 && y >= -25 && y <= -5) ? 20.0 : 0.0;
  };
  test::HarnessPtr h = make_harness("heightmap pixel-size=0.25", 201);
  for (int k = 0; k <= 40; ++k)
    ASSERT_EQ(gst_harness_push(h, profile_cloud(block, -0.75 * k, -20, 0.2, 201, k * GST_SECOND)),
              GST_FLOW_OK);
  ASSERT_TRUE(gst_harness_push_event(h, gst_event_new_eos()));
  const Map m = pull_map(h);
  /* automatic extents: the data's box rounded out to whole pixels */
  EXPECT_DOUBLE_EQ(m.grid.x_first_mm, -20 + 0.125);
  EXPECT_DOUBLE_EQ(m.grid.y_first_mm, 0 + 0.125);
  EXPECT_EQ(m.grid.width, 161);
  int intermediate = 0;
  double top_area = 0;
  for (int r = 0; r < m.grid.height; ++r)
    for (int c = 0; c < m.grid.width; ++c) {
      if (m.at(c, r) == 0) continue;
      const double z = m.z(c, r);
      if (z > 0.1 && z < 19.9) ++intermediate;
      if (z > 10) top_area += 0.25 * 0.25;
    }
  EXPECT_EQ(intermediate, 0) << "walls are not bridged";
  EXPECT_NEAR(top_area, 20.0 * 20.0, 20.0 * 0.25 * 2 + 20.0 * 0.75 * 2) << "block top area";
  /* width along the middle row */
  const int row = int(std::lround(m.grid.row_of_y(-15)));
  int top_cells = 0;
  for (int c = 0; c < m.grid.width; ++c)
    if (m.at(c, row) && m.z(c, row) > 10) ++top_cells;
  EXPECT_NEAR(top_cells * 0.25, 20.0, 0.25 + 0.2);
  h.reset();
}

TEST(HeightMap, ReduceAndUnorganizedPoints) {
  /* two unorganized point sets over the same cells at z = 1 and z = 3 */
  for (const char *reduce : {"mean", "max", "min"}) {
    test::HarnessPtr h = make_harness(std::string("heightmap pixel-size=1 x-min=0 x-max=4 y-min=0 "
                                             "y-max=4 reduce=") + reduce,
                                 0, false);
    for (double z : {1.0, 3.0}) {
      GstBuffer *b = new_cloud_buffer(16);
      {
        CloudView v(b, GST_MAP_WRITE);
        for (int i = 0; i < 16; ++i)
          v[size_t(i)] = CloudPoint{float(i % 4 + 0.5), float(i / 4 + 0.5), float(z), 50, 0};
      }
      GST_BUFFER_PTS(b) = 0;
      ASSERT_EQ(gst_harness_push(h, b), GST_FLOW_OK);
    }
    ASSERT_TRUE(gst_harness_push_event(h, gst_event_new_eos()));
    const Map m = pull_map(h);
    ASSERT_EQ(m.grid.width, 4);
    const double expected = std::string(reduce) == "mean" ? 2.0 : std::string(reduce) == "max" ? 3.0 : 1.0;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) EXPECT_NEAR(m.z(c, r), expected, 0.006) << reduce;
    h.reset();
  }
}

TEST(HeightMap, PeriodicMaps) {
  test::HarnessPtr h = make_harness("heightmap emit-interval=1.0 x-min=-30 x-max=30 y-min=-20 y-max=1", 151);
  for (int k = 0; k <= 6; ++k)
    ASSERT_EQ(gst_harness_push(h, profile_cloud(tilted, -1.0 * k, -30, 0.4, 151, k * GST_SECOND / 2)),
              GST_FLOW_OK);
  /* maps at 1.0, 2.0 and 3.0 s */
  EXPECT_EQ(gst_harness_buffers_received(h), 3u);
  ASSERT_TRUE(gst_harness_push_event(h, gst_event_new_eos()));
  EXPECT_EQ(gst_harness_buffers_received(h), 4u);
  /* the first periodic map covers the first three profiles only (y >= -2) */
  const Map first = pull_map(h);
  int filled_low = 0;
  for (int r = 0; r < first.grid.height; ++r)
    for (int c = 0; c < first.grid.width; ++c)
      if (first.at(c, r) && first.grid.y_of_row(r) < -2.5) ++filled_low;
  EXPECT_EQ(filled_low, 0);
  h.reset();
}

TEST(HeightMap, BigEndianThroughPngenc) {
  /* heightmap ! pngenc: GRAY16_BE is negotiated and the PNG holds the same counts; at an odd
   * width too (79 cells: rows padded to GStreamer's 4-byte stride, which pngenc requires) */
  for (const int cols : {80, 79}) {
  SCOPED_TRACE(cols);
  TempDir dir;
  const std::string png = dir.file("map.png");
  auto r = test::run_pipeline(
      "appsrc name=src format=time caps=\"application/x-point-cloud,version=1,organized=true,"
      "points=151,frame=scan\" ! heightmap pixel-size=0.5 x-min=-20 x-max=" +
          std::to_string(-20 + cols / 2.0) + " y-min=-10 "
      "y-max=0 ! pngenc ! filesink location=" + png,
      20, [&](GstElement *pipeline) {
        gst_element_set_state(pipeline, GST_STATE_PAUSED);
        for (int k = 0; k < 10; ++k)
          test::appsrc_push(pipeline, "src",
                            profile_cloud(tilted, -1.5 * k, -30, 0.4, 151, k * GST_SECOND / 10));
        test::appsrc_eos(pipeline, "src");
      });
  ASSERT_TRUE(r.eos) << r.error_text;
  const cv::Mat image = cv::imread(png, cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(image.empty());
  ASSERT_EQ(image.type(), CV_16UC1);
  ASSERT_EQ(image.cols, cols);
  ASSERT_EQ(image.rows, 20);
  HeightMapGrid g;
  g.pixel_mm = 0.5;
  g.x_first_mm = -19.75;
  g.y_first_mm = -0.25;
  for (int row = 0; row < 20; ++row)
    for (int c = 0; c < cols; ++c)
      EXPECT_NEAR(g.z_of_value(image.at<uint16_t>(row, c)), tilted(g.x_of_column(c), g.y_of_row(row)),
                  0.0051);
  }
}

/* preview-location (docs/elements/heightmap.md, "Preview"): the 8-bit colour picture has the
 * map's cells on the left and the documented bar 12 px right of the map (18 px wide, rows 30 to
 * height - 20, highest at the top) with white tick marks right of it. Every cell's colour is
 * found in the bar; the bar row it matches must be a straight, decreasing function of the cell's
 * true height (a monotonic colour map whose bar reads the heights), within 2 rows. */
void check_preview(const std::string &path, const cv::Mat &counts, const HeightMapGrid &g) {
  const cv::Mat picture = cv::imread(path, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(picture.type(), CV_8UC3) << path;
  ASSERT_EQ(picture.cols, counts.cols + 90);
  ASSERT_EQ(picture.rows, std::max(counts.rows, 120));
  const int bar_x = counts.cols + 12 + 9, top = 30, bottom = picture.rows - 20;
  std::vector<cv::Vec3b> bar;
  for (int y = top; y < bottom; ++y) bar.push_back(picture.at<cv::Vec3b>(y, bar_x));
  for (size_t i = 1; i < bar.size(); ++i)
    ASSERT_LE(cv::norm(bar[i], bar[i - 1], cv::NORM_L1), 60.0) << "the bar is one smooth ramp";
  ASSERT_GT(cv::norm(bar.front(), bar.back(), cv::NORM_L1), 100.0) << "the bar spans the colour map";
  /* least squares of matched bar row against height */
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  std::vector<std::pair<double, double>> pairs;
  for (int r = 0; r < counts.rows; ++r)
    for (int c = 0; c < counts.cols; ++c) {
      const cv::Vec3b colour = picture.at<cv::Vec3b>(r, c);
      size_t best = 0;
      for (size_t i = 1; i < bar.size(); ++i)
        if (cv::norm(colour, bar[i], cv::NORM_L2SQR) < cv::norm(colour, bar[best], cv::NORM_L2SQR)) best = i;
      const double z = g.z_of_value(counts.at<uint16_t>(r, c)), row = double(best);
      pairs.emplace_back(z, row);
      n += 1; sx += z; sy += row; sxx += z * z; sxy += z * row;
    }
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx), offset = (sy - slope * sx) / n;
  EXPECT_LT(slope, 0) << "higher is nearer the top of the bar";
  size_t outside = 0;
  for (const auto &[z, row] : pairs)
    if (std::abs(offset + slope * z - row) > 2.0) outside++;
  /* the 1st and 99th percentiles bound the colours: the extreme 2 % saturate */
  EXPECT_LE(double(outside), 0.025 * n) << "cells whose colour does not read their height";
  /* tick marks: white, right of the bar, at least three, evenly spaced */
  std::vector<int> ticks;
  for (int y = top; y < bottom; ++y)
    if (picture.at<cv::Vec3b>(y, bar_x + 11) == cv::Vec3b(255, 255, 255)) ticks.push_back(y);
  ASSERT_GE(ticks.size(), 3u);
  for (size_t i = 2; i < ticks.size(); ++i)
    EXPECT_NEAR(ticks[i] - ticks[i - 1], ticks[1] - ticks[0], 1) << "ticks at round, even steps";
}

/* Issue 15: beside another branch of a tee, `heightmap ! pngenc ! filesink` (async=true, the
 * default) hangs in PREROLLING: the other sink prerolls on the first buffer and blocks the tee,
 * so the EOS that makes the map never comes. With its src unlinked and image-location set,
 * heightmap is the sink of its branch: the scan runs to EOS (300 clouds: more than either queue
 * holds) and the pipeline's EOS comes after the files are written. */
TEST(HeightMap, AsTheSinkOfATeeBranchReachesEosWithTheFiles) {
  TempDir dir;
  const std::string png = dir.file("map.png"), yaml = dir.file("map.yaml");
  const std::string preview = dir.file("preview.png");
  auto r = test::run_pipeline(
      "appsrc name=src format=time caps=\"application/x-point-cloud,version=1,organized=true,"
      "points=151,frame=scan\" ! tee name=t t. ! queue ! fakesink sync=false "
      "t. ! queue ! heightmap name=map pixel-size=0.5 x-min=-20 x-max=20 y-min=-45 y-max=0 "
      "image-location=" + png + " location=" + yaml + " preview-location=" + preview,
      30, [&](GstElement *pipeline) {
        for (int k = 0; k < 300; ++k)
          test::appsrc_push(pipeline, "src",
                            profile_cloud(tilted, -0.15 * k, -30, 0.4, 151, k * GST_SECOND / 10));
        test::appsrc_eos(pipeline, "src");
      });
  ASSERT_FALSE(r.timed_out) << "the pipeline hung";
  ASSERT_TRUE(r.eos) << r.error_text;
  const cv::Mat image = cv::imread(png, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(image.type(), CV_16UC1);
  ASSERT_EQ(image.cols, 80);
  ASSERT_EQ(image.rows, 90);
  const HeightMapGrid g = load_height_map_grid(yaml);
  for (int row = 0; row < image.rows; ++row)
    for (int c = 0; c < image.cols; ++c)
      ASSERT_NEAR(g.z_of_value(image.at<uint16_t>(row, c)), tilted(g.x_of_column(c), g.y_of_row(row)),
                  0.0051) << "cell " << c << "," << row;
  check_preview(preview, image, g);
}

/* The map's PNG (image-location) decoded cell by cell; empty when missing. */
cv::Mat read_png(const std::string &path) { return cv::imread(path, cv::IMREAD_UNCHANGED); }

TEST(HeightMap, ImageLocationHoldsThePushedMap) {
  TempDir dir;
  const std::string png = dir.file("map.png"), yaml = dir.file("map.yaml");
  test::HarnessPtr h = make_harness("heightmap pixel-size=0.5 x-min=-20 x-max=20 y-min=-10 y-max=0 "
                               "snapshot-interval=0 location=" + yaml + " image-location=" + png,
                               151);
  for (int k = 0; k < 10; ++k)
    ASSERT_EQ(gst_harness_push(h, profile_cloud(tilted, -1.5 * k, -30, 0.4, 151, k * GST_SECOND / 10)),
              GST_FLOW_OK);
  EXPECT_FALSE(test::file_exists(png)) << "snapshot-interval=0: nothing before EOS";
  ASSERT_TRUE(gst_harness_push_event(h, gst_event_new_eos()));
  const Map m = pull_map(h);
  const cv::Mat image = read_png(png);
  ASSERT_EQ(image.type(), CV_16UC1);
  ASSERT_EQ(image.cols, m.grid.width);
  ASSERT_EQ(image.rows, m.grid.height);
  for (int r = 0; r < image.rows; ++r)
    for (int c = 0; c < image.cols; ++c) ASSERT_EQ(image.at<uint16_t>(r, c), m.at(c, r));
  const std::string sidecar = test::read_file(yaml);
  EXPECT_NE(sidecar.find("image: \"map.png\""), std::string::npos)
      << "the sidecar names its image:\n" << sidecar;
  h.reset();
}

TEST(HeightMap, SnapshotsAndStopWithoutEosKeepTheScan) {
  /* profiles 1 mm apart every 0.1 s, a snapshot every 0.5 s of stream time: the snapshot taken
   * at PTS 0.5 s holds profiles 0..5 (y down to -5 mm) and nothing is written after it until the
   * stop without EOS, which writes all 10 */
  TempDir dir;
  const std::string png = dir.file("map.png");
  test::HarnessPtr h = make_harness("heightmap pixel-size=0.5 x-min=-20 x-max=20 y-min=-15 y-max=0 "
                               "snapshot-interval=0.5 image-location=" + png,
                               151);
  /* row r is y = -0.25 - 0.5 r */
  const auto row_filled = [](const cv::Mat &image, int r) {
    for (int c = 0; c < image.cols; ++c)
      if (!image.at<uint16_t>(r, c)) return false;
    return true;
  };
  const auto row_empty = [](const cv::Mat &image, int r) {
    for (int c = 0; c < image.cols; ++c)
      if (image.at<uint16_t>(r, c)) return false;
    return true;
  };
  for (int k = 0; k < 5; ++k)
    ASSERT_EQ(gst_harness_push(h, profile_cloud(tilted, -1.0 * k, -30, 0.4, 151, k * GST_SECOND / 10)),
              GST_FLOW_OK);
  EXPECT_FALSE(test::file_exists(png)) << "0.4 s < 0.5 s";
  for (int k = 5; k < 10; ++k)
    ASSERT_EQ(gst_harness_push(h, profile_cloud(tilted, -1.0 * k, -30, 0.4, 151, k * GST_SECOND / 10)),
              GST_FLOW_OK);
  cv::Mat image = read_png(png);
  ASSERT_FALSE(image.empty()) << "snapshot at 0.5 s";
  /* the snapshot at PTS 0.5 s holds profiles 0..5 (y from 0 to -5 mm) */
  EXPECT_TRUE(row_filled(image, 9)) << "y = -4.75 mm";
  EXPECT_TRUE(row_empty(image, 11)) << "y = -5.75 mm: profile 6 came after the snapshot";
  EXPECT_EQ(gst_harness_buffers_received(h), 0u) << "snapshots are not pushed";
  h.reset(); /* PAUSED -> READY without EOS */
  image = read_png(png);
  ASSERT_FALSE(image.empty());
  EXPECT_TRUE(row_filled(image, 17)) << "y = -8.75 mm: all 10 profiles";
  EXPECT_TRUE(row_empty(image, 20)) << "y = -10.25 mm";
  HeightMapGrid g;
  g.pixel_mm = 0.5;
  g.x_first_mm = -19.75;
  g.y_first_mm = -0.25;
  for (int r = 0; r <= 17; ++r)
    for (int c = 0; c < image.cols; ++c)
      ASSERT_NEAR(g.z_of_value(image.at<uint16_t>(r, c)), tilted(g.x_of_column(c), g.y_of_row(r)),
                  0.0051)
          << r << "," << c;
}

TEST(HeightMap, LiveSourcesSnapshotEveryTenSecondsByDefault) {
  /* the harness answers latency queries as a live source (gst_harness_set_live, default TRUE) */
  TempDir dir;
  const std::string png = dir.file("map.png");
  test::HarnessPtr h = make_harness("heightmap pixel-size=0.5 x-min=-20 x-max=20 y-min=-40 y-max=0 "
                               "image-location=" + png,
                               151);
  double interval = 0;
  g_object_get(test::harness_element(h, "heightmap"), "snapshot-interval", &interval, nullptr);
  EXPECT_EQ(interval, -1.0);
  for (int k = 0; k < 10; ++k)
    ASSERT_EQ(gst_harness_push(h, profile_cloud(tilted, -1.0 * k, -30, 0.4, 151, k * GST_SECOND)),
              GST_FLOW_OK);
  EXPECT_FALSE(test::file_exists(png)) << "9 s of stream time";
  ASSERT_EQ(gst_harness_push(h, profile_cloud(tilted, -10.0, -30, 0.4, 151, 10 * GST_SECOND)),
            GST_FLOW_OK);
  EXPECT_TRUE(test::file_exists(png)) << "a snapshot after 10 s";
  h.reset();

  /* not live: no snapshot by default */
  TempDir dir2;
  const std::string png2 = dir2.file("map.png");
  h = make_harness("heightmap pixel-size=0.5 x-min=-20 x-max=20 y-min=-40 y-max=0 "
                   "image-location=" + png2,
                   151);
  gst_harness_set_live(h, FALSE);
  for (int k = 0; k < 12; ++k)
    ASSERT_EQ(gst_harness_push(h, profile_cloud(tilted, -1.0 * k, -30, 0.4, 151, k * GST_SECOND)),
              GST_FLOW_OK);
  EXPECT_FALSE(test::file_exists(png2)) << "a non-live scan writes its map at EOS/stop only";
  h.reset();
  EXPECT_TRUE(test::file_exists(png2)) << "...and at the stop";
}

TEST(HeightMap, Refusals) {
  /* a grid far too large for the pixel size */
  auto r = test::run_pipeline(
      "appsrc name=src format=time caps=\"application/x-point-cloud,version=1,organized=true,"
      "points=151,frame=scan\" ! heightmap pixel-size=0.001 x-min=-500 x-max=500 y-min=-500 "
      "y-max=500 ! fakesink",
      20, [&](GstElement *pipeline) {
        gst_element_set_state(pipeline, GST_STATE_PAUSED);
        test::appsrc_push(pipeline, "src", profile_cloud(tilted, 0, -30, 0.4, 151, 0));
        test::appsrc_eos(pipeline, "src");
      });
  EXPECT_TRUE(r.error);
  EXPECT_NE(r.error_text.find("too large"), std::string::npos) << r.error_text;

  /* issue 18: one outlier at 1e30 mm in automatic mode is refused as too large, not a silent
   * 1-cell map (int(ceil(1e33)) was undefined) */
  r = test::run_pipeline(
      "appsrc name=src format=time caps=\"application/x-point-cloud,version=1,organized=false,"
      "frame=scan\" ! heightmap ! fakesink",
      20, [&](GstElement *pipeline) {
        gst_element_set_state(pipeline, GST_STATE_PAUSED);
        GstBuffer *b = new_cloud_buffer(2);
        {
          CloudView v(b, GST_MAP_WRITE);
          v[0] = CloudPoint{0.0f, 0.0f, 5.0f, 100.0f, 0};
          v[1] = CloudPoint{1e30f, 0.0f, 5.0f, 100.0f, 0};
        }
        GST_BUFFER_PTS(b) = 0;
        test::appsrc_push(pipeline, "src", b);
        test::appsrc_eos(pipeline, "src");
      });
  EXPECT_TRUE(r.error);
  EXPECT_NE(r.error_text.find("too large"), std::string::npos) << r.error_text;

  /* a buffer that is not a whole number of points */
  r = test::run_pipeline(
      "appsrc name=src format=time caps=\"application/x-point-cloud,version=1,organized=false,"
      "frame=scan\" ! heightmap ! fakesink",
      20, [&](GstElement *pipeline) {
        gst_element_set_state(pipeline, GST_STATE_PAUSED);
        test::appsrc_push(pipeline, "src", gst_buffer_new_allocate(nullptr, 30, nullptr));
        test::appsrc_eos(pipeline, "src");
      });
  EXPECT_TRUE(r.error);
  EXPECT_NE(r.error_text.find("20-byte"), std::string::npos) << r.error_text;

  /* no valid point: a warning, EOS, no map */
  r = test::run_pipeline(
      "appsrc name=src format=time caps=\"application/x-point-cloud,version=1,organized=true,"
      "points=4,frame=scan\" ! heightmap ! fakesink",
      20, [&](GstElement *pipeline) {
        gst_element_set_state(pipeline, GST_STATE_PAUSED);
        test::appsrc_push(pipeline, "src", new_cloud_buffer(4));
        test::appsrc_eos(pipeline, "src");
      });
  EXPECT_TRUE(r.eos);
  ASSERT_EQ(r.warnings.size(), 1u);
}
