// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* pipereport on a laserscenesrc run with two dents and an oval stretch at known chainages
 * (pipelines/scenes/pipe-run.yaml): the defects at the dents' chainage within one ring spacing
 * and their clock position within 5 deg, the CSV against laserscenesrc's per-ring truth (and the
 * scene's wall for the capacity), the PNG and HTML files parsed. */
#include <laser3d/gst/pipe_fit_structure.h>
#include <laser3d/gst/scene_structure.h>
#include <laser3d/simulation/scene.h>

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "test_util.h"

using namespace laser3d;

namespace {

constexpr double kRingSpacingMm = 5.0; /* 150 mm/s at 30 fps */
constexpr int kRings = 60;

/* CSV as rows of named cells (the header names the columns). */
std::vector<std::map<std::string, std::string>> read_csv(const std::string &path) {
  std::ifstream in(path);
  std::vector<std::map<std::string, std::string>> rows;
  std::string line;
  std::vector<std::string> header;
  auto split = [](const std::string &l) {
    std::vector<std::string> cells;
    std::stringstream ss(l);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (!l.empty() && l.back() == ',') cells.push_back("");
    return cells;
  };
  if (!std::getline(in, line)) return rows;
  header = split(line);
  while (std::getline(in, line)) {
    const auto cells = split(line);
    EXPECT_EQ(cells.size(), header.size()) << line;
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(row);
  }
  return rows;
}

double cell(const std::map<std::string, std::string> &row, const char *key) {
  const auto it = row.find(key);
  EXPECT_NE(it, row.end()) << key;
  return it == row.end() || it->second.empty() ? NAN : std::stod(it->second);
}

double angle_difference(double a, double b) { return std::abs(std::remainder(a - b, 360.0)); }

struct ReportRun {
  test::RunResult result;
  std::string html, stem;
};

ReportRun run_report(const test::TempDir &dir, const std::string &report_props = "nominal-diameter=118") {
  ReportRun run;
  run.html = dir.file("run.html");
  run.stem = dir.file("run");
  const std::string root = test::source_root() + "/pipelines/";
  run.result = test::run_pipeline(
      "laserscenesrc scene-file=" + root + "scenes/pipe-run.yaml num-buffers=" + std::to_string(kRings) +
          " ! polarmap camera-file=" + root + "calib/pirate-camera-640x480.yaml ! laserpeak ! conetriangulate "
          "sensor-file=" + root + "calib/pirate-sensor.yaml speed=150 ! pipereport location=" + run.html + " " +
          report_props,
      240);
  return run;
}

/* The true section the ring lit: the scene's exact wall points of the frame (each at its own
 * chainage: a dent or an oval stretch is met nearer or farther), area = 1/2 integral r^2 dphi
 * over 1-deg bins of the wall angle; the capacity loss against the nominal radius. */
double true_capacity_loss_pct(const Scene &scene, double time_s, double nominal_radius) {
  std::vector<double> sum(360, 0.0);
  std::vector<int> n(360, 0);
  for (const StripeCurve &c : scene.truth(0, time_s).curves)
    for (const StripePoint &p : c.points) {
      const double deg = std::fmod(p.wall_angle_rad * 180 / M_PI + 360.0, 360.0);
      const int b = std::min(359, int(deg));
      sum[size_t(b)] += p.wall_radius_mm * p.wall_radius_mm;
      n[size_t(b)]++;
    }
  double mean = 0;
  int bins = 0;
  for (int b = 0; b < 360; ++b)
    if (n[size_t(b)]) {
      mean += sum[size_t(b)] / n[size_t(b)];
      ++bins;
    }
  EXPECT_EQ(bins, 360) << "the scene lights a full ring";
  return 100.0 * (1.0 - mean / bins / (nominal_radius * nominal_radius));
}

/* A ring whose lit points may lie on both sides of an oval stretch's end or over its tapers,
 * where the ovality changes along s (its points spread over +-(ovality R / tan alpha) ~ 4 mm of
 * chainage). */
bool near_stretch_end(const SceneParams &p, double s) {
  for (const OvalStretch &o : p.pipe_run.oval_stretches)
    if ((s > o.start_mm - 5 && s < o.start_mm + o.taper_mm + 5) ||
        (s > o.end_mm - o.taper_mm - 5 && s < o.end_mm + 5))
      return true;
  return false;
}

class PipeReportRun : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    run_ = new ReportRun(run_report(*dir_));
  }
  static void TearDownTestSuite() {
    delete run_;
    delete dir_;
  }
  static test::TempDir *dir_;
  static ReportRun *run_;
};
test::TempDir *PipeReportRun::dir_ = nullptr;
ReportRun *PipeReportRun::run_ = nullptr;

TEST_F(PipeReportRun, DefectsAtTheDentsChainageWithinARingAndClockWithinFiveDegrees) {
  ASSERT_TRUE(run_->result.eos) << run_->result.error_text;
  const auto truths = run_->result.structures("laserscene-truth");
  ASSERT_EQ(truths.size(), size_t(kRings));
  const SceneParams scene = scene_params_from_structure(truths[0]);
  ASSERT_EQ(scene.pipe_run.dents.size(), 2u);
  const auto defects = read_csv(run_->stem + "-defects.csv");
  /* the two dents and nothing else */
  ASSERT_EQ(defects.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    const PipeDent &dent = scene.pipe_run.dents[k]; /* in chainage order in the file */
    const auto &d = defects[k];
    SCOPED_TRACE("dent at " + std::to_string(dent.position_mm) + " mm");
    EXPECT_EQ(d.at("kind"), "intrusion");
    EXPECT_LE(std::abs(cell(d, "chainage_mm") - dent.position_mm), kRingSpacingMm);
    EXPECT_LE(angle_difference(cell(d, "angle_deg"), dent.angle_deg), 5.0);
    /* the clock: 12 o'clock up (-y), so clock = angle + 90 */
    EXPECT_LE(angle_difference(cell(d, "clock_deg"), dent.angle_deg + 90), 5.0);
    /* the depth: the deepest dent depth the lit rings really crossed (ring truth) */
    double deepest_lit = 0;
    for (const GstStructure *t : truths) {
      double depth = 0, angle = 0;
      gst_structure_get_double(t, "ring-deepest-dent", &depth);
      gst_structure_get_double(t, "ring-deepest-dent-angle", &angle);
      if (angle_difference(angle, dent.angle_deg) < 10) deepest_lit = std::max(deepest_lit, depth);
    }
    EXPECT_GT(deepest_lit, 0.8 * dent.depth_mm);
    EXPECT_NEAR(cell(d, "depth_mm"), deepest_lit, 0.25);
    EXPECT_LE(cell(d, "start_mm"), cell(d, "chainage_mm"));
    EXPECT_GE(cell(d, "end_mm"), cell(d, "chainage_mm"));
    EXPECT_NEAR(cell(d, "length_mm"), cell(d, "end_mm") - cell(d, "start_mm"), 0.11);
    EXPECT_LE(cell(d, "length_mm"), dent.length_mm);
  }
}

TEST_F(PipeReportRun, RingCsvAgainstTheRingTruthAndTheFit) {
  ASSERT_TRUE(run_->result.eos) << run_->result.error_text;
  const auto truths = run_->result.structures("laserscene-truth");
  const auto fits = run_->result.structures("pipe-fit");
  const auto rings = read_csv(run_->stem + ".csv");
  ASSERT_EQ(rings.size(), size_t(kRings));
  ASSERT_EQ(truths.size(), size_t(kRings));
  ASSERT_EQ(fits.size(), size_t(kRings));
  const SceneParams params = scene_params_from_structure(truths[0]);
  const Scene scene(params, 640, 480);
  int round_rings = 0, oval_rings = 0;
  for (size_t i = 0; i < rings.size(); ++i) {
    const auto &row = rings[i];
    SCOPED_TRACE("ring " + row.at("ring"));
    /* the ring order of the run is its chainage order here (constant speed) */
    ASSERT_EQ(cell(row, "ring"), double(i));
    double position = 0, ovality = 0, dent = 0, dent_angle = 0, d = 0, o = 0, time_s = 0;
    gst_structure_get_double(truths[i], "time", &time_s);
    gst_structure_get_double(truths[i], "ring-position", &position);
    gst_structure_get_double(truths[i], "ring-ovality", &ovality);
    gst_structure_get_double(truths[i], "ring-deepest-dent", &dent);
    gst_structure_get_double(truths[i], "ring-deepest-dent-angle", &dent_angle);
    ASSERT_EQ(cell(row, "valid"), 1.0) << row.at("reason");
    /* median (chainage) against mean (truth) depth of the lit points: equal on a round ring,
     * apart by up to ~1 mm on a ring half in an oval stretch */
    EXPECT_NEAR(cell(row, "chainage_mm"), position, near_stretch_end(params, position) ? 1.0 : 0.3);
    EXPECT_NEAR(cell(row, "travel_mm"), kRingSpacingMm * double(i), 1e-3);
    /* what the fit said, to the CSV's precision */
    gst_structure_get_double(fits[i], pipe_fit_field::kDiameter, &d);
    gst_structure_get_double(fits[i], pipe_fit_field::kOvality, &o);
    EXPECT_NEAR(cell(row, "diameter_mm"), d, 6e-4);
    EXPECT_NEAR(cell(row, "ovality"), o, 6e-6);
    /* capacity loss against the true wall at the ring's chainage (nominal-diameter=118) */
    EXPECT_NEAR(cell(row, "capacity_loss_pct"), true_capacity_loss_pct(scene, time_s, 59.0), 0.1);
    if (dent > 1.0) {
      EXPECT_LE(angle_difference(cell(row, "deepest_angle_deg"), dent_angle), 5.0);
      EXPECT_LE(cell(row, "deepest_deviation_mm"), -0.6 * dent);
    }
    /* issue 13, the default wall model on a run mixing round and oval stretches: every ring
     * off the dents within 0.002 of the true ovality and 0.1 mm of the diameter, except over the
     * stretch's tapers, where the wall's shape changes within the ring's own axial spread
     * (there: up to 0.8 mm and 0.012, docs/elements/pipereport.md) */
    if (dent == 0 && !near_stretch_end(params, position)) {
      EXPECT_NEAR(cell(row, "ovality"), ovality, 0.002) << "true ovality at the ring's chainage";
      EXPECT_NEAR(cell(row, "diameter_mm"), 118.0, 0.1);
      if (ovality > 0.03) ++oval_rings;
    }
    if (ovality == 0 && dent == 0 && !near_stretch_end(params, position)) {
      ++round_rings;
      EXPECT_NEAR(cell(row, "diameter_mm"), 118.0, 0.1);
      EXPECT_LE(cell(row, "ovality"), 0.002);
      EXPECT_GT(cell(row, "deepest_deviation_mm"), -0.3);
    }
  }
  EXPECT_GT(round_rings, 30);
  EXPECT_GE(oval_rings, 6) << "rings in the oval stretch at more than 3 % ovality";
}

/* A PNG's pixels, from a file or from base64 text. */
cv::Mat decode_base64_png(const std::string &b64) {
  gsize n = 0;
  guchar *bytes = g_base64_decode(b64.c_str(), &n);
  std::vector<uchar> buf(bytes, bytes + n);
  g_free(bytes);
  return cv::imdecode(buf, cv::IMREAD_COLOR);
}

std::string img_src(const std::string &html, const std::string &id) {
  const size_t at = html.find("<img id=\"" + id + "\"");
  if (at == std::string::npos) return "";
  const size_t src = html.find("src=\"", at);
  const size_t end = html.find('"', src + 5);
  return html.substr(src + 5, end - src - 5);
}

TEST_F(PipeReportRun, PicturesAndTheSelfContainedPage) {
  ASSERT_TRUE(run_->result.eos) << run_->result.error_text;
  const cv::Mat map = cv::imread(run_->stem + "-map.png", cv::IMREAD_COLOR);
  const cv::Mat plot = cv::imread(run_->stem + "-plot.png", cv::IMREAD_COLOR);
  ASSERT_FALSE(map.empty());
  ASSERT_FALSE(plot.empty());
  EXPECT_GE(map.rows, kRings);
  EXPECT_GE(map.cols, 360);
  const std::string html = test::read_file(run_->html);
  ASSERT_FALSE(html.empty());
  EXPECT_EQ(html.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(html.find("</html>"), std::string::npos);
  /* the images inlined, pixel for pixel the PNG files; nothing fetched from elsewhere */
  for (const auto &[id, file] : {std::pair<std::string, cv::Mat>{"deviation-map", map}, {"diameter-ovality", plot}}) {
    const std::string src = img_src(html, id);
    ASSERT_EQ(src.rfind("data:image/png;base64,", 0), 0u) << id;
    const cv::Mat inlined = decode_base64_png(src.substr(22));
    ASSERT_EQ(inlined.size(), file.size()) << id;
    EXPECT_EQ(cv::norm(inlined, file, cv::NORM_INF), 0) << id;
  }
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  /* the defect table's rows = the defect list's; the ring table has every ring */
  const size_t defects_at = html.find("id=\"defect-table\""), rings_at = html.find("id=\"ring-table\"");
  ASSERT_NE(defects_at, std::string::npos);
  ASSERT_NE(rings_at, std::string::npos);
  auto rows_between = [&](size_t a, size_t b) {
    int n = 0;
    for (size_t p = html.find("<tr><td>", a); p != std::string::npos && p < b; p = html.find("<tr><td>", p + 1)) ++n;
    return n;
  };
  EXPECT_EQ(rows_between(defects_at, rings_at), 2);
  EXPECT_EQ(rows_between(rings_at, html.size()), kRings);
  /* the element message names the files and counts */
  const auto reports = run_->result.structures("pipe-report");
  ASSERT_EQ(reports.size(), 1u);
  guint defects = 0;
  EXPECT_TRUE(gst_structure_get_uint(reports[0], "defects", &defects));
  EXPECT_EQ(defects, 2u);
  EXPECT_STREQ(gst_structure_get_string(reports[0], "location"), run_->html.c_str());
}

TEST(PipeReport, ErrorsNameWhatIsMissing) {
  const std::string chain = "laserscenesrc scene=pipe num-buffers=2 ! polarmap camera-file=" + test::source_root() +
                            "/pipelines/calib/pirate-camera-640x480.yaml ! laserpeak ! ";
  /* no location */
  auto none = test::run_pipeline(chain + "conetriangulate ! pipereport", 60);
  EXPECT_FALSE(none.eos);
  EXPECT_NE(none.error_text.find("location"), std::string::npos) << none.error_text;
  /* clouds without the pipe fit */
  test::TempDir dir;
  auto no_fit = test::run_pipeline(chain + "conetriangulate fit=false ! pipereport location=" + dir.file("a.html"), 60);
  EXPECT_FALSE(no_fit.eos);
  EXPECT_NE(no_fit.error_text.find("Laser3dPipeFitMeta"), std::string::npos) << no_fit.error_text;
  /* a directory that does not exist: the file is named, nothing is left behind */
  const std::string missing = dir.file("no-such-dir/a.html");
  auto unwritable = test::run_pipeline(chain + "conetriangulate ! pipereport location=" + missing, 60);
  EXPECT_FALSE(unwritable.eos);
  EXPECT_NE(unwritable.error_text.find("no-such-dir/a"), std::string::npos) << unwritable.error_text;
}

}  // namespace
