// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* The scene model (laser3d/simulation/scene.h) against independent computations: stripe points lie on the
 * cone (ConeSensor::cone_residual, 002 eq. 5) and on the pipe wall / object surfaces / target,
 * cv::projectPoints of them gives the image points, shadowing and occlusion checked by marching
 * along the rays, 002 eq. 10 for the aligned ring; the rendered stripe centre (intensity
 * centroid across the stripe, noise-free) within 0.02 px of the analytic curve; checkerboard
 * corners found by cv::findChessboardCorners + cornerSubPix within 0.05 px of their
 * projections; seed determinism; scene files and the truth structure round trip. */
#include <laser3d/calibration/calib_file.h>
#include <laser3d/calibration/model_files.h>
#include <laser3d/core/numeric.h>
#include <laser3d/geometry/cone_model.h>
#include <laser3d/gst/scene_structure.h>
#include <laser3d/simulation/scene.h>

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <algorithm>
#include <fstream>
#include <map>
#include <numeric>

#include "test_util.h"

using namespace laser3d;

namespace {


SceneParams noise_free(SceneParams p) {
  p.image.noise_sigma = 0;
  p.image.speckle = 0;
  p.image.ambient = 0;
  p.image.spot_level = 0;
  p.image.glow_level = 0;
  return p;
}

std::vector<float> render(const Scene &scene, uint64_t frame, double t, FrameTruth *truth) {
  std::vector<float> luma(size_t(scene.width()) * size_t(scene.height()));
  scene.render(frame, t, luma.data(), size_t(scene.width()), truth);
  return luma;
}

/* cv::projectPoints with the scene's (scaled) camera. */
std::vector<cv::Point2d> opencv_project(const CameraModel &c, const std::vector<cv::Point3d> &pts) {
  const cv::Mat k = (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
  cv::Mat d(1, c.num_coefficients, CV_64F);
  for (int i = 0; i < c.num_coefficients; ++i) d.at<double>(i) = c.dist[size_t(i)];
  std::vector<cv::Point2d> out;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, d, out);
  return out;
}

void expect_projection_matches_opencv(const Scene &scene, const FrameTruth &truth) {
  std::vector<cv::Point3d> pts;
  std::vector<Eigen::Vector2d> pixels;
  for (const StripeCurve &c : truth.curves)
    for (const StripePoint &p : c.points) {
      pts.emplace_back(p.camera_point.x(), p.camera_point.y(), p.camera_point.z());
      pixels.push_back(p.pixel);
    }
  ASSERT_FALSE(pts.empty());
  const auto projected = opencv_project(scene.camera(), pts);
  double worst = 0;
  for (size_t i = 0; i < pts.size(); ++i)
    worst = std::max(worst, std::hypot(projected[i].x - pixels[i].x(), projected[i].y - pixels[i].y()));
  EXPECT_LT(worst, 1e-6) << "truth pixels vs cv::projectPoints, px";
}

/* Independent pipe wall (scene.h's definition written out again here). */
double expected_wall_radius(const PipeParams &p, double phi, double s) {
  const double a = p.radius_mm * (1 + p.ovality / 2), b = p.radius_mm * (1 - p.ovality / 2);
  const double rel = phi - p.ovality_angle_deg * kDeg;
  double r = a * b / std::sqrt(std::pow(b * std::cos(rel), 2) + std::pow(a * std::sin(rel), 2));
  double dphi = std::fmod(phi - p.dent.angle_deg * kDeg, 2 * M_PI);
  if (dphi > M_PI) dphi -= 2 * M_PI;
  if (dphi < -M_PI) dphi += 2 * M_PI;
  const double arc = p.radius_mm * std::abs(dphi);
  if (p.dent.depth_mm > 0 && arc < p.dent.width_mm / 2) {
    double h = 1;
    if (p.dent.length_mm > 0) {
      const double ds = std::abs(s - p.dent.position_mm);
      h = ds < p.dent.length_mm / 2 ? 0.5 * (1 + std::cos(2 * M_PI * ds / p.dent.length_mm)) : 0;
    }
    r -= p.dent.depth_mm * h * 0.5 * (1 + std::cos(2 * M_PI * arc / p.dent.width_mm));
  }
  return r;
}

struct CentroidStats {
  size_t count = 0;
  double mean = 0, mean_abs = 0, rms = 0, worst = 0;
};

/* The rendered stripe centre against the analytic polyline: wherever a curve crosses an
 * integer column with |slope| <= 1 (or an integer row with |slope| >= 1), the intensity
 * centroid over +-(4 sigma + 1) px along that column (row) minus the crossing. Crossings
 * near a curve end or near another curve are skipped (the centroid there measures both). */
CentroidStats centroid_errors(const std::vector<float> &luma, int width, int height,
                              const FrameTruth &truth, double sigma) {
  const int half = int(std::ceil(4 * sigma + 1));
  struct Crossing {
    bool column;
    int line;
    double where;
    size_t curve;
    double arc_from_end;
  };
  std::vector<Crossing> crossings;
  for (size_t ci = 0; ci < truth.curves.size(); ++ci) {
    const StripeCurve &c = truth.curves[ci];
    const size_t n = c.points.size(), m = c.closed ? n : n - 1;
    std::vector<double> arc(n + 1, 0);
    for (size_t i = 0; i < m; ++i)
      arc[i + 1] = arc[i] + (c.points[(i + 1) % n].pixel - c.points[i].pixel).norm();
    const double total = arc[m];
    for (size_t i = 0; i < m; ++i) {
      const Eigen::Vector2d a = c.points[i].pixel, b = c.points[(i + 1) % n].pixel;
      const Eigen::Vector2d d = b - a;
      if (d.norm() < 1e-9) continue;
      const bool flat = std::abs(d.y()) <= std::abs(d.x());
      const double a0 = flat ? a.x() : a.y(), a1 = flat ? b.x() : b.y();
      for (int line = int(std::ceil(std::min(a0, a1))); line < std::max(a0, a1); ++line) {
        const double f = (line - a0) / (a1 - a0);
        const double where = flat ? a.y() + f * d.y() : a.x() + f * d.x();
        const double s = arc[i] + f * d.norm();
        crossings.push_back({flat, line, where, ci, c.closed ? 1e9 : std::min(s, total - s)});
      }
    }
  }
  CentroidStats st;
  double sum = 0, sum_abs = 0, sum2 = 0;
  for (const Crossing &x : crossings) {
    if (x.arc_from_end < 6 * sigma) continue;
    if (x.line < 0 || x.line >= (x.column ? width : height)) continue;
    const int centre = int(std::lround(x.where));
    if (centre - half < 0 || centre + half >= (x.column ? height : width)) continue;
    /* another crossing of the same line nearby (a second curve or a fold) disturbs the window */
    bool crowded = false;
    for (const Crossing &o : crossings)
      if (&o != &x && o.column == x.column && o.line == x.line && std::abs(o.where - x.where) < 2 * half + 2)
        crowded = true;
    if (crowded) continue;
    double mass = 0, moment = 0;
    for (int k = centre - half; k <= centre + half; ++k) {
      const float v = x.column ? luma[size_t(k) * size_t(width) + size_t(x.line)]
                               : luma[size_t(x.line) * size_t(width) + size_t(k)];
      mass += v;
      moment += v * k;
    }
    if (!(mass > 0)) continue;
    const double e = moment / mass - x.where;
    sum += e;
    sum_abs += std::abs(e);
    sum2 += e * e;
    st.worst = std::max(st.worst, std::abs(e));
    ++st.count;
  }
  if (st.count) {
    st.mean = sum / double(st.count);
    st.mean_abs = sum_abs / double(st.count);
    st.rms = std::sqrt(sum2 / double(st.count));
  }
  return st;
}

SceneParams misaligned_pipe() {
  SceneParams p = SceneParams::defaults(SceneKind::Pipe);
  p.cone = ConeSensor::pirate_prototype();
  p.pipe.offset_x_mm = 3.5;
  p.pipe.offset_y_mm = -2.0;
  p.pipe.tilt_x_deg = 1.5;
  p.pipe.tilt_y_deg = -2.5;
  p.pipe.ovality = 0.04;
  p.pipe.ovality_angle_deg = 30;
  p.pipe.dent = PipeDent{2.5, 120, 25, 60, 110};
  p.speed_mm_s = 40;
  return p;
}

/* ---- pipe ----------------------------------------------------------------------------------- */

TEST(ScenePipe, StripePointsLieOnTheConeAndTheWallAndProjectLikeOpenCV) {
  const SceneParams p = misaligned_pipe();
  const Scene scene(p, 640, 480);
  for (double t : {0.0, 0.8}) {
    const FrameTruth truth = scene.truth(0, t);
    ASSERT_EQ(truth.curves.size(), 1u);
    EXPECT_TRUE(truth.curves[0].closed);
    EXPECT_GT(truth.point_count(), 1200u);
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(p.pipe.tilt_y_deg * kDeg, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(p.pipe.tilt_x_deg * kDeg, Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    const Eigen::Vector3d origin(p.pipe.offset_x_mm, p.pipe.offset_y_mm, 0);
    double worst_cone = 0, worst_wall = 0, worst_theta = 0, worst_gap = 0;
    const auto &pts = truth.curves[0].points;
    for (size_t i = 0; i < pts.size(); ++i) {
      const StripePoint &sp = pts[i];
      worst_cone = std::max(worst_cone, std::abs(p.cone.cone_residual(sp.camera_point)));
      const Eigen::Vector3d q = r.transpose() * (sp.camera_point - origin);
      const double phi = std::atan2(q.y(), q.x());
      const double s = r.col(2).dot(sp.camera_point) + p.speed_mm_s * t;
      worst_wall = std::max(worst_wall, std::abs(std::hypot(q.x(), q.y()) - expected_wall_radius(p.pipe, phi, s)));
      const Eigen::Vector3d proj = p.cone.to_projector(sp.camera_point);
      worst_theta = std::max(worst_theta, std::abs(std::remainder(std::atan2(proj.y(), proj.x()) - sp.theta_rad, 2 * M_PI)));
      EXPECT_NEAR(sp.deviation_mm, sp.wall_radius_mm - p.pipe.radius_mm, 1e-12);
      worst_gap = std::max(worst_gap, (pts[(i + 1) % pts.size()].pixel - sp.pixel).norm());
    }
    EXPECT_LT(worst_cone, 1e-7) << "mm off the cone (002 eq. 5)";
    EXPECT_LT(worst_wall, 1e-7) << "mm off the wall";
    EXPECT_LT(worst_theta, 1e-9) << "cone angle theta (eq. 4)";
    EXPECT_LE(worst_gap, 0.75 + 1e-9) << "polyline spacing, px";
    expect_projection_matches_opencv(scene, truth);
  }
}

TEST(ScenePipe, AlignedRingFollowsEquation10) {
  SceneParams p = SceneParams::defaults(SceneKind::Pipe);
  p.camera = CameraModel::ideal(640, 480, 375.5, 319.5, 239.5);
  const Scene scene(p, 640, 480);
  const FrameTruth truth = scene.truth(0, 0);
  ASSERT_EQ(truth.curves.size(), 1u);
  for (const StripePoint &sp : truth.curves[0].points) {
    const double r_c = (sp.ideal_pixel - Eigen::Vector2d(319.5, 239.5)).norm();
    const auto eq10 = triangulate_aligned(p.cone, r_c, 375.5);
    ASSERT_TRUE(eq10);
    EXPECT_NEAR(eq10->radius_mm, 59.0, 1e-8);
    EXPECT_NEAR(eq10->depth_mm, sp.camera_point.z(), 1e-8);
  }
  /* 002 eq. 9: r_c = f R / Z with R = 59 mm and Z = R / tan(alpha) - t_z */
  const double z = 59.0 / std::tan(17.4 * kDeg) - 76.3;
  const double r_c = 375.5 * 59.0 / z;
  EXPECT_NEAR((truth.curves[0].points[0].ideal_pixel - Eigen::Vector2d(319.5, 239.5)).norm(), r_c, 1e-8);
}

TEST(ScenePipe, DentOvalityAndOccludedSector) {
  SceneParams p = SceneParams::defaults(SceneKind::Pipe);
  p.pipe.dent = PipeDent{3.0, 60, 30, 0, 0};
  p.pipe.ovality = 0.06;
  p.pipe.ovality_angle_deg = 0;
  p.occlusion = ConeOcclusion{200, 15};
  const Scene scene(p, 640, 480);
  const FrameTruth truth = scene.truth(0, 0);
  ASSERT_EQ(truth.curves.size(), 1u);
  EXPECT_FALSE(truth.curves[0].closed);
  double deepest = 0, deepest_angle = 0, rmin = 1e9, rmax = 0;
  double first_theta = 1e9, last_theta = -1e9;
  for (const StripePoint &sp : truth.curves[0].points) {
    double th = std::fmod(sp.theta_rad / kDeg, 360.0);
    if (th < 0) th += 360;
    EXPECT_FALSE(th >= 200 && th < 215) << "lit inside the occluded sector at " << th;
    const double rel = th < 200 ? th + 360 : th;
    first_theta = std::min(first_theta, rel);
    last_theta = std::max(last_theta, rel);
    const double ideal = p.pipe.radius_mm * 0 + expected_wall_radius([&] {
      PipeParams q = p.pipe;
      q.dent.depth_mm = 0;
      return q;
    }(), sp.wall_angle_rad, 0);
    const double dent = ideal - sp.wall_radius_mm;
    if (dent > deepest) {
      deepest = dent;
      deepest_angle = sp.wall_angle_rad / kDeg;
    }
    if (std::abs(std::remainder(sp.wall_angle_rad / kDeg - 60, 360)) > 40) {
      rmin = std::min(rmin, sp.wall_radius_mm);
      rmax = std::max(rmax, sp.wall_radius_mm);
    }
  }
  EXPECT_NEAR(first_theta, 215, 1e-6) << "the sector ends exactly";
  EXPECT_NEAR(last_theta, 360 + 200, 1e-6) << "the sector starts exactly";
  EXPECT_NEAR(deepest, 3.0, 0.01) << "dent depth at its centre";
  EXPECT_NEAR(deepest_angle, 60, 0.5);
  EXPECT_NEAR(rmax, 59 * 1.03, 0.01) << "ovality: major semi-axis";
  EXPECT_NEAR(rmin, 59 * 0.97, 0.01) << "ovality: minor semi-axis";
  EXPECT_NEAR(scene.pipe_wall_radius(60 * kDeg, 0), 59 * std::sqrt(0.97 * 1.03 * 0.97 * 1.03 /
                                                                    (std::pow(0.97 * 0.5, 2) + std::pow(1.03 * 0.866025403784, 2))) - 3.0,
              1e-9);
}

/* The top of pipe-ovality's range (scene_parameters.h): the stripe still lies on the cone and
 * on the ellipse with semi-axes 1.25 R and 0.75 R. */
TEST(ScenePipe, OvalityAtTheTopOfItsRange) {
  SceneParams p = SceneParams::defaults(SceneKind::Pipe);
  p.pipe.ovality = 0.5;
  p.pipe.ovality_angle_deg = 30;
  const Scene scene(p, 640, 480);
  const FrameTruth truth = scene.truth(0, 0);
  ASSERT_EQ(truth.curves.size(), 1u);
  EXPECT_TRUE(truth.curves[0].closed);
  double rmin = 1e9, rmax = 0;
  for (const StripePoint &sp : truth.curves[0].points) {
    const double r = std::hypot(sp.scene_point.x(), sp.scene_point.y());
    const double phi = std::atan2(sp.scene_point.y(), sp.scene_point.x());
    EXPECT_NEAR(r, expected_wall_radius(p.pipe, phi, sp.scene_point.z()), 1e-6);
    EXPECT_NEAR(p.cone.cone_residual(sp.camera_point), 0, 1e-6);
    rmin = std::min(rmin, r);
    rmax = std::max(rmax, r);
  }
  EXPECT_NEAR(rmax, 59 * 1.25, 0.01);
  EXPECT_NEAR(rmin, 59 * 0.75, 0.01);
}

TEST(ScenePipe, MotionAlongThePipeMovesAnAxialDent) {
  SceneParams p = SceneParams::defaults(SceneKind::Pipe);
  p.pipe.dent = PipeDent{2.0, -90, 30, 20, 300};
  p.speed_mm_s = 100;
  const Scene scene(p, 640, 480);
  /* the ring on the wall is at s = Z_ring + speed t (aligned sensor: every point at one Z);
   * the generator meets the dent centre (radius 57 mm) at Z = 57 / tan(alpha) - t_z, so the
   * full depth is seen when that Z + speed t = 300 mm */
  const double z_ring = 59.0 / std::tan(17.4 * kDeg) - 76.3;
  const double z_dent = 57.0 / std::tan(17.4 * kDeg) - 76.3;
  for (double t : {0.0, (300 - z_dent) / 100.0}) {
    const FrameTruth truth = scene.truth(0, t);
    double deepest = 0;
    for (const StripePoint &sp : truth.curves.at(0).points) {
      /* s = a . X_c + speed t (a = e_z here); undisturbed wall: the aligned ring's Z */
      EXPECT_NEAR(sp.scene_point.z(), sp.camera_point.z() + 100 * t, 1e-9);
      if (sp.deviation_mm > -1e-12) {
        EXPECT_NEAR(sp.camera_point.z(), z_ring, 1e-6);
      }
      deepest = std::max(deepest, -sp.deviation_mm);
    }
    if (t == 0) {
      EXPECT_LT(deepest, 1e-9) << "dent not reached yet";
    } else {
      EXPECT_NEAR(deepest, 2.0, 0.01) << "the ring crosses the dent centre";
    }
  }
  /* pipe_to_camera maps the pipe frame (x_p, y_p, s) of a truth point to its camera point */
  const FrameTruth truth = scene.truth(0, 0.4);
  for (const StripePoint &sp : truth.curves[0].points)
    EXPECT_LT((scene.pipe_to_camera(0.4) * sp.scene_point - sp.camera_point).norm(), 1e-9);
}

/* A run: two dents and an oval stretch at known positions; the wall and the per-ring truth
 * follow the parameters (checked against the formulas of scene.h written out here). */
TEST(ScenePipe, RunWithDentsAndAnOvalStretchAtKnownPositions) {
  test::TempDir dir;
  const std::string path = dir.file("run.yaml");
  std::ofstream(path) << "%YAML:1.0\n---\n"
                         "scene: pipe\nspeed: 100\n"
                         "dents:\n"
                         "  - { depth_mm: 2.5, angle_deg: 140, width_mm: 30, length_mm: 20, position_mm: 150 }\n"
                         "  - { depth_mm: 1.5, angle_deg: 300, width_mm: 24, length_mm: 16, position_mm: 260 }\n"
                         "oval-stretches:\n"
                         "  - { ovality: 0.04, angle_deg: 30, start_mm: 320, end_mm: 380 }\n";
  SceneParams p = SceneParams::defaults(SceneKind::Pipe);
  p.load_scene_file(path);
  ASSERT_EQ(p.pipe_run.dents.size(), 2u);
  ASSERT_EQ(p.pipe_run.oval_stretches.size(), 1u);
  EXPECT_DOUBLE_EQ(p.pipe_run.dents[1].position_mm, 260);
  EXPECT_DOUBLE_EQ(p.pipe_run.oval_stretches[0].end_mm, 380);
  const Scene scene(p, 640, 480);
  const double R = 59;
  /* dent centres: full depth; outside everything: round */
  EXPECT_NEAR(scene.pipe_wall_radius(140 * kDeg, 150), R - 2.5, 1e-9);
  EXPECT_NEAR(scene.pipe_wall_radius(300 * kDeg, 260), R - 1.5, 1e-9);
  EXPECT_NEAR(scene.pipe_wall_radius(140 * kDeg, 260), R, 1e-9);
  EXPECT_NEAR(scene.pipe_wall_radius(0, 100), R, 1e-9);
  /* the stretch: D_max along 30 deg, D_min across, round again past its end */
  EXPECT_NEAR(scene.pipe_wall_radius(30 * kDeg, 350), R * 1.02, 1e-9);
  EXPECT_NEAR(scene.pipe_wall_radius(120 * kDeg, 350), R * 0.98, 1e-9);
  EXPECT_NEAR(scene.pipe_wall_radius(30 * kDeg, 380), R, 1e-9);
  /* the ring truth: chainage = mean s of the lit ring, the dent seen at its angle */
  const double z_ring = R / std::tan(17.4 * kDeg) - 76.3;
  /* the generator meets the dent centre (radius R - 2.5) closer to the camera than the ring */
  const double z_dent = (R - 2.5) / std::tan(17.4 * kDeg) - 76.3;
  const FrameTruth at_dent = scene.truth(0, (150 - z_dent) / 100.0);
  ASSERT_TRUE(at_dent.ring.lit);
  /* the mean s: the dented points (nearer) pull it a little below the undisturbed wall's */
  EXPECT_NEAR(at_dent.ring.position_mm, 150 + z_ring - z_dent, 0.5);
  EXPECT_LT(at_dent.ring.position_mm, 150 + z_ring - z_dent);
  EXPECT_NEAR(at_dent.ring.deepest_dent_mm, 2.5, 0.05);
  EXPECT_NEAR(at_dent.ring.deepest_dent_angle_deg, 140, 1.0);
  EXPECT_EQ(at_dent.ring.ovality, 0);
  const FrameTruth in_stretch = scene.truth(0, (350 - z_ring) / 100.0);
  EXPECT_NEAR(in_stretch.ring.position_mm, 350, 0.5);
  EXPECT_DOUBLE_EQ(in_stretch.ring.ovality, 0.04);
  EXPECT_DOUBLE_EQ(in_stretch.ring.ovality_angle_deg, 30);
  EXPECT_EQ(in_stretch.ring.deepest_dent_mm, 0);
  /* the structure carries the run */
  GstStructure *s = gst_structure_new_empty("laserscene-truth");
  scene_params_to_structure(p, s);
  const SceneParams back = scene_params_from_structure(s);
  gst_structure_free(s);
  ASSERT_EQ(back.pipe_run.dents.size(), 2u);
  EXPECT_DOUBLE_EQ(back.pipe_run.dents[0].angle_deg, 140);
  ASSERT_EQ(back.pipe_run.oval_stretches.size(), 1u);
  EXPECT_DOUBLE_EQ(back.pipe_run.oval_stretches[0].ovality, 0.04);
  /* malformed lists name the key */
  std::ofstream(path) << "%YAML:1.0\n---\noval-stretches: [ { ovality: 0.1, start_mm: 5, end_mm: 2 } ]\n";
  SceneParams q;
  try {
    q.load_scene_file(path);
    ADD_FAILURE() << "a stretch ending before its start was accepted";
  } catch (const CalibrationError &e) {
    EXPECT_NE(std::string(e.what()).find("end_mm"), std::string::npos) << e.what();
  }
  std::ofstream(path) << "%YAML:1.0\n---\ndents: [ { depth_mm: 1, wide: 3 } ]\n";
  EXPECT_THROW(q.load_scene_file(path), CalibrationError);
}

/* A tapered stretch: the ovality rises as a raised cosine over taper_mm inside each end (the
 * formula of scene.h written out), the wall is continuous at the ends, the taper travels in the
 * truth structure, and a taper longer than half the stretch is refused. */
TEST(ScenePipe, TaperedOvalStretchRisesAsARaisedCosine) {
  test::TempDir dir;
  const std::string path = dir.file("taper.yaml");
  std::ofstream(path) << "%YAML:1.0\n---\nscene: pipe\n"
                         "oval-stretches:\n"
                         "  - { ovality: 0.04, angle_deg: 30, start_mm: 300, end_mm: 360, taper_mm: 20 }\n";
  SceneParams p = SceneParams::defaults(SceneKind::Pipe);
  p.load_scene_file(path);
  const double expected[][2] = {{299.9, 0}, {300, 0}, {305, 0.02 * (1 - std::cos(M_PI / 4))},
                                {310, 0.02}, {320, 0.04}, {330, 0.04}, {350, 0.02}, {359.99, 0},
                                {360, 0}};
  for (const auto &e : expected) {
    double angle = 0;
    EXPECT_NEAR(p.pipe_ovality_at(e[0], &angle), e[1], 1e-5) << "s = " << e[0];
  }
  const Scene scene(p, 640, 480);
  EXPECT_NEAR(scene.pipe_wall_radius(30 * kDeg, 300.01), scene.pipe_wall_radius(30 * kDeg, 299.99), 1e-4);
  EXPECT_NEAR(scene.pipe_wall_radius(30 * kDeg, 320), 59 * 1.02, 1e-9);
  GstStructure *s = gst_structure_new_empty("laserscene-truth");
  scene_params_to_structure(p, s);
  const SceneParams back = scene_params_from_structure(s);
  gst_structure_free(s);
  ASSERT_EQ(back.pipe_run.oval_stretches.size(), 1u);
  EXPECT_DOUBLE_EQ(back.pipe_run.oval_stretches[0].taper_mm, 20);
  std::ofstream(path) << "%YAML:1.0\n---\noval-stretches: [ { ovality: 0.1, start_mm: 0, end_mm: 10, taper_mm: 6 } ]\n";
  SceneParams q;
  EXPECT_THROW(q.load_scene_file(path), CalibrationError);
}

TEST(ScenePipe, RenderedRingCentreWithinTwoHundredthsOfAPixel) {
  for (const SceneParams &base : {SceneParams::defaults(SceneKind::Pipe), misaligned_pipe()}) {
    const SceneParams p = noise_free(base);
    const Scene scene(p, 640, 480);
    FrameTruth truth;
    const auto luma = render(scene, 0, 0, &truth);
    const CentroidStats st = centroid_errors(luma, 640, 480, truth, p.image.stripe_sigma_px);
    EXPECT_GT(st.count, 900u);
    EXPECT_LT(std::abs(st.mean), 0.02) << "mean signed centroid error, px";
    EXPECT_LT(st.mean_abs, 0.02) << "mean |centroid error|, px (rms " << st.rms << ", worst " << st.worst << ")";
    std::printf("[ stats    ] ring: %zu crossings, centroid - curve: mean %+.4f, mean |e| %.4f, rms %.4f, worst %.4f px\n",
                st.count, st.mean, st.mean_abs, st.rms, st.worst);
  }
}

TEST(ScenePipe, SpotMarksWhereTheConeAxisMeetsTheWall) {
  SceneParams p = noise_free(SceneParams::defaults(SceneKind::Pipe));
  p.pipe.tilt_y_deg = 4; /* the axis ray reaches the wall */
  p.image.spot_level = 150;
  p.image.peak_level = 0;
  const Scene scene(p, 640, 480);
  FrameTruth truth;
  const auto luma = render(scene, 0, 0, &truth);
  ASSERT_TRUE(truth.spot_point && truth.spot_pixel);
  /* independent: the camera axis (aligned cone) meets the tilted cylinder */
  const Eigen::Vector3d axis = Eigen::AngleAxisd(4 * kDeg, Eigen::Vector3d::UnitY()) * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d apex(0, 0, -76.3);
  /* |(apex + u e_z) x axis| = 59 */
  double lo = 0, hi = 1e5;
  for (int i = 0; i < 200; ++i) {
    const double u = 0.5 * (lo + hi);
    ((apex + u * Eigen::Vector3d::UnitZ()).cross(axis).norm() < 59 ? lo : hi) = u;
  }
  EXPECT_LT((*truth.spot_point - (apex + lo * Eigen::Vector3d::UnitZ())).norm(), 1e-6);
  double mass = 0, mx = 0, my = 0;
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) {
      const double v = luma[size_t(y) * 640 + size_t(x)];
      mass += v;
      mx += v * x;
      my += v * y;
    }
  EXPECT_NEAR(mx / mass, truth.spot_pixel->x(), 0.05);
  EXPECT_NEAR(my / mass, truth.spot_pixel->y(), 0.05);
}

/* ---- conveyor -------------------------------------------------------------------------------- */

SceneParams conveyor_with(std::vector<ConveyorObject> objects, double speed = 50) {
  SceneParams p = SceneParams::defaults(SceneKind::Conveyor);
  p.conveyor.objects = std::move(objects);
  p.speed_mm_s = speed;
  return p;
}

/* Marches from a to b: true when some sample lies inside an object (below its top and above
 * the belt), i.e. the segment is blocked. Independent of the renderer's ray/solid code. */
bool marched_blocked(const Scene &scene, const Eigen::Vector3d &a, const Eigen::Vector3d &b, double t) {
  const int steps = 4000;
  for (int i = 1; i < steps; ++i) {
    const Eigen::Vector3d q = a + (b - a) * (double(i) / steps);
    if ((q - a).norm() < 0.05) continue;
    if (q.z() < scene.conveyor_height_at(q.x(), q.y(), t) - 1e-9) return true;
  }
  return false;
}

TEST(SceneConveyor, LitPointsAreOnTheSheetShadowedAndOccludedCorrectly) {
  ConveyorObject tall;
  tall.x_mm = 20;
  tall.y_mm = -60;
  tall.length_mm = 50;
  tall.width_mm = 60;
  tall.height_mm = 70;
  tall.yaw_deg = 20;
  ConveyorObject bottle = ConveyorParams::preset(ConveyorPreset::Bottle)[0];
  bottle.x_mm = 3.7; /* no laser ray exactly tangent to it */
  const SceneParams p = conveyor_with({tall, bottle}, 50);
  const Scene scene(p, 640, 480);
  const Eigen::Vector3d origin = p.conveyor.laser.origin_mm, normal = p.conveyor.laser.normal();
  const Eigen::Vector3d cam = p.conveyor.camera.camera_to_world().translation();
  size_t checked = 0, hidden = 0, on_objects = 0;
  for (double t : {0.6, 1.2, 1.8}) {
    const FrameTruth truth = scene.truth(0, t);
    ASSERT_FALSE(truth.curves.empty());
    expect_projection_matches_opencv(scene, truth);
    for (int visible = 1; visible >= 0; --visible)
      for (const StripeCurve &c : visible ? truth.curves : truth.hidden)
        for (size_t i = 0; i < c.points.size(); i += 7) {
          const StripePoint &sp = c.points[i];
          const Eigen::Vector3d w = sp.scene_point;
          /* curves end exactly where shadowing or occlusion begins: a point within 0.5 mm of an
           * end can be closer to that boundary than the march resolves */
          if ((w - c.points.front().scene_point).norm() < 0.5 || (w - c.points.back().scene_point).norm() < 0.5)
            continue;
          EXPECT_NEAR(normal.dot(w - origin), 0, 1e-9) << "on the light sheet";
          EXPECT_LT((truth.world_to_camera * w - sp.camera_point).norm(), 1e-9);
          EXPECT_NEAR(sp.height_mm, w.z(), 1e-12);
          /* on a surface: not inside any object, and at an object's top or on its side */
          const double top = scene.conveyor_height_at(w.x(), w.y(), t);
          EXPECT_GE(w.z(), -1e-9);
          EXPECT_LE(w.z(), top + 1e-6);
          if (sp.object < 0) {
            EXPECT_NEAR(w.z(), 0, 1e-9);
          } else {
            ++on_objects;
          }
          EXPECT_FALSE(marched_blocked(scene, origin, w, t)) << "laser shadowing";
          EXPECT_EQ(marched_blocked(scene, w, cam, t), !visible) << "camera occlusion at t=" << t;
          hidden += !visible;
          ++checked;
        }
  }
  EXPECT_GT(checked, 300u);
  EXPECT_GT(hidden, 5u) << "the scene has occluded lit points";
  EXPECT_GT(on_objects, 50u);
}

TEST(SceneConveyor, BlockTopHeightAndEdgesAreExact) {
  ConveyorObject box;
  box.x_mm = -30;
  box.y_mm = 0;
  box.width_mm = 40;
  box.length_mm = 60;
  box.height_mm = 25;
  const SceneParams p = conveyor_with({box}, 0);
  const Scene scene(p, 640, 480);
  const FrameTruth truth = scene.truth(0, 0);
  double xmin = 1e9, xmax = -1e9;
  for (const StripeCurve &c : truth.curves)
    for (const StripePoint &sp : c.points)
      if (sp.object == 0 && std::abs(sp.height_mm - 25) < 1e-9) {
        xmin = std::min(xmin, sp.scene_point.x());
        xmax = std::max(xmax, sp.scene_point.x());
      }
  EXPECT_NEAR(xmin, -50, 1e-6) << "the top of the block ends exactly at its edge";
  EXPECT_NEAR(xmax, -10, 1e-6);
  EXPECT_DOUBLE_EQ(scene.conveyor_height_at(-30, 0, 0), 25);
  EXPECT_DOUBLE_EQ(scene.conveyor_height_at(-30, 31, 0), 0);
  /* bud tops: bottle height + bud height above the bud centre */
  const ConveyorObject bottle = ConveyorParams::preset(ConveyorPreset::Bottle)[0];
  const Scene bs(conveyor_with({bottle}, 0), 640, 480);
  for (const Bud &b : bottle.buds)
    EXPECT_NEAR(bs.conveyor_height_at(bottle.x_mm + b.dx_mm, bottle.y_mm + b.dy_mm, 0),
                bottle.height_mm + b.height_mm, 1e-9);
}

TEST(SceneConveyor, PitchOnlyCameraMakesTheImageRowAFunctionOfHeight) {
  /* 000 eq. 1: Z = f(x_offset): with a camera pitched about x only, every point of the sheet
   * at one height has one ideal image row */
  std::vector<ConveyorObject> slabs = ConveyorParams::preset(ConveyorPreset::Slabs);
  for (ConveyorObject &s : slabs) s.y_mm = 0;
  slabs.resize(1);
  slabs[0].width_mm = 120;
  const Scene scene(conveyor_with(slabs, 0), 640, 480);
  const FrameTruth truth = scene.truth(0, 0);
  std::map<long, std::pair<double, double>> rows; /* height (um) -> min/max ideal row */
  for (const StripeCurve &c : truth.curves)
    for (const StripePoint &sp : c.points) {
      auto &r = rows.try_emplace(std::lround(sp.height_mm * 1000), 1e9, -1e9).first->second;
      r.first = std::min(r.first, sp.ideal_pixel.y());
      r.second = std::max(r.second, sp.ideal_pixel.y());
    }
  ASSERT_GE(rows.size(), 2u);
  for (const auto &[h, r] : rows)
    if (h == 0 || h == 10000) {
      EXPECT_LT(r.second - r.first, 1e-9) << "height " << h / 1000.0;
    }
}

TEST(SceneConveyor, RenderedLineCentreWithinTwoHundredthsOfAPixel) {
  ConveyorObject box;
  box.x_mm = -40;
  box.y_mm = 0;
  box.width_mm = 60;
  box.length_mm = 80;
  box.height_mm = 30;
  box.yaw_deg = 10;
  for (double roll : {0.0, 8.0}) {
    SceneParams p = noise_free(conveyor_with({box}, 0));
    /* rolled and yawed: the stripe is inclined and curved in the image */
    p.conveyor.camera.roll_deg = roll;
    p.conveyor.camera.yaw_deg = roll / 2;
    const Scene scene(p, 640, 480);
    FrameTruth truth;
    const auto luma = render(scene, 0, 0, &truth);
    const CentroidStats st = centroid_errors(luma, 640, 480, truth, p.image.stripe_sigma_px);
    EXPECT_GT(st.count, 500u);
    EXPECT_LT(std::abs(st.mean), 0.02);
    EXPECT_LT(st.mean_abs, 0.02) << "rms " << st.rms << " worst " << st.worst;
    std::printf("[ stats    ] conveyor line, camera roll %.0f deg: %zu crossings, centroid - curve: mean %+.4f, mean |e| %.4f, rms %.4f, worst %.4f px\n",
                roll, st.count, st.mean, st.mean_abs, st.rms, st.worst);
  }
}

/* ---- plane ----------------------------------------------------------------------------------- */

TEST(ScenePlane, RingsLieOnThePlaneAndTheCone) {
  SceneParams p = SceneParams::defaults(SceneKind::Plane);
  p.cone = ConeSensor::pirate_prototype();
  p.plane.poses = {PlanePose{250, 10, -5, 3, -2}, PlanePose{400, 0, 0, 0, 0}};
  const Scene scene(p, 640, 480);
  for (uint64_t frame : {0, 1, 2}) {
    const FrameTruth truth = scene.truth(frame, 0);
    EXPECT_EQ(truth.pose_index, int(frame % 2));
    const Eigen::Isometry3d b2c = p.plane.poses[frame % 2].board_to_camera();
    ASSERT_EQ(truth.curves.size(), 1u);
    EXPECT_TRUE(truth.curves[0].closed);
    for (const StripePoint &sp : truth.curves[0].points) {
      EXPECT_NEAR((b2c.inverse() * sp.camera_point).z(), 0, 1e-9) << "on the target";
      EXPECT_NEAR(p.cone.cone_residual(sp.camera_point), 0, 1e-9) << "on the cone";
    }
    expect_projection_matches_opencv(scene, truth);
  }
}

struct CornerErrors {
  double mean = 0, worst = 0;
};

CornerErrors detect_corners(const Scene &scene, uint64_t frame, int cols, int rows) {
  FrameTruth truth;
  const auto luma = render(scene, frame, 0, &truth);
  EXPECT_EQ(truth.corners.size(), size_t(cols * rows));
  cv::Mat gray(480, 640, CV_8U);
  quantize_luma(luma.data(), 640, 640, 480, SceneFormat::Gray8, gray.data, 640);
  std::vector<cv::Point2f> found;
  const bool ok = cv::findChessboardCorners(gray, cv::Size(cols, rows), found,
                                            cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
  EXPECT_TRUE(ok) << "frame " << frame;
  if (!ok) return {1e9, 1e9};
  cv::cornerSubPix(gray, found, cv::Size(9, 9), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
  CornerErrors e;
  for (const cv::Point2f &f : found) {
    double best = 1e9;
    for (const CheckerCorner &c : truth.corners)
      best = std::min(best, std::hypot(f.x - c.pixel.x(), f.y - c.pixel.y()));
    e.worst = std::max(e.worst, best);
    e.mean += best / double(found.size());
  }
  return e;
}

SceneParams checkerboard_views() {
  SceneParams p = SceneParams::defaults(SceneKind::Plane);
  p.plane.laser = PlaneLaser::None;
  p.plane.board.cols = 9;
  p.plane.board.rows = 6;
  p.plane.board.square_mm = 30;
  p.image.ambient = 160;
  p.plane.poses = {PlanePose{450, 0, 0, 0, 0}, PlanePose{480, 25, -10, 15, 10},
                   PlanePose{430, -15, 30, -20, 5}};
  return p;
}

TEST(ScenePlane, CheckerboardCornersFoundByOpenCVWithinFiveHundredthsOfAPixel) {
  /* noise-free 8-bit frames with the default lens blur: what is left is cv::cornerSubPix's own
   * error (on perfectly sharp edges it reaches 0.08-0.1 px, also on an independently rendered
   * axis-aligned board; see docs/elements/laserscenesrc.md) */
  SceneParams p = checkerboard_views();
  p.image.noise_sigma = 0;
  const Scene scene(p, 640, 480);
  for (uint64_t frame = 0; frame < 3; ++frame) {
    const CornerErrors e = detect_corners(scene, frame, 9, 6);
    EXPECT_LT(e.worst, 0.05) << "px, frame " << frame << ", mean " << e.mean;
    EXPECT_LT(e.mean, 0.035) << "px, frame " << frame;
    std::printf("[ stats    ] checkerboard view %d (noise-free): corner error mean %.4f, worst %.4f px\n",
                int(frame), e.mean, e.worst);
  }
  /* with the default sensor noise (1 DN) as a calibration sequence sees it */
  const Scene noisy(checkerboard_views(), 640, 480);
  for (uint64_t frame = 0; frame < 3; ++frame) {
    const CornerErrors e = detect_corners(noisy, frame, 9, 6);
    EXPECT_LT(e.mean, 0.04) << "px, frame " << frame;
    std::printf("[ stats    ] checkerboard view %d (1 DN noise): corner error mean %.4f, worst %.4f px\n",
                int(frame), e.mean, e.worst);
  }
}

/* The target's anti-aliasing is the exact area coverage of each pixel. Fronto-parallel with an
 * ideal camera a pixel is an axis-aligned rectangle on the board, so the coverage is a sum of
 * interval overlaps (exact); tilted, an independent 64 x 64 supersampling through the pinhole
 * back-projection (its own error is up to (white - black) / 128 of the level). */
TEST(ScenePlane, CheckerboardPixelsAreExactAreaCoverage) {
  SceneParams p = SceneParams::defaults(SceneKind::Plane);
  p.plane.laser = PlaneLaser::None;
  p.plane.board = Checkerboard{9, 6, 20, 15, 0.85, 0.12};
  p.image.ambient = 100;
  p.image.noise_sigma = 0;
  p.image.blur_px = 0;
  const double f = 375.5, cx = 319.5, cy = 239.5;
  p.camera = CameraModel::ideal(640, 480, f, cx, cy);
  p.plane.poses = {PlanePose{330, 0, 0, 0, 0}, PlanePose{360, 25, -10, 15, 10}};
  const Scene scene(p, 640, 480);
  const Checkerboard &b = p.plane.board;
  /* albedo cells: x breaks at the target edges and every square edge */
  std::vector<double> xs{-b.width_mm() / 2, b.width_mm() / 2}, ys{-b.height_mm() / 2, b.height_mm() / 2};
  for (int k = 0; k <= b.cols + 1; ++k) xs.push_back(k * b.square_mm - (b.cols + 1) * b.square_mm / 2);
  for (int k = 0; k <= b.rows + 1; ++k) ys.push_back(k * b.square_mm - (b.rows + 1) * b.square_mm / 2);
  std::sort(xs.begin(), xs.end());
  std::sort(ys.begin(), ys.end());
  auto albedo = [&](double x, double y) {
    if (std::abs(x) > b.width_mm() / 2 || std::abs(y) > b.height_mm() / 2) return p.plane.background_albedo;
    const double sx = x + (b.cols + 1) * b.square_mm / 2, sy = y + (b.rows + 1) * b.square_mm / 2;
    if (sx < 0 || sy < 0 || sx >= (b.cols + 1) * b.square_mm || sy >= (b.rows + 1) * b.square_mm) return b.white_albedo;
    return ((long(std::floor(sx / b.square_mm)) + long(std::floor(sy / b.square_mm))) & 1) ? b.white_albedo
                                                                                             : b.black_albedo;
  };
  {
    const auto luma = render(scene, 0, 0, nullptr);
    const double mm_per_px = 330.0 / f;
    double worst = 0;
    int edge_pixels = 0;
    for (int r = 60; r < 420; ++r)
      for (int c = 100; c < 540; ++c) {
        const double x0 = (c - 0.5 - cx) * mm_per_px, x1 = x0 + mm_per_px;
        const double y0 = (r - 0.5 - cy) * mm_per_px, y1 = y0 + mm_per_px;
        std::vector<double> bx{x0, x1}, by{y0, y1};
        for (double x : xs) if (x > x0 && x < x1) bx.push_back(x);
        for (double y : ys) if (y > y0 && y < y1) by.push_back(y);
        if (bx.size() == 2 && by.size() == 2) continue; /* no edge through this pixel */
        std::sort(bx.begin(), bx.end());
        std::sort(by.begin(), by.end());
        double sum = 0;
        for (size_t i = 0; i + 1 < bx.size(); ++i)
          for (size_t j = 0; j + 1 < by.size(); ++j)
            sum += (bx[i + 1] - bx[i]) * (by[j + 1] - by[j]) * albedo(0.5 * (bx[i] + bx[i + 1]), 0.5 * (by[j] + by[j + 1]));
        const double expected = 100 * sum / (mm_per_px * mm_per_px);
        worst = std::max(worst, std::abs(luma[size_t(r) * 640 + size_t(c)] - expected));
        ++edge_pixels;
      }
    EXPECT_GT(edge_pixels, 3000);
    EXPECT_LT(worst, 1e-3) << "DN of 100: exact coverage (float rounding only)";
  }
  {
    const auto luma = render(scene, 1, 0, nullptr);
    const Eigen::Isometry3d b2c = p.plane.poses[1].board_to_camera(), c2b = b2c.inverse();
    const Eigen::Vector3d n = b2c.linear().col(2);
    const double nc = n.dot(b2c.translation());
    int edge_pixels = 0;
    double worst = 0, sum_error = 0;
    for (int r = 100; r < 380; r += 5)
      for (int c = 150; c < 490; c += 5) {
        constexpr int kSub = 64;
        double sum = 0, lo = 1, hi = 0;
        for (int i = 0; i < kSub; ++i)
          for (int j = 0; j < kSub; ++j) {
            const Eigen::Vector3d ray((c - 0.5 + (j + 0.5) / kSub - cx) / f, (r - 0.5 + (i + 0.5) / kSub - cy) / f, 1.0);
            const Eigen::Vector3d q = c2b * (ray * (nc / n.dot(ray)));
            const double a = albedo(q.x(), q.y());
            sum += a;
            lo = std::min(lo, a);
            hi = std::max(hi, a);
          }
        if (hi == lo) continue;
        ++edge_pixels;
        const double e = std::abs(luma[size_t(r) * 640 + size_t(c)] - 100 * sum / (kSub * kSub));
        worst = std::max(worst, e);
        sum_error += e;
      }
    EXPECT_GT(edge_pixels, 100);
    EXPECT_LT(worst, 100 * (0.85 - 0.12) / 128 + 0.01) << "DN: within the reference's own resolution";
    EXPECT_LT(sum_error / edge_pixels, 0.15) << "DN mean";
  }
}

TEST(ScenePlane, LineLaserOnTheBoardLiesInTheSheet) {
  SceneParams p = SceneParams::defaults(SceneKind::Plane);
  p.plane.laser = PlaneLaser::Line;
  p.plane.board.cols = 9;
  p.plane.board.rows = 6;
  p.plane.poses = {PlanePose{380, -40, 0, 0, 0}};
  p.camera = conveyor_camera();
  const Scene scene(p, 640, 480);
  const FrameTruth truth = scene.truth(0, 0);
  ASSERT_FALSE(truth.curves.empty());
  const Eigen::Isometry3d c2w = truth.world_to_camera.inverse();
  const Eigen::Vector3d n = p.conveyor.laser.normal(), o = p.conveyor.laser.origin_mm;
  for (const StripeCurve &c : truth.curves)
    for (const StripePoint &sp : c.points) {
      EXPECT_NEAR(n.dot(c2w * sp.camera_point - o), 0, 1e-9);
      EXPECT_LE(std::abs(sp.scene_point.x()), p.plane.board.width_mm() / 2 + 1e-9);
    }
  expect_projection_matches_opencv(scene, truth);
}

/* ---- image model ----------------------------------------------------------------------------- */

TEST(SceneImage, SameSeedSameFramesOtherSeedOtherNoise) {
  SceneParams p = SceneParams::defaults(SceneKind::Pipe);
  p.image.noise_sigma = 2;
  p.image.speckle = 0.2;
  p.image.seed = 7;
  const Scene a(p, 320, 240), b(p, 320, 240);
  const auto fa = render(a, 5, 0.1, nullptr);
  render(b, 4, 0.1, nullptr); /* what was rendered before does not matter */
  const auto fb = render(b, 5, 0.1, nullptr);
  EXPECT_EQ(std::memcmp(fa.data(), fb.data(), fa.size() * sizeof(float)), 0);
  p.image.seed = 8;
  const Scene c(p, 320, 240);
  const auto fc = render(c, 5, 0.1, nullptr);
  EXPECT_NE(std::memcmp(fa.data(), fc.data(), fa.size() * sizeof(float)), 0);
  const auto fa6 = render(a, 6, 0.1, nullptr);
  EXPECT_NE(std::memcmp(fa.data(), fa6.data(), fa.size() * sizeof(float)), 0) << "fresh noise per frame";
}

TEST(SceneImage, NoiseHasTheRequestedSigmaAndAmbientItsGradient) {
  SceneParams p = SceneParams::defaults(SceneKind::Pipe);
  p.image.peak_level = 0;
  p.image.speckle = 0;
  p.image.noise_sigma = 3;
  p.image.ambient = 50;
  p.image.ambient_gradient_x = 20;
  p.pipe.albedo = 1;
  const Scene scene(p, 640, 480);
  const auto luma = render(scene, 0, 0, nullptr);
  double sum = 0, sum2 = 0, left = 0, right = 0;
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) {
      const double expected = 50 + 20 * (x / 639.0 - 0.5);
      const double e = luma[size_t(y) * 640 + size_t(x)] - expected;
      sum += e;
      sum2 += e * e;
      if (x == 0) left += luma[size_t(y) * 640];
      if (x == 639) right += luma[size_t(y) * 640 + 639];
    }
  const double n = 640.0 * 480.0;
  EXPECT_NEAR(sum / n, 0, 0.03);
  EXPECT_NEAR(std::sqrt(sum2 / n), 3, 0.03);
  EXPECT_NEAR(left / 480, 40, 0.5);
  EXPECT_NEAR(right / 480, 60, 0.5);
}

TEST(SceneImage, SaturationClipsAFlatTopAndQuantizationScalesAgree) {
  SceneParams p = noise_free(SceneParams::defaults(SceneKind::Pipe));
  p.image.peak_level = 600;
  const Scene scene(p, 640, 480);
  const auto luma = render(scene, 0, 0, nullptr);
  size_t at_full_scale = 0;
  for (float v : luma) {
    EXPECT_LE(v, 255.0f);
    at_full_scale += v == 255.0f;
  }
  EXPECT_GT(at_full_scale, 2000u) << "a flat-topped stripe";
  std::vector<uint8_t> g8(640 * 480), yuy2(640 * 480 * 2);
  std::vector<uint16_t> g16(640 * 480);
  quantize_luma(luma.data(), 640, 640, 480, SceneFormat::Gray8, g8.data(), 640);
  quantize_luma(luma.data(), 640, 640, 480, SceneFormat::Gray16,
                reinterpret_cast<uint8_t *>(g16.data()), 1280);
  quantize_luma(luma.data(), 640, 640, 480, SceneFormat::Yuy2, yuy2.data(), 1280);
  for (size_t i = 0; i < g8.size(); ++i) {
    ASSERT_EQ(yuy2[2 * i], g8[i]);
    ASSERT_EQ(yuy2[2 * i + 1], 128);
    ASSERT_LE(std::abs(int(g16[i]) - 257 * int(g8[i])), 129) << "GRAY16 = 257 x the same luma";
    ASSERT_EQ(g8[i], uint8_t(std::lround(std::min(255.0f, luma[i]))));
  }
}

/* ---- files and structures -------------------------------------------------------------------- */

TEST(SceneFile, ObjectsPosesAndPipeAreRead) {
  test::TempDir dir;
  const std::string path = dir.file("scene.yaml");
  std::ofstream(path) << "%YAML:1.0\n---\n"
                         "scene: conveyor\nspeed: 25.5\n"
                         "objects:\n"
                         "  - { type: box, x_mm: -20, y_mm: -40, length_mm: 30, width_mm: 20, height_mm: 12.5, yaw_deg: 15 }\n"
                         "  - { type: bottle, x_mm: 40, y_mm: -100, radius_mm: 30, height_mm: 90,\n"
                         "      buds: [ { dx_mm: 5, dy_mm: -3, radius_mm: 8, height_mm: 12 } ] }\n"
                         "  - { type: slab, y_mm: -200, height_mm: 15 }\n"
                         "camera-pose: \"10,-250,300,5,50,2\"\n"
                         "laser-height: 500\nlaser-tilt: 5\n"
                         "pipe-radius: 40\npipe-tilt-x: 2\n"
                         "dent-depth: 1.5\ndent-angle: 45\n"
                         "plane-poses: [ { plane-distance: 200, plane-tilt-x: 10 }, { plane-distance: 300 } ]\n"
                         "checkerboard-cols: 7\ncheckerboard-rows: 5\ncheckerboard-square: 25\n";
  SceneParams p = SceneParams::defaults(SceneKind::Pipe);
  p.load_scene_file(path);
  EXPECT_EQ(p.kind, SceneKind::Conveyor);
  EXPECT_DOUBLE_EQ(p.speed_mm_s, 25.5);
  ASSERT_EQ(p.conveyor.objects.size(), 3u);
  EXPECT_DOUBLE_EQ(p.conveyor.objects[0].height_mm, 12.5);
  EXPECT_DOUBLE_EQ(p.conveyor.objects[0].yaw_deg, 15);
  EXPECT_EQ(p.conveyor.objects[1].type, ObjectType::Bottle);
  ASSERT_EQ(p.conveyor.objects[1].buds.size(), 1u);
  EXPECT_DOUBLE_EQ(p.conveyor.objects[1].buds[0].height_mm, 12);
  EXPECT_EQ(p.conveyor.objects[2].type, ObjectType::Slab);
  EXPECT_DOUBLE_EQ(p.conveyor.objects[2].width_mm, 300) << "slab default width spans the belt";
  EXPECT_DOUBLE_EQ(p.conveyor.camera.pitch_deg, 50);
  EXPECT_DOUBLE_EQ(p.conveyor.laser.origin_mm.z(), 500);
  EXPECT_DOUBLE_EQ(p.pipe.radius_mm, 40);
  EXPECT_DOUBLE_EQ(p.pipe.dent.depth_mm, 1.5);
  ASSERT_EQ(p.plane.poses.size(), 2u);
  EXPECT_DOUBLE_EQ(p.plane.poses[0].tilt_x_deg, 10);
  EXPECT_EQ(p.plane.board.cols, 7);
}

void expect_scene_file_error(const std::string &content, const std::string &key) {
  test::TempDir dir;
  const std::string path = dir.file("bad.yaml");
  std::ofstream(path) << "%YAML:1.0\n---\n" << content;
  SceneParams p;
  try {
    p.load_scene_file(path);
    ADD_FAILURE() << "no error for: " << content;
  } catch (const CalibrationError &e) {
    EXPECT_EQ(e.key(), key) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
  }
}

TEST(SceneFile, ErrorsNameTheFileAndTheKey) {
  expect_scene_file_error("objects:\n  - { type: box, heigth_mm: 3 }\n", "objects[0].heigth_mm");
  expect_scene_file_error("objects:\n  - { type: box }\n  - { type: box, height_mm: -3 }\n",
                          "objects[1].height_mm");
  expect_scene_file_error("objects:\n  - { type: cone }\n", "objects[0].type");
  expect_scene_file_error("scene: tube\n", "scene");
  expect_scene_file_error("pipe-radius: abc\n", "pipe-radius");
  expect_scene_file_error("speed_mm_per_s: 3\n", "speed_mm_per_s");
  expect_scene_file_error("plane-poses: [ { plane-distance: 200, pipe-radius: 10 } ]\n",
                          "plane-poses[0].pipe-radius");
  expect_scene_file_error("checkerboard-cols: 2.5\n", "checkerboard-cols");
  expect_scene_file_error("camera-pose: \"1,2,3\"\n", "camera-pose");
  expect_scene_file_error("objects:\n  - { type: bottle, radius_mm: 20, buds: [ { radius_mm: 30 } ] }\n",
                          "objects[0].buds[0].radius_mm");
  SceneParams p;
  try {
    p.load_scene_file("/nonexistent/scene.yaml");
    ADD_FAILURE();
  } catch (const CalibrationError &e) {
    EXPECT_EQ(e.kind(), CalibrationError::Kind::FileNotFound);
    EXPECT_NE(std::string(e.what()).find("/nonexistent/scene.yaml"), std::string::npos);
  }
}

TEST(SceneStructure, RoundTripGivesTheSameTruth) {
  for (SceneKind kind : {SceneKind::Pipe, SceneKind::Conveyor, SceneKind::Plane}) {
    SceneParams p = kind == SceneKind::Pipe ? misaligned_pipe() : SceneParams::defaults(kind);
    p.image.seed = 1234567;
    p.occlusion = ConeOcclusion{33.3, 7.7};
    if (kind == SceneKind::Plane) {
      p.plane.poses = {PlanePose{280.5, 3, 4, 5, 6}, PlanePose{310, -2, 1, 0, 0}};
      p.plane.board.cols = 8;
      p.plane.board.rows = 5;
    }
    p.camera = p.camera.scaled_to(800, 600);
    GstStructure *s = gst_structure_new_empty("laserscene-truth");
    scene_params_to_structure(p, s);
    /* through the text form too, as a test that reads a log would */
    gchar *text = gst_structure_to_string(s);
    GstStructure *parsed = gst_structure_from_string(text, nullptr);
    ASSERT_TRUE(parsed) << text;
    const SceneParams q = scene_params_from_structure(parsed);
    g_free(text);
    gst_structure_free(parsed);
    gst_structure_free(s);
    EXPECT_EQ(q.kind, p.kind);
    EXPECT_EQ(q.image.seed, p.image.seed);
    EXPECT_EQ(q.conveyor.objects.size(), p.conveyor.objects.size());
    const Scene a(p, 800, 600), b(q, 800, 600);
    const FrameTruth ta = a.truth(1, 0.5), tb = b.truth(1, 0.5);
    ASSERT_EQ(ta.curves.size(), tb.curves.size()) << to_string(kind);
    ASSERT_GT(ta.point_count(), 100u) << to_string(kind);
    for (size_t i = 0; i < ta.curves.size(); ++i) {
      ASSERT_EQ(ta.curves[i].points.size(), tb.curves[i].points.size());
      for (size_t j = 0; j < ta.curves[i].points.size(); ++j)
        ASSERT_EQ(ta.curves[i].points[j].pixel, tb.curves[i].points[j].pixel) << to_string(kind);
    }
  }
}

TEST(SceneDefaults, CalibrationFilesEqualTheBuiltInDefaults) {
  const std::string root = test::source_root() + "/pipelines/calib/";
  const CameraModel cam = load_camera_model(root + "pirate-camera-640x480.yaml");
  const CameraModel def = pirate_camera();
  EXPECT_EQ(cam.width, def.width);
  EXPECT_EQ(cam.height, def.height);
  EXPECT_EQ(cam.fx, def.fx);
  EXPECT_EQ(cam.fy, def.fy);
  EXPECT_EQ(cam.cx, def.cx);
  EXPECT_EQ(cam.cy, def.cy);
  EXPECT_EQ(cam.dist, def.dist);
  const CameraModel conv = load_camera_model(root + "conveyor-camera-640x480.yaml");
  EXPECT_EQ(conv.fx, conveyor_camera().fx);
  EXPECT_EQ(conv.dist, conveyor_camera().dist);
  const ConeSensor s = load_cone_sensor(root + "pirate-sensor.yaml");
  const ConeSensor d = SceneParams::defaults(SceneKind::Pipe).cone;
  EXPECT_EQ(s.half_angle_deg, d.half_angle_deg);
  EXPECT_EQ(s.tz_mm, d.tz_mm);
  EXPECT_EQ(s.tx_mm, d.tx_mm);
  EXPECT_EQ(s.ty_mm, d.ty_mm);
  EXPECT_EQ(s.phi_deg, d.phi_deg);
  EXPECT_EQ(s.omega_deg, d.omega_deg);
  EXPECT_DOUBLE_EQ(def.fx, 375.5) << "002 Table I";
}

TEST(SceneDefaults, InconsistentScenesAreRefused) {
  SceneParams p = SceneParams::defaults(SceneKind::Pipe);
  p.pipe.radius_mm = 10; /* the apex (0.0, 0, -76.3) is on the axis: still inside */
  EXPECT_NO_THROW(Scene(p, 64, 48));
  p.pipe.offset_x_mm = 12;
  EXPECT_THROW(Scene(p, 64, 48), std::invalid_argument) << "camera outside the pipe";
  p = SceneParams::defaults(SceneKind::Pipe);
  p.pipe.dent.depth_mm = 70;
  EXPECT_THROW(Scene(p, 64, 48), std::invalid_argument);
}

}  // namespace
