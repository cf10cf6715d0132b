// SPDX-License-Identifier: LGPL-2.1-or-later
/* The rig of 001: the rig file (round trip, precise errors, unknown keys), the synthetic rig
 * scene (its truth checked by independent geometry: a reference pixel's exact surface point
 * projects into the other cameras onto pixels whose own exact depth is the same point;
 * occlusion; the moving subject; the checkerboard corners; determinism; gains and noise), 001's
 * sanity checks, and the stereo design calculator against 001's published numbers (eq. 3-16).
 */
#include <laser3d/calibration/calib_file.h>
#include <laser3d/calibration/rig_file.h>
#include <laser3d/geometry/stereo_design.h>
#include <laser3d/simulation/rig_scene.h>

#include "test_util.h"

#include <Eigen/Geometry>

#include <cmath>
#include <fstream>
#include <memory>
#include <numeric>

using namespace laser3d;

namespace {

/* score_depth_map on a hand-made 4 x 3 grid: every count and both error statistics worked out
 * by hand below, so the figures the tests and docs/benchmarks.md quote rest on a scorer that is
 * itself checked. */
TEST(DepthScore, EveryFigureOnAHandMadeGrid) {
  const float nan = NAN;
  laser3d::RigTruth truth;
  truth.width = 4;
  truth.height = 3;
  using laser3d::kRigBackground;
  using laser3d::kRigFace;
  using laser3d::kRigHead;
  using laser3d::kRigPatch;
  /* row 0: face x4; row 1: face, face, patch, patch; row 2: wall, wall, head, face */
  truth.surface = {kRigFace, kRigFace, kRigFace, kRigFace, kRigFace, kRigFace, kRigPatch, kRigPatch,
                   kRigBackground, kRigBackground, kRigHead, kRigFace};
  truth.depth_mm = {400, 400, 400, 400, 410, 410, 420, 420, 800, 800, 390, 405};
  /* seen by 5 cameras except pixel 3 (2 cameras: occluded for min_views 3) and 7 (1 camera) */
  truth.seen_by = {0x1f, 0x1f, 0x1f, 0x03, 0x1f, 0x1f, 0x1f, 0x01, 0x1f, 0x1f, 0x1f, 0x1f};
  /* errors: +0.2, -0.7, +2.0, +4.0 (occluded), none, -20 (gross), patch: +1.0, none (occluded);
   * wall: a depth on pixel 8 (gross: 800 - 300), none on 9; head: +0.3 (not scored); face 11:
   * -0.4; and a zero depth (no depth) nowhere else */
  const std::vector<float> depth = {400.2f, 399.3f, 402.0f, 404.0f, nan,   390.0f,
                                    421.0f, 0.0f,   300.0f, nan,    390.3f, 404.6f};
  const laser3d::DepthScore s = laser3d::score_depth_map(depth.data(), truth, 3);
  EXPECT_EQ(s.roi, 9u) << "face and patch pixels";
  EXPECT_EQ(s.roi_valid, 7u) << "pixels 4 (NaN) and 7 (0) have none";
  EXPECT_EQ(s.within_05, 2u) << "+0.2, -0.4";
  EXPECT_EQ(s.within_1, 4u) << "and -0.7, +1.0";
  EXPECT_EQ(s.within_3, 5u) << "and +2.0";
  EXPECT_EQ(s.gross, 1u) << "-20";
  /* the rest: +0.2 -0.7 +2.0 +4.0 +1.0 -0.4 (float rounding of the depths: 1e-4 mm) */
  const double rest[] = {0.2, -0.7, 2.0, 4.0, 1.0, -0.4};
  double sum = 0, sum2 = 0;
  for (double e : rest) {
    sum += e;
    sum2 += e * e;
  }
  EXPECT_NEAR(s.rms_rest_mm, std::sqrt(sum2 / 6), 1e-4);
  EXPECT_NEAR(s.mean_rest_mm, sum / 6, 1e-4);
  EXPECT_EQ(s.valid_total, 9u) << "every pixel with a depth, the head and the wall included";
  EXPECT_EQ(s.gross_total, 2u) << "-20 on the face, -500 on the wall";
  EXPECT_EQ(s.patch, 2u);
  EXPECT_EQ(s.patch_valid, 1u);
  EXPECT_EQ(s.patch_wrong, 0u) << "+1.0 is within 3 mm";
  EXPECT_EQ(s.occluded, 2u) << "pixels 3 and 7";
  EXPECT_EQ(s.occluded_valid, 1u);
  EXPECT_EQ(s.occluded_wrong, 1u) << "+4.0";
  EXPECT_EQ(s.background, 2u);
  EXPECT_EQ(s.background_valid, 1u);
  EXPECT_DOUBLE_EQ(s.coverage(), 7.0 / 9.0);
  EXPECT_DOUBLE_EQ(s.share(s.within_1), 4.0 / 7.0);
  /* min_views 2: pixel 3 (two cameras) is no longer occluded */
  EXPECT_EQ(laser3d::score_depth_map(depth.data(), truth, 2).occluded, 1u);
}

/* One small face scene for the whole program (rendering is the slow part). */
const RigScene &small_scene() {
  static std::unique_ptr<RigScene> scene = [] {
    RigSceneParams p = RigSceneParams::defaults();
    p.width = 320;
    p.height = 240;
    return std::make_unique<RigScene>(p);
  }();
  return *scene;
}

std::string rewrite(const std::string &text, const std::string &from, const std::string &to) {
  std::string s = text;
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

void write_text(const std::string &path, const std::string &text) { std::ofstream(path) << text; }

}  // namespace

/* ---- the rig file ----------------------------------------------------------------------------- */

TEST(RigFile, RoundTripKeepsEveryNumber) {
  test::TempDir dir;
  const Rig rig = synthetic_plus_rig();
  save_model_file(rig, dir.file("rig.yaml"));
  const Rig back = load_rig(dir.file("rig.yaml"));
  ASSERT_EQ(back.size(), 5);
  for (int i = 0; i < 5; ++i) {
    const RigCamera &a = rig.cameras[size_t(i)], &b = back.cameras[size_t(i)];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.camera.width, b.camera.width);
    EXPECT_DOUBLE_EQ(a.camera.fx, b.camera.fx);
    EXPECT_DOUBLE_EQ(a.camera.cy, b.camera.cy);
    for (size_t k = 0; k < 5; ++k) EXPECT_DOUBLE_EQ(a.camera.dist[k], b.camera.dist[k]);
    EXPECT_LT((a.rotation - b.rotation).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT((a.translation_mm - b.translation_mm).norm(), 1e-12);
  }
}

TEST(RigFile, ErrorsNameTheFileAndTheKey) {
  test::TempDir dir;
  const std::string good = dir.file("rig.yaml");
  save_model_file(synthetic_plus_rig(), good);
  const std::string text = test::read_file(good);
  auto expect_error = [&](const std::string &content, const std::string &key, const std::string &what) {
    const std::string path = dir.file("bad.yaml");
    write_text(path, content);
    try {
      load_rig(path);
      ADD_FAILURE() << "no error for key " << key;
    } catch (const CalibrationError &e) {
      const std::string message = e.what();
      EXPECT_EQ(e.key(), key) << message;
      EXPECT_NE(message.find(path), std::string::npos) << message;
      EXPECT_NE(message.find("'" + key + "'"), std::string::npos) << message;
      EXPECT_NE(message.find(what), std::string::npos) << message;
    }
  };
  /* a misspelt key is unknown (not "missing"), an extra camera's key too */
  expect_error(rewrite(text, "camera_2_translation_mm", "camera_2_translation_mn"), "camera_2_translation_mn",
               "unknown key (nearest known key: 'camera_2_translation_mm')");
  expect_error(text + "camera_5_name: extra\n", "camera_5_name", "(camera_count is 5");
  /* a missing key */
  expect_error(rewrite(text, "camera_count: 5", "camera_count: 6"), "camera_5_image_width", "missing");
  /* a rotation that is not one */
  expect_error(rewrite(text, "camera_0_rotation: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 1., 0.",
                       "camera_0_rotation: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 2., 0."),
               "camera_0_rotation", "not a rotation matrix");
  expect_error(rewrite(text, "rig_format: 1", "rig_format: 2"), "rig_format", "version 2 is not supported");
  /* a file that does not exist */
  try {
    load_rig(dir.file("nothing.yaml"));
    ADD_FAILURE() << "no error for a missing file";
  } catch (const CalibrationError &e) {
    EXPECT_EQ(e.kind(), CalibrationError::Kind::FileNotFound);
  }
}

TEST(RigFile, ReferenceMustBeTheIdentity) {
  test::TempDir dir;
  Rig rig = synthetic_plus_rig();
  std::swap(rig.cameras[0], rig.cameras[1]);
  EXPECT_THROW(rig.validate(), std::invalid_argument);
  EXPECT_THROW(save_model_file(rig, dir.file("rig.yaml")), std::invalid_argument);
}

TEST(RigChecks, Document001Criteria) {
  /* the synthetic rig is built like 001's: baselines 75 mm, rotations about 6 deg */
  const std::vector<RigCheck> checks = check_rig(synthetic_plus_rig(), 75);
  ASSERT_EQ(checks.size(), 4u);
  for (const RigCheck &k : checks) {
    EXPECT_TRUE(k.rotation_ok) << k.camera;
    EXPECT_TRUE(k.baseline_ok) << k.camera;
    EXPECT_GT(k.min_diagonal, 0.98);
    EXPECT_NEAR(k.angle_deg, 6, 1);
    EXPECT_NEAR(k.baseline_mm, 75, 1);
  }
  EXPECT_EQ(checks[0].main_axis, 0); /* left and right along x, top and bottom along y */
  EXPECT_EQ(checks[2].main_axis, 1);
  /* a camera turned by 15 deg fails 001's rotation check (cos 15 deg = 0.966 < 0.98) */
  Rig turned = synthetic_plus_rig();
  turned.cameras[1].rotation = Eigen::AngleAxisd(15 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_FALSE(check_rig(turned, 75)[0].rotation_ok);
  /* a baseline of 90 mm fails the 75 mm +- 10 % check */
  Rig wide = synthetic_plus_rig();
  wide.cameras[2].translation_mm = -wide.cameras[2].rotation * Eigen::Vector3d(90, 0, 0);
  EXPECT_FALSE(check_rig(wide, 75)[1].baseline_ok);
}

/* ---- the synthetic rig scene ------------------------------------------------------------------ */

TEST(RigScene, TruthIsGeometricallyConsistentAcrossCameras) {
  const RigScene &scene = small_scene();
  const Rig &rig = scene.rig();
  const RigView ref = scene.render(0, 0);
  std::vector<RigView> views;
  for (int c = 1; c < 5; ++c) views.push_back(scene.render(c, 0));
  const CameraModel &cam0 = rig.cameras[0].camera;
  int checked = 0, agreeing = 0;
  for (int v = 20; v < ref.height - 20; v += 7)
    for (int u = 20; u < ref.width - 20; u += 7) {
      const size_t i = size_t(v) * size_t(ref.width) + size_t(u);
      if (ref.surface[i] != kRigFace) continue;
      const auto ray = cam0.ray(Eigen::Vector2d(u, v));
      ASSERT_TRUE(ray);
      const Eigen::Vector3d p = *ray * double(ref.depth_mm[i]); /* the surface point, reference frame */
      for (int c = 1; c < 5; ++c) {
        const RigCamera &rc = rig.cameras[size_t(c)];
        const Eigen::Vector3d q = rc.reference_to_camera() * p;
        const auto px = rc.camera.project(q);
        if (!px || px->x() < 2 || px->y() < 2 || px->x() > ref.width - 3 || px->y() > ref.height - 3) continue;
        /* the depth camera c records near that pixel, interpolated between pixel centres */
        const int x0 = int(std::floor(px->x())), y0 = int(std::floor(px->y()));
        const double fx = px->x() - x0, fy = px->y() - y0;
        const RigView &view = views[size_t(c - 1)];
        auto at = [&](int x, int y) { return double(view.depth_mm[size_t(y) * size_t(view.width) + size_t(x)]); };
        const double d = (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) +
                         fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
        ++checked;
        /* bilinear interpolation of a smooth surface: agreement to ~0.1 mm unless occluded */
        if (std::abs(d - q.z()) < 0.2) ++agreeing;
      }
    }
  EXPECT_GT(checked, 1000);
  EXPECT_GT(double(agreeing) / checked, 0.97) << agreeing << " of " << checked;
}

TEST(RigScene, SeenByMarksTheOcclusionBehindTheNose) {
  const RigScene &scene = small_scene();
  const CameraModel &c0 = scene.rig().cameras[0].camera;
  CameraModel grid = CameraModel::ideal(c0.width, c0.height, c0.fx, c0.cx, c0.cy);
  const RigTruth t = scene.truth(0, 0, grid);
  int face = 0, occluded = 0;
  for (size_t i = 0; i < t.seen_by.size(); ++i) {
    if (t.surface[i] != kRigFace) continue;
    ++face;
    EXPECT_TRUE(t.seen_by[i] & 1u); /* the reference always sees what it sees */
    if (__builtin_popcount(t.seen_by[i]) < 5) ++occluded;
  }
  EXPECT_GT(face, 10000);
  /* a band beside and under the nose is hidden from one camera, a small share of the face */
  EXPECT_GT(occluded, 20);
  EXPECT_LT(double(occluded) / face, 0.05);
}

TEST(RigScene, MovingSubjectShiftsTheTruth) {
  RigSceneParams p = RigSceneParams::defaults();
  p.width = 160;
  p.height = 120;
  p.velocity_mm_s = Eigen::Vector3d(0, 0, 100); /* away from the rig */
  const RigScene scene(p);
  EXPECT_NEAR((scene.subject_origin(50000000) - scene.subject_origin(0)).z(), 5.0, 1e-9);
  const CameraModel &c0 = scene.rig().cameras[0].camera;
  const CameraModel grid = CameraModel::ideal(c0.width, c0.height, c0.fx, c0.cx, c0.cy);
  const RigTruth a = scene.truth(0, 0, grid), b = scene.truth(0, 50000000, grid);
  /* a pure translation along z moves every face depth by exactly 5 mm at the image centre */
  const size_t centre = size_t(c0.height / 2) * size_t(c0.width) + size_t(c0.width / 2);
  ASSERT_EQ(a.surface[centre], kRigFace);
  /* the nose ridge at the centre is flat along z: within the lateral shift of the ray, 0.1 mm */
  EXPECT_NEAR(b.depth_mm[centre] - a.depth_mm[centre], 5.0, 0.1);
  /* and the images differ: the subject moved */
  const RigView va = scene.render(0, 0), vb = scene.render(0, 50000000);
  double diff = 0;
  for (size_t i = 0; i < va.luma.size(); ++i) diff += std::abs(va.luma[i] - vb.luma[i]);
  EXPECT_GT(diff / double(va.luma.size()), 2.0);
}

TEST(RigScene, SameArgumentsSameImage) {
  const RigScene &scene = small_scene();
  const RigView a = scene.render(2, 1000), b = scene.render(2, 1000), c = scene.render(2, 2000);
  EXPECT_EQ(a.luma, b.luma);
  EXPECT_NE(a.luma, c.luma); /* the noise is a function of the time */
}

TEST(RigScene, TextureNoiseAndGains) {
  const RigScene &scene = small_scene();
  const RigView v0 = scene.render(0, 0), v2 = scene.render(2, 0);
  /* the face is textured, the patch is not: compare the local variation of the two classes */
  auto local_std = [&](const RigView &v, uint8_t surface) {
    std::vector<double> s;
    for (int y = 2; y < v.height - 2; ++y)
      for (int x = 2; x < v.width - 2; ++x) {
        bool all = true;
        double sum = 0, sum2 = 0;
        for (int dy = -2; dy <= 2; ++dy)
          for (int dx = -2; dx <= 2; ++dx) {
            const size_t i = size_t(y + dy) * size_t(v.width) + size_t(x + dx);
            all &= v.surface[i] == surface;
            sum += v.luma[i];
            sum2 += double(v.luma[i]) * v.luma[i];
          }
        if (all) s.push_back(std::sqrt(std::max(0.0, sum2 / 25 - (sum / 25) * (sum / 25))));
      }
    std::sort(s.begin(), s.end());
    return s.empty() ? 0.0 : s[s.size() / 2];
  };
  const double textured = local_std(v0, kRigFace), flat = local_std(v0, kRigPatch);
  EXPECT_GT(textured, 10.0);  /* 25 % contrast of ~100 DN */
  EXPECT_LT(flat, 3.0);       /* read and shot noise only (1.0 DN, 0.02 DN^2/DN at ~100 DN) */
  EXPECT_GT(flat, 0.8);
  /* camera 2's gain is 1.1: its face is brighter than the reference's */
  auto mean_of = [&](const RigView &v) {
    double sum = 0;
    int n = 0;
    for (size_t i = 0; i < v.luma.size(); ++i)
      if (v.surface[i] == kRigFace) {
        sum += v.luma[i];
        ++n;
      }
    return sum / n;
  };
  EXPECT_NEAR(mean_of(v2) / mean_of(v0), 1.1, 0.04);
}

TEST(RigScene, CheckerboardCornersProjectWhereTheImageShowsThem) {
  RigSceneParams p = RigSceneParams::defaults(RigSceneMode::Checkerboard);
  ASSERT_GE(p.board_poses.size(), 20u); /* 001's 27 positions, those all five cameras see */
  p.board_poses.resize(2);
  const RigScene scene(p);
  EXPECT_EQ(scene.board_view_at(0), 0);
  EXPECT_EQ(scene.board_view_at(p.view_interval_ns + 1), 1);
  EXPECT_EQ(scene.board_view_at(2 * p.view_interval_ns), 0);
  for (int c = 0; c < 5; ++c) {
    const RigView v = scene.render(c, 0);
    const std::vector<RigCorner> corners = scene.corners(c, 0);
    ASSERT_EQ(corners.size(), 48u);
    for (const RigCorner &k : corners) {
      /* around an inner corner the four squares alternate: the diagonal neighbours are alike */
      const int x = int(std::lround(k.pixel.x())), y = int(std::lround(k.pixel.y()));
      auto at = [&](int dx, int dy) { return v.luma[size_t(y + dy) * size_t(v.width) + size_t(x + dx)]; };
      const int d = 4;
      EXPECT_GT(std::abs((at(-d, -d) + at(d, d)) - (at(d, -d) + at(-d, d))), 80.f) << c << " " << k.i << "," << k.j;
    }
  }
}

/* ---- the stereo design calculator (001 section 2) ---------------------------------------------- */

TEST(StereoDesign, ReproducesDocument001) {
  StereoDesign d; /* 001's parameters */
  /* eq. 11 with the square and eq. 12: "a focal length and face distance of respectively 1.7mm
   * and 0.14m" for 0.2 mm, 7.5 cm, m = 1/1.4 um, 2738.4 um, 21.6 cm */
  EXPECT_NEAR(max_focal_mm(d), 1.722, 0.001);
  EXPECT_EQ(std::lround(max_focal_mm(d) * 10), 17);
  EXPECT_NEAR(optimal_distance_mm(d), 135.8, 0.1);
  EXPECT_EQ(std::lround(optimal_distance_mm(d) / 10), 14);
  /* and the definition behind eq. 11: at Z_opt with f_max, eq. 6 gives exactly the wanted step
   * and eq. 10 fills the sensor */
  StereoDesign at_opt = d;
  at_opt.focal_mm = max_focal_mm(d);
  EXPECT_NEAR(depth_step_mm(at_opt, optimal_distance_mm(d)), 0.2, 1e-12);
  EXPECT_NEAR(filling_focal_mm(d, optimal_distance_mm(d)), max_focal_mm(d), 1e-12);
  /* 4.2.3: "1.03mm in depth and 0.19mm in lateral directions" at 0.4 m with the 2.91 mm lens */
  EXPECT_NEAR(depth_step_mm(d, 400), 1.03, 0.005);
  EXPECT_NEAR(lateral_step_mm(d, 400), 0.19, 0.005);
  /* eq. 3 round trip */
  EXPECT_NEAR(depth_from_disparity_mm(d, disparity_px(d, 400)), 400, 1e-9);
  /* eq. 16, 4.3.3: 12.6 m/s, 0.2 mm, K = 1 -> 63000 fps, 0.016 ms */
  EXPECT_NEAR(min_frame_rate_hz(d), 63000, 1e-6);
  EXPECT_NEAR(max_time_offset_s(d) * 1e3, 0.016, 0.0005);
  /* eq. 9: four pairs halve the standard deviation */
  EXPECT_DOUBLE_EQ(multi_baseline_gain(4), 2.0);
}

TEST(StereoDesign, DepthOfFieldBoundsHaveTheChosenCircleOfConfusion) {
  StereoDesign d;
  const auto [near, far] = depth_of_field_mm(d);
  ASSERT_TRUE(far);
  EXPECT_LT(near, d.focus_mm);
  EXPECT_GT(*far, d.focus_mm);
  /* eq. 15 solves eq. 13 for CoC = coc: check it with eq. 13 directly */
  EXPECT_NEAR(circle_of_confusion_mm(d, near), d.coc_um * 1e-3, 1e-9);
  EXPECT_NEAR(circle_of_confusion_mm(d, *far), d.coc_um * 1e-3, 1e-9);
  /* 001 quotes 0.35-0.46 m; with one 1.4 um pixel as the circle the bounds are 339-487 mm (a
   * 1.12 um circle gives 001's 350 mm near bound) */
  EXPECT_NEAR(near, 339.4, 0.5);
  EXPECT_NEAR(*far, 487.0, 0.5);
  d.coc_um = 1.12;
  EXPECT_NEAR(depth_of_field_mm(d).first, 350, 2);
}
