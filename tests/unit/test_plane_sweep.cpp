// SPDX-License-Identifier: LGPL-2.1-or-later
/* The multiviewstereo kernel against the exact truth of the synthetic rig (face at 0.4 m,
 * 640x480, five cameras, true calibration), scored per pixel of the undistorted reference grid
 * (laser3d::score_depth_map; the truth is RigScene's ray casting, independent of the kernel):
 *  - the targets: >= 95 % of the face within 1 mm, >= 75 % within 0.5 mm, < 0.5 %
 *    gross errors (> 10 mm), > 90 % coverage;
 *  - five views beat the best single pair by about eq. 9's factor;
 *  - the untextured patch and the occluded band get no depth rather than a wrong one, and
 *    nothing outside the face (wall behind it, outside the depth range) gets a wrong depth;
 *  - multi-view consistency (min_view_score) removes wrong depths at little cost of coverage;
 *  - the AVX2 and portable kernels agree; the coarse-to-fine search finds what the full sweep
 *    finds;
 *  - bad geometry is refused with one line.
 */
#include "plane_sweep.h"
#include "rig_stereo.h"

#include <laser3d/simulation/rig_scene.h>

#include "test_util.h"

#include <cmath>
#include <cstdio>
#include <memory>

using namespace laser3d;
using namespace multiviewstereo;

namespace {

struct Fixture {
  std::unique_ptr<RigScene> scene;
  std::vector<std::vector<uint8_t>> images;
  RigTruth truth;
};

const Fixture &fixture() {
  static const Fixture f = [] {
    Fixture out;
    out.scene = std::make_unique<RigScene>(RigSceneParams::defaults());
    for (int c = 0; c < out.scene->camera_count(); ++c) out.images.push_back(out.scene->render(c, 0).gray8());
    const CameraModel &ref = out.scene->rig().cameras[0].camera;
    CameraModel grid = CameraModel::ideal(ref.width, ref.height, ref.fx, ref.cx, ref.cy);
    grid.fy = ref.fy;
    out.truth = out.scene->truth(0, 0, grid);
    return out;
  }();
  return f;
}

SweepSettings face_settings() {
  SweepSettings s;
  s.min_depth_mm = 330; /* the face spans ~384-460 mm; the wall (800 mm) is outside */
  s.max_depth_mm = 520;
  return s;
}

SweepOutput run(const std::vector<int> &cameras, const SweepSettings &settings, SweepStats *stats = nullptr,
                int threads = 1) {
  const Fixture &f = fixture();
  std::vector<StreamLayout> layouts(cameras.size(), StreamLayout{polarmap::LumaLayout::Gray8, 640});
  RigStereo stereo(f.scene->rig(), cameras, settings, layouts);
  std::vector<const uint8_t *> planes;
  for (int c : cameras) planes.push_back(f.images[size_t(c)].data());
  SweepOutput out;
  stereo.compute(planes, &out, stats, threads);
  return out;
}

void print(const char *name, const DepthScore &s) {
  std::printf("%-28s coverage %5.1f%%  <=0.5 %5.1f%%  <=1 %5.1f%%  <=3 %5.1f%%  gross %.3f%%  RMS %.3f mm  "
              "patch %zu/%zu  occluded %zu/%zu (wrong %zu)  all gross %zu/%zu\n",
              name, 100 * s.coverage(), 100 * s.share(s.within_05), 100 * s.share(s.within_1),
              100 * s.share(s.within_3), 100 * s.share(s.gross), s.rms_rest_mm, s.patch_valid, s.patch,
              s.occluded_valid, s.occluded, s.occluded_wrong, s.gross_total, s.valid_total);
}

}  // namespace

TEST(PlaneSweep, FiveViewsMeetTheTargets) {
  SweepStats stats;
  const SweepOutput out = run({0, 1, 2, 3, 4}, face_settings(), &stats);
  const DepthScore s = score_depth_map(out.depth_mm.data(), fixture().truth, 5);
  print("five views, best 3 of 4", s);
  EXPECT_EQ(stats.best_views, 3);
  EXPECT_GT(s.roi, 50000u);
  EXPECT_GT(s.coverage(), 0.90);
  EXPECT_GE(s.share(s.within_1), 0.95);
  EXPECT_GE(s.share(s.within_05), 0.75);
  EXPECT_LT(s.share(s.gross), 0.005);
  EXPECT_LT(s.rms_rest_mm, 0.35);
  EXPECT_LT(std::abs(s.mean_rest_mm), 0.1); /* no bias */
  /* untextured and occluded: no depth rather than a wrong one */
  ASSERT_GT(s.patch, 1000u);
  EXPECT_LT(double(s.patch_valid) / double(s.patch), 0.10);
  EXPECT_EQ(s.patch_wrong, 0u);
  ASSERT_GT(s.occluded, 100u);
  EXPECT_LE(double(s.occluded_wrong), 0.05 * double(s.occluded_valid) + 2);
  /* nothing else gets a wrong depth: the wall is outside the depth range, the face's silhouette
   * (where windows straddle the cliff to the wall) is the only risk */
  EXPECT_LT(double(s.gross_total), 0.01 * double(s.valid_total));
  EXPECT_LT(double(s.background_valid), 0.002 * double(s.background));
  /* confidence where there is depth, none elsewhere */
  for (size_t i = 0; i < out.depth_mm.size(); ++i) {
    if (std::isfinite(out.depth_mm[i])) {
      ASSERT_GT(out.confidence[i], 0.f);
      ASSERT_LE(out.confidence[i], 1.f);
    } else {
      ASSERT_EQ(out.confidence[i], 0.f);
    }
  }
}

TEST(PlaneSweep, FiveViewsBeatTheBestPairByEq9) {
  const DepthScore five = score_depth_map(run({0, 1, 2, 3, 4}, face_settings()).depth_mm.data(), fixture().truth, 5);
  double best_pair = HUGE_VAL;
  for (int j = 1; j <= 4; ++j) {
    const DepthScore pair = score_depth_map(run({0, j}, face_settings()).depth_mm.data(), fixture().truth, 5);
    char name[32];
    std::snprintf(name, sizeof name, "pair 0+%d", j);
    print(name, pair);
    best_pair = std::min(best_pair, pair.rms_rest_mm);
    EXPECT_GT(pair.coverage(), 0.85);
  }
  const double ratio = best_pair / five.rms_rest_mm;
  std::printf("best pair RMS %.3f mm / five views %.3f mm = %.2fx (eq. 9: sqrt(3) = 1.73 for the 3 views kept per "
              "plane, 2 for all 4)\n",
              best_pair, five.rms_rest_mm, ratio);
  /* eq. 9 for three combined baselines: 1.73; measured 1.65-1.76. The errors of the pairs share
   * a small common part (the reference image, the sub-pixel fit), so the gain is not quite
   * the noise-limited one. The upper bound is eq. 9's too: the four pairs' errors at most
   * independent, with variances s_j^2 >= s_best^2, the best any combination of them can do is
   * the inverse-variance mean, 1 / sum_j s_j^-2 >= s_best^2 / 4: a gain of at most sqrt(4) = 2
   * over the best pair (keeping 3 of 4 views per plane, or weighting them equally, only does
   * worse). A ratio above 2 would mean the pairs were scored on different pixels or the
   * reference were wrong. */
  EXPECT_GT(ratio, 0.85 * std::sqrt(3.0));
  EXPECT_LT(ratio, 2.0);
}

TEST(PlaneSweep, MultiViewConsistencyRemovesWrongDepthsNotGoodOnes) {
  /* min_view_score: every one of the K views kept at the chosen plane must score at least this
   * much; -1 turns the check off (scores are >= -1) */
  SweepSettings off = face_settings();
  off.min_view_score = -1;
  SweepStats with_stats, off_stats;
  const DepthScore with = score_depth_map(run({0, 1, 2, 3, 4}, face_settings(), &with_stats).depth_mm.data(),
                                          fixture().truth, 5);
  const DepthScore without = score_depth_map(run({0, 1, 2, 3, 4}, off, &off_stats).depth_mm.data(), fixture().truth, 5);
  print("min-view-score 0.4", with);
  print("min-view-score off", without);
  EXPECT_EQ(off_stats.inconsistent, 0u);
  EXPECT_GT(with_stats.inconsistent, 0u);
  /* a share of the pixels it removes are wrong ones (measured: 46 removed, 20 of them gross,
   * at the face's silhouette; none of the face's coverage) */
  EXPECT_LT(with.gross_total, without.gross_total);
  EXPECT_LE(with.occluded_wrong, without.occluded_wrong);
  const size_t removed = without.valid_total - with.valid_total;
  EXPECT_GT(removed, 0u);
  EXPECT_GT(double(without.gross_total - with.gross_total), 0.2 * double(removed));
  /* and cost little of the face */
  EXPECT_GT(with.coverage(), without.coverage() - 0.03);
}

TEST(PlaneSweep, PortableKernelsAgreeWithAvx2) {
  select_kernels(KernelChoice::Auto);
  const std::string fast = kernel_path();
  const SweepOutput a = run({0, 1, 2, 3, 4}, face_settings());
  select_kernels(KernelChoice::Portable);
  const std::string portable = kernel_path();
  const SweepOutput b = run({0, 1, 2, 3, 4}, face_settings());
  select_kernels(KernelChoice::Auto);
  if (fast == portable) GTEST_SKIP() << "only the " << portable << " kernels on this CPU";
  size_t both = 0, same = 0, only_one = 0;
  for (size_t i = 0; i < a.depth_mm.size(); ++i) {
    const bool va = std::isfinite(a.depth_mm[i]), vb = std::isfinite(b.depth_mm[i]);
    if (va && vb) {
      ++both;
      if (std::abs(a.depth_mm[i] - b.depth_mm[i]) < 0.01f) ++same;
    } else if (va != vb) {
      ++only_one;
    }
  }
  /* FMA changes the last bits of a few sums: decisions at a threshold may differ, nothing else */
  EXPECT_GT(double(same), 0.999 * double(both)) << fast << " vs " << portable;
  EXPECT_LT(double(only_one), 0.002 * double(both));
}

TEST(PlaneSweep, ThreadsShareTilesWithoutChangingTheResult) {
  const SweepOutput a = run({0, 1, 2, 3, 4}, face_settings(), nullptr, 1);
  const SweepOutput b = run({0, 1, 2, 3, 4}, face_settings(), nullptr, 3);
  ASSERT_EQ(a.depth_mm.size(), b.depth_mm.size());
  for (size_t i = 0; i < a.depth_mm.size(); ++i)
    ASSERT_TRUE(a.depth_mm[i] == b.depth_mm[i] || (std::isnan(a.depth_mm[i]) && std::isnan(b.depth_mm[i]))) << i;
}

TEST(PlaneSweep, CoarseToFineFindsWhatTheFullSweepFinds) {
  SweepSettings full = face_settings();
  full.coarse_to_fine = false;
  SweepStats coarse_stats, full_stats;
  const SweepOutput a = run({0, 1, 2, 3, 4}, face_settings(), &coarse_stats);
  const SweepOutput b = run({0, 1, 2, 3, 4}, full, &full_stats);
  const DepthScore sa = score_depth_map(a.depth_mm.data(), fixture().truth, 5);
  const DepthScore sb = score_depth_map(b.depth_mm.data(), fixture().truth, 5);
  print("coarse to fine", sa);
  print("every plane", sb);
  EXPECT_NEAR(sa.coverage(), sb.coverage(), 0.01);
  EXPECT_NEAR(sa.share(sa.within_05), sb.share(sb.within_05), 0.01);
  EXPECT_LE(sa.gross, sb.gross + 5);
  /* and it searches a fraction of the planes */
  EXPECT_LT(double(coarse_stats.plane_evaluations + coarse_stats.coarse_plane_evaluations),
            0.4 * double(full_stats.plane_evaluations));
}

TEST(PlaneSweep, SssdWithMatchedCamerasAndZnccWithGains) {
  /* Okutomi-Kanade's SSSD assumes radiometrically matched cameras; with the scene's gains
   * (0.9..1.1), offsets and vignetting ZNCC is the robust choice. Both work on the face. */
  SweepSettings sssd = face_settings();
  sssd.cost = Cost::Sssd;
  const DepthScore s = score_depth_map(run({0, 1, 2, 3, 4}, sssd).depth_mm.data(), fixture().truth, 5);
  print("sssd", s);
  EXPECT_GT(s.coverage(), 0.9);
  EXPECT_GE(s.share(s.within_1), 0.95);
}

TEST(PlaneSweep, BadGeometryIsRefused) {
  SweepGeometry g;
  g.width = 640;
  g.height = 480;
  g.fx = g.fy = 700;
  g.cx = 319.5;
  g.cy = 239.5;
  g.centres = {Eigen::Vector3d::Zero(), Eigen::Vector3d(75, 0, 5)};
  auto message = [&](const SweepSettings &s) {
    try {
      PlaneSweep sweep(g, s);
      return std::string();
    } catch (const std::invalid_argument &e) {
      return std::string(e.what());
    }
  };
  SweepSettings s;
  EXPECT_EQ(message(s), "");
  s.min_depth_mm = -50; /* behind the cameras */
  EXPECT_NE(message(s).find("behind or at the cameras"), std::string::npos) << message(s);
  s.min_depth_mm = 5; /* in front of the reference, but not of camera 1 (z = 5 mm) */
  EXPECT_NE(message(s).find("behind or at the cameras"), std::string::npos) << message(s);
  s = SweepSettings{};
  s.min_depth_mm = 600;
  s.max_depth_mm = 400;
  EXPECT_NE(message(s).find("empty depth range"), std::string::npos);
  s = SweepSettings{};
  s.window = 8;
  EXPECT_NE(message(s).find("window must be odd"), std::string::npos);
  s = SweepSettings{};
  s.best_views = 2;
  EXPECT_NE(message(s).find("best-views 2 exceeds"), std::string::npos);
  g.centres = {Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 30)};
  EXPECT_NE(message(SweepSettings{}).find("no baseline"), std::string::npos);
}
