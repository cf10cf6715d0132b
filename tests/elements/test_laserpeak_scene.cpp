/* laserpeak end to end on laserscenesrc's rendered scenes, against the scene's exact truth
 * (gst-libs/laser3d/simulation/scene.h): the detected stripe must lie on the analytic stripe curve within
 * the error the scene's own noise and speckle allow. */
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>
#include <laser3d/simulation/scene.h>

#include <gst/app/gstappsink.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "test_util.h"

using namespace laser3d;

namespace {

/* The row where the (open, dense) truth polyline crosses column x, NaN if it does not. */
double curve_row_at(const StripeCurve &curve, double x) {
  for (size_t i = 1; i < curve.points.size(); ++i) {
    const Eigen::Vector2d a = curve.points[i - 1].pixel, b = curve.points[i].pixel;
    if ((a.x() - x) * (b.x() - x) > 0 || a.x() == b.x()) continue;
    const double t = (x - a.x()) / (b.x() - a.x());
    return a.y() + t * (b.y() - a.y());
  }
  return std::nan("");
}

std::vector<GstBuffer *> run_and_collect(const std::string &launch, size_t expected) {
  std::vector<GstBuffer *> buffers;
  auto r = test::run_pipeline(launch + " ! appsink name=out sync=false emit-signals=true", 60,
                              [&](GstElement *pipeline) {
                                GstElement *sink = gst_bin_get_by_name(GST_BIN(pipeline), "out");
                                g_signal_connect(
                                    sink, "new-sample",
                                    G_CALLBACK(+[](GstAppSink *s, gpointer data) -> GstFlowReturn {
                                      GstSample *sample = gst_app_sink_pull_sample(s);
                                      static_cast<std::vector<GstBuffer *> *>(data)->push_back(
                                          gst_buffer_ref(gst_sample_get_buffer(sample)));
                                      gst_sample_unref(sample);
                                      return GST_FLOW_OK;
                                    }),
                                    &buffers);
                                gst_object_unref(sink);
                              });
  EXPECT_TRUE(r.eos) << r.error_text;
  EXPECT_EQ(buffers.size(), expected);
  return buffers;
}

}  // namespace

TEST(LaserPeakScene, ConveyorStripeLiesOnTheSceneCurve) {
  /* The bare belt lit by the line laser, searched column by column (000's layout). The
   * window-centroid error comes from two sources, both known from the scene's image model:
   *   speckle: relative sigma s on the laser light; for a Gaussian cross-section of sigma w
   *            (along the column) and independent samples the centroid moves by
   *            s sqrt(sum g_i^2 (i - c)^2) / sum g_i = s sqrt(w^3 sqrt(pi) / 2) / (w sqrt(2 pi))
   *   sensor noise n on the samples above the threshold (|i - c| <~ 2 w):
   *            n sqrt(sum (i - c)^2) / sum g_i with sum g_i = A w sqrt(2 pi), A the stripe level.
   * Speckle is correlated over ~1 px (two samples move together: x sqrt 2), so the predicted
   * per-column sigma is sqrt 2 x the root sum of squares (about 0.07 px here). Required: the
   * RMS error within 1.25 x the predicted sigma, every column within 5 sigma (2500 samples of
   * a Gaussian stay inside 4 sigma), and the median error (the bias) below 0.02 px. */
  SceneParams params = SceneParams::defaults(SceneKind::Conveyor);
  params.conveyor.objects = ConveyorParams::preset(ConveyorPreset::Empty);
  const Scene scene(params, 640, 480);
  const size_t frames = 4;
  std::vector<GstBuffer *> buffers = run_and_collect(
      "laserscenesrc scene=conveyor conveyor-preset=empty num-buffers=4 ! laserpeak axis=columns",
      frames);
  const double s = params.image.speckle, n = params.image.noise_sigma;
  std::vector<double> signed_errors;
  int compared = 0, outside = 0;
  double predicted_square = 0;
  for (size_t k = 0; k < buffers.size(); ++k) {
    BufferPtr owned(buffers[k]);
    EXPECT_EQ(GST_BUFFER_PTS(owned.get()), gst_util_uint64_scale(k, GST_SECOND, 30));
    const FrameTruth truth = scene.truth(k, double(k) / 30.0);
    ASSERT_EQ(truth.curves.size(), 1u) << "one unbroken line on the bare belt";
    const StripeCurve &curve = truth.curves[0];
    ProfileView v(owned.get(), GST_MAP_READ);
    ASSERT_EQ(v.size(), 640u);
    for (size_t x = 0; x < v.size(); ++x) {
      const double row = curve_row_at(curve, double(x));
      if (std::isnan(row)) continue;
      /* the curve's slope here widens the column cross-section: w = sigma sqrt(1 + slope^2) */
      const double dx = 1.0, slope = (curve_row_at(curve, x + dx) - curve_row_at(curve, x - dx)) / (2 * dx);
      if (std::isnan(slope) || x < 12 || x + 12 >= v.size()) continue; /* the line's ends */
      const double w = params.image.stripe_sigma_px * std::sqrt(1 + slope * slope);
      double level = 0;
      for (const StripePoint &p : curve.points)
        if (std::abs(p.pixel.x() - double(x)) < 1.0) level = p.level;
      ASSERT_GT(level, 20.0);
      const double area = level * w * std::sqrt(2 * M_PI);
      const double speckle = s * std::sqrt(w * w * w * std::sqrt(M_PI) / 2) / (w * std::sqrt(2 * M_PI));
      double moment = 0;
      for (int i = 1; i <= int(std::ceil(2 * w)); ++i) moment += 2.0 * i * i;
      const double noise = n * std::sqrt(moment) / area;
      const double sigma = std::sqrt(2.0) * std::hypot(speckle, noise);
      const double bound = 5 * sigma;
      predicted_square += sigma * sigma;
      const ProfileSample &p = v[x];
      ASSERT_TRUE(std::isfinite(p.position)) << "frame " << k << " column " << x;
      const double error = p.position - row;
      signed_errors.push_back(error);
      ++compared;
      if (std::abs(error) > bound) {
        ++outside;
        ADD_FAILURE() << "frame " << k << " column " << x << ": detected " << p.position
                      << ", scene curve " << row << ", bound " << bound << " px";
        if (outside > 10) return;
      }
    }
  }
  ASSERT_GT(compared, int(frames) * 500) << "the line crosses most columns";
  std::sort(signed_errors.begin(), signed_errors.end());
  double square = 0;
  for (double e : signed_errors) square += e * e;
  const double median = signed_errors[signed_errors.size() / 2];
  const double rms = std::sqrt(square / double(compared));
  const double predicted = std::sqrt(predicted_square / double(compared));
  std::printf("conveyor: %d columns, median error %+.4f px, RMS %.4f px (predicted %.4f px)\n",
              compared, median, rms, predicted);
  EXPECT_LT(std::abs(median), 0.02);
  EXPECT_LT(rms, 1.25 * predicted);
}

TEST(LaserPeakScene, PipeRingLandsOnThePredictedPolarRow) {
  /* 002's chain: the cone laser's ring on the pipe wall (aligned sensor, centred pipe),
   * undistorted and unwrapped by polarmap with the scene's own camera (Table I with its barrel
   * distortion), searched per polar column. Without speckle and sensor noise the only errors
   * are the bilinear resampling and the centroid of a sampled Gaussian: the ring must land on
   * the row the scene truth predicts, r(theta) = |u(theta) - c| with u the ideal (undistorted)
   * image of the lit wall point, row = (r - radius-start) / radius-step, within 0.05 px at every
   * angle (issue 3's bound for polarmap's synthetic ring). */
  SceneParams params = SceneParams::defaults(SceneKind::Pipe);
  params.image.speckle = 0;
  params.image.noise_sigma = 0;
  const Scene scene(params, 640, 480);
  const std::string calib = test::source_root() + "/pipelines/calib/";
  std::vector<GstBuffer *> buffers = run_and_collect(
      "laserscenesrc scene=pipe speckle=0 noise-sigma=0 num-buffers=2 ! polarmap camera-file=" +
          calib + "pirate-camera-640x480.yaml ! laserpeak",
      2);
  ASSERT_EQ(buffers.size(), 2u);
  /* the grid polarmap chose (its defaults: centre = principal point, 720 x 256, 1 px rows) */
  const CameraModel camera = pirate_camera();
  PolarGrid grid;
  grid.center_x = camera.cx;
  grid.center_y = camera.cy;
  grid.radius_start = 0;
  grid.radius_step = 1;
  grid.angle_start_deg = 0;
  grid.angle_step_deg = 0.5;
  double worst = 0;
  int compared = 0;
  for (size_t k = 0; k < buffers.size(); ++k) {
    BufferPtr owned(buffers[k]);
    const FrameTruth truth = scene.truth(k, double(k) / 30.0);
    ASSERT_EQ(truth.curves.size(), 1u);
    const StripeCurve &ring = truth.curves[0];
    ProfileView v(owned.get(), GST_MAP_READ);
    ASSERT_EQ(v.size(), 720u);
    const Eigen::Vector2d c(grid.center_x, grid.center_y);
    for (size_t j = 0; j < v.size(); ++j) {
      const double theta = grid.angle_deg_at(double(j)) * M_PI / 180;
      const Eigen::Vector2d ray(std::cos(theta), std::sin(theta)), normal(-ray.y(), ray.x());
      /* the ring segment the ray from c crosses */
      double radius = std::nan("");
      const size_t count = ring.points.size();
      for (size_t i = 0; i < count && std::isnan(radius); ++i) {
        const Eigen::Vector2d a = ring.points[i].ideal_pixel - c,
                              b = ring.points[(i + 1) % count].ideal_pixel - c;
        const double da = normal.dot(a), db = normal.dot(b);
        if (da * db > 0 || da == db) continue;
        const Eigen::Vector2d hit = a + (da / (da - db)) * (b - a);
        if (hit.dot(ray) > 0) radius = hit.norm();
      }
      ASSERT_FALSE(std::isnan(radius)) << "angle " << j;
      const double row = (radius - grid.radius_start) / grid.radius_step;
      ASSERT_TRUE(std::isfinite(v[j].position)) << "angle " << j;
      worst = std::max(worst, std::abs(v[j].position - row));
      EXPECT_NEAR(v[j].position, row, 0.05) << "frame " << k << " angle " << j;
      ++compared;
    }
  }
  std::printf("pipe: %d angles, worst row error %.4f px\n", compared, worst);
}
