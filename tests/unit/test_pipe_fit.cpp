// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* The pipe fit (pipe_fit.h) on analytic rings: cone generators (002 eq. 4) intersected with a
 * known wall (offset, tilted, oval, dented; written here independently of the library, by
 * bracketing and bisection), seen by an ideal camera whose image radius gets Gaussian noise
 * before the point is triangulated back onto the cone, as the real chain does.
 * Targets (issue 7): diameter within 0.1 mm, RMS point-to-wall <= 0.2 mm, a 2 mm dent at the
 * right angle and depth (+-0.3 mm), partial rings of small pipes, outlier/gap sectors,
 * 002's regression (r-bar, sigma_est), ovality. */
#include <laser3d/core/numeric.h>
#include <laser3d/geometry/cone_model.h>
#include <laser3d/geometry/pipe_fit.h>
#include <laser3d/geometry/pipe_fit_stages.h>
#include <laser3d/gst/meta.h>
#include <laser3d/gst/pipe_fit_structure.h>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <optional>
#include <random>

#include "test_util.h"

using namespace laser3d;

namespace {


struct Wall {
  double radius = 59;
  double offset_x = 0, offset_y = 0; /* axis through (offset_x, offset_y, 0) */
  double tilt_x = 0, tilt_y = 0;     /* axis = R_y(tilt_y) R_x(tilt_x) e_z, deg */
  double ovality = 0, ovality_angle = 0;
  double dent_depth = 0, dent_angle = 0, dent_width = 20; /* raised cosine over the arc, mm */

  Eigen::Matrix3d frame() const {
    return (Eigen::AngleAxisd(tilt_y * kDeg, Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(tilt_x * kDeg, Eigen::Vector3d::UnitX()))
        .toRotationMatrix();
  }
  double wall_radius(double phi) const {
    const double a = radius * (1 + ovality / 2), b = radius * (1 - ovality / 2);
    const double psi = phi - ovality_angle * kDeg;
    double r = a * b / std::hypot(b * std::cos(psi), a * std::sin(psi));
    double d = std::remainder(phi - dent_angle * kDeg, 2 * M_PI);
    const double arc = radius * std::abs(d);
    if (dent_depth > 0 && arc < dent_width / 2) r -= dent_depth * 0.5 * (1 + std::cos(2 * M_PI * arc / dent_width));
    return r;
  }
  /* distance from the axis minus the wall radius there; and the pipe angle */
  double inside(const Eigen::Vector3d &x, double *phi) const {
    const Eigen::Matrix3d f = frame();
    const Eigen::Vector3d q = x - Eigen::Vector3d(offset_x, offset_y, 0);
    const double px = f.col(0).dot(q), py = f.col(1).dot(q);
    *phi = std::atan2(py, px);
    return std::hypot(px, py) - wall_radius(*phi);
  }
};

struct Camera {
  double f = 375.5, cx = 319.5, cy = 239.5;
  int width = 640, height = 480;
};

struct Ring {
  std::vector<RingPoint> points;
  std::vector<double> sample_angle;
  std::vector<double> true_deviation; /* wall radius - nominal, per sample */
  std::vector<double> wall_phi;
  int samples = 0;
};

/* Ring of `samples` cone angles theta_j = j * 360 / samples. Noise is added to the image radius
 * (px) around the principal point and the point triangulated back onto the cone. Points that
 * image outside the frame are dropped (partial rings). */
Ring make_ring(const ConeSensor &sensor, const Wall &wall, const Camera &cam, double noise_px,
               uint32_t seed, int samples = 720) {
  Ring ring;
  ring.samples = samples;
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, noise_px);
  const Eigen::Vector3d apex = sensor.apex();
  for (int j = 0; j < samples; ++j) {
    const double theta = j * 2 * M_PI / samples;
    const Eigen::Vector3d g = sensor.generator(theta);
    /* bracket the wall crossing along the generator, then bisect */
    double lo = 0, hi = 0, phi = 0;
    for (double u = 5; u < 2000; u += 5) {
      if (wall.inside(apex + u * g, &phi) > 0) {
        hi = u;
        lo = u - 5;
        break;
      }
    }
    EXPECT_GT(hi, 0) << "generator never meets the wall";
    if (!(hi > 0)) continue;
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (lo + hi);
      (wall.inside(apex + mid * g, &phi) > 0 ? hi : lo) = mid;
    }
    const Eigen::Vector3d x = apex + 0.5 * (lo + hi) * g;
    wall.inside(x, &phi);
    const double u = cam.f * x.x() / x.z() + cam.cx, v = cam.f * x.y() / x.z() + cam.cy;
    const double polar = std::atan2(v - cam.cy, u - cam.cx);
    ring.sample_angle.push_back(polar / kDeg);
    ring.true_deviation.push_back(wall.wall_radius(phi) - wall.radius);
    ring.wall_phi.push_back(phi);
    if (x.z() <= 0 || u < -0.5 || u > cam.width - 0.5 || v < -0.5 || v > cam.height - 0.5) continue;
    const double r = std::hypot(u - cam.cx, v - cam.cy) + gauss(rng);
    const Eigen::Vector3d ray(r * std::cos(polar) / cam.f, r * std::sin(polar) / cam.f, 1.0);
    const auto p = sensor.intersect_camera_ray(ray);
    if (!p) continue;
    RingPoint rp;
    rp.position = *p;
    rp.polar_angle_deg = polar / kDeg;
    rp.image_radius_px = r;
    rp.index = j;
    ring.points.push_back(rp);
  }
  return ring;
}

PipeFit fit(const Ring &ring, const PipeFitOptions &options = {}) {
  return fit_pipe(ring.points, ring.samples, ring.sample_angle, true, options);
}

TEST(PipeFit, CentredRoundPipeNoiseFreeIsExact) {
  const Wall wall;
  const Ring ring = make_ring(ConeSensor::pirate_aligned(), wall, Camera{}, 0.0, 1);
  ASSERT_EQ(ring.points.size(), 720u);
  const PipeFit f = fit(ring);
  ASSERT_TRUE(f.valid) << f.reason;
  EXPECT_NEAR(f.diameter_mm(), 118.0, 1e-6);
  EXPECT_NEAR(f.axis_x_mm, 0, 1e-5);
  EXPECT_NEAR(f.axis_y_mm, 0, 1e-5);
  EXPECT_NEAR(f.tilt_deg, 0, 1e-3) << "the prior keeps the degenerate tilt at zero";
  EXPECT_LT(f.rms_mm, 1e-6);
  EXPECT_EQ(f.inliers, 720);
  EXPECT_NEAR(f.ovality, 0, 1e-7);
  /* eq. 9-10: the ring of a 59 mm pipe lies at Z = R / tan(alpha) - t_z */
  EXPECT_NEAR(f.ring_depth_mm, 59 / std::tan(17.4 * kDeg) - 76.3, 1e-6);
  ASSERT_TRUE(f.fourier_mm.valid);
  EXPECT_NEAR(f.fourier_mm.mean, 59.0, 1e-6);
  EXPECT_NEAR(f.fourier_mm.sigma_est, 0, 1e-6);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(f.fourier_mm.cos[size_t(k)], 0, 1e-6);
}

TEST(PipeFit, OffsetTiltedSensorMeetsTheDiameterTarget) {
  /* sensor 3 mm / -2 mm off the axis and tilted by (2, -1.5) deg in a 118 mm pipe; 0.05 px noise
   * (a good sub-pixel detector) */
  Wall wall;
  wall.offset_x = 3;
  wall.offset_y = -2;
  wall.tilt_x = 2;
  wall.tilt_y = -1.5;
  double worst = 0, square = 0, reported = 0;
  const int seeds = 16;
  for (uint32_t seed = 1; seed <= seeds; ++seed) {
    const Ring ring = make_ring(ConeSensor::pirate_aligned(), wall, Camera{}, 0.05, seed);
    const PipeFit f = fit(ring);
    ASSERT_TRUE(f.valid) << f.reason;
    worst = std::max(worst, std::abs(f.diameter_mm() - 118.0));
    square += std::pow(f.diameter_mm() - 118.0, 2);
    reported += 2 * f.radius_error_mm / seeds;
    EXPECT_NEAR(f.diameter_mm(), 118.0, 0.1);
    EXPECT_LE(f.rms_mm, 0.2);
    EXPECT_NEAR(f.axis_x_mm, 3, 0.5);
    EXPECT_NEAR(f.axis_y_mm, -2, 0.5);
    EXPECT_NEAR(f.tilt_x_deg, 2, 1.0) << "weakly observable from one ring";
    EXPECT_NEAR(f.tilt_y_deg, -1.5, 1.0);
  }
  /* the reported 1-sigma diameter uncertainty is of the right size: within 0.5-2x the scatter
   * of the diameters over the seeds (one-sided |err| < 5 sigma would pass an inflated sigma) */
  const double scatter = std::sqrt(square / seeds);
  std::printf("diameter: reported sigma %.4f mm, scatter over %d seeds %.4f mm\n", reported, seeds, scatter);
  EXPECT_GE(reported, 0.5 * scatter);
  EXPECT_LE(reported, 2.0 * scatter);
  RecordProperty("worst_diameter_error_mm", std::to_string(worst));
}

TEST(PipeFit, IgnoringTheTiltWouldBiasTheDiameter) {
  /* the reason the tilt is fitted: holding it at zero (tilt-sigma 0) biases 2R by ~tau*dZ */
  Wall wall;
  wall.offset_x = 3;
  wall.tilt_y = 3;
  const Ring ring = make_ring(ConeSensor::pirate_aligned(), wall, Camera{}, 0.0, 1);
  PipeFitOptions fixed;
  fixed.tilt_sigma_deg = 0;
  const PipeFit held = fit(ring, fixed), free = fit(ring);
  ASSERT_TRUE(held.valid && free.valid);
  EXPECT_GT(std::abs(held.diameter_mm() - 118.0), 0.2);
  EXPECT_NEAR(free.diameter_mm(), 118.0, 1e-3);
  EXPECT_NEAR(free.tilt_y_deg, 3.0, 0.01);
}

TEST(PipeFit, DiametersFrom57To119mmIncludingPartialRings) {
  /* The Table I camera sees full rings from 93.6 mm (eq. 16) and arcs down to ~68 mm; the
   * 57 mm pipe needs the wider lens 002 recommends (here f = 150 px). */
  for (double diameter : {57.0, 70.0, 76.0, 94.0, 100.0, 119.0}) {
    Wall wall;
    wall.radius = diameter / 2;
    wall.offset_x = 1.5;
    wall.offset_y = 1.0;
    wall.tilt_x = -1;
    wall.tilt_y = 1.5;
    Camera cam;
    if (diameter < 60) cam.f = 150;
    const Ring ring = make_ring(ConeSensor::pirate_aligned(), wall, cam, 0.05, 7);
    const PipeFit f = fit(ring);
    ASSERT_TRUE(f.valid) << diameter << ": " << f.reason;
    EXPECT_NEAR(f.diameter_mm(), diameter, 0.1) << diameter << " mm pipe, " << ring.points.size()
                                                 << " of 720 samples visible";
    EXPECT_LE(f.rms_mm, 0.2);
    if (diameter < 90 && diameter > 60) {
      EXPECT_LT(ring.points.size(), 600u) << "a partial ring";
      EXPECT_FALSE(f.gap_sectors.empty());
      EXPECT_FALSE(f.ovality_valid) << "an arc's 2nd harmonic is extrapolated";
      EXPECT_EQ(f.shape, PipeShape::Round) << "no oval model from an arc";
    }
  }
}

TEST(PipeFit, TwoMillimetreDentFoundAtItsAngleAndDepth) {
  for (double angle : {60.0, 200.0, 300.0}) {
    Wall wall;
    wall.offset_x = 2;
    wall.tilt_x = 1;
    wall.dent_depth = 2;
    wall.dent_angle = angle;
    wall.dent_width = 20;
    const Ring ring = make_ring(ConeSensor::pirate_aligned(), wall, Camera{}, 0.05, 11);
    const PipeFit f = fit(ring);
    ASSERT_TRUE(f.valid) << f.reason;
    EXPECT_NEAR(f.diameter_mm(), 118.0, 0.1) << "the dent does not bias the wall";
    EXPECT_NEAR(f.deepest_deviation_mm, -2.0, 0.3);
    EXPECT_NEAR(std::remainder(f.deepest_angle_deg - angle, 360.0), 0.0, 2.0);
    /* the dent's core is rejected: one outlier sector containing the dent angle */
    bool found = false;
    for (const AngularSector &s : f.outlier_sectors) {
      const double width = std::fmod(s.end_deg - s.start_deg + 360.0, 360.0);
      const double into = std::fmod(angle - s.start_deg + 360.0 + 1.0, 360.0);
      if (into <= width + 2.0) found = true;
    }
    EXPECT_TRUE(found) << "outlier sector at " << angle;
    /* every point's deviation follows the true wall (dent profile) */
    double worst = 0;
    for (const RingPoint &p : ring.points) {
      const double truth = ring.true_deviation[size_t(p.index)];
      worst = std::max(worst, std::abs(f.deviation_mm[size_t(p.index)] - truth));
    }
    EXPECT_LT(worst, 0.25);
  }
}

TEST(PipeFit, OccludedSectorWithStrayDetectionsAndGaps) {
  /* 002 Fig. 7: the wiring blocks the laser; here samples 330..349 (165-175 deg) carry stray
   * detections 3-8 mm inside the wall and samples 500..539 have no point at all. */
  Wall wall;
  wall.offset_y = 1.5;
  Ring ring = make_ring(ConeSensor::pirate_aligned(), wall, Camera{}, 0.05, 3);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> inward(3, 8);
  std::vector<RingPoint> kept;
  for (RingPoint p : ring.points) {
    if (p.index >= 500 && p.index < 540) continue;
    if (p.index >= 330 && p.index < 350) p.position *= (59 - inward(rng)) / 59;
    kept.push_back(p);
  }
  ring.points = kept;
  const PipeFit f = fit(ring);
  ASSERT_TRUE(f.valid) << f.reason;
  EXPECT_NEAR(f.diameter_mm(), 118.0, 0.1);
  ASSERT_EQ(f.outlier_sectors.size(), 1u);
  EXPECT_NEAR(f.outlier_sectors[0].start_deg, ring.sample_angle[330], 1e-9);
  EXPECT_NEAR(f.outlier_sectors[0].end_deg, ring.sample_angle[349], 1e-9);
  EXPECT_EQ(f.outlier_sectors[0].samples, 20);
  ASSERT_EQ(f.gap_sectors.size(), 1u);
  /* sectors are reported in [0, 360) */
  EXPECT_NEAR(f.gap_sectors[0].start_deg, ring.sample_angle[500] + 360, 1e-9);
  EXPECT_NEAR(f.gap_sectors[0].end_deg, ring.sample_angle[539] + 360, 1e-9);
  EXPECT_EQ(f.gap_sectors[0].samples, 40);
  for (int j = 330; j < 350; ++j) EXPECT_TRUE(f.outlier[size_t(j)]);
  EXPECT_EQ(f.inliers, int(kept.size()) - 20);
  /* the regression excludes the outliers, as the document marks them */
  ASSERT_TRUE(f.fourier_mm.valid);
  EXPECT_LT(f.fourier_mm.sigma_est, 0.1);
}

TEST(PipeFit, OvalityOfAnOvalPipeWithAKnownTilt) {
  /* 2 % ovality ((Dmax - Dmin) / D = 0.02) at 30 deg, sensor off-centre; the oval model with the
   * tilt known (held at the prior: 0 here, then 2 deg with a tilted sensor) */
  for (double tilt : {0.0, 2.0}) {
    Wall wall;
    wall.ovality = 0.02;
    wall.ovality_angle = 30;
    wall.offset_x = 1;
    wall.tilt_x = tilt;
    const Ring ring = make_ring(ConeSensor::pirate_aligned(), wall, Camera{}, 0.05, 9);
    PipeFitOptions oval;
    oval.shape = PipeShape::Oval;
    oval.tilt_x_deg = tilt;
    oval.tilt_sigma_deg = 0;
    const PipeFit f = fit(ring, oval);
    ASSERT_TRUE(f.valid) << f.reason;
    EXPECT_EQ(f.shape, PipeShape::Oval);
    EXPECT_NEAR(f.ovality, 0.02, 0.001);
    EXPECT_NEAR(std::remainder(f.ovality_angle_deg - 30, 180.0), 0, 2.0);
    EXPECT_NEAR(f.diameter_max_mm, 118 * 1.01, 0.15);
    EXPECT_NEAR(f.diameter_min_mm, 118 * 0.99, 0.15);
    EXPECT_NEAR(f.diameter_mm(), 118, 0.1);
    EXPECT_NEAR(f.tilt_x_deg, tilt, 1e-9);
    EXPECT_LE(f.rms_mm, 0.2);
    /* against a nominal diameter */
    oval.nominal_diameter_mm = 120;
    const PipeFit g = fit(ring, oval);
    EXPECT_NEAR(g.ovality, (f.diameter_max_mm - f.diameter_min_mm) / 120, 1e-4);
  }
}

TEST(PipeFit, RoundModelTradesOvalityForTilt) {
  /* One ring: a tilt's cross-section ellipticity equals an ovality (pipe_fit.h). On a round
   * pipe the round model gets the tilt best; on a 1 % oval pipe it turns the ovality into a
   * large spurious tilt and a wrong diameter, which is why the default (`auto`) chooses per ring. */
  Wall tilted;
  tilted.tilt_y = 3;
  tilted.offset_x = -(59 / std::tan(17.4 * kDeg) - 76.3) * std::tan(3 * kDeg);
  PipeFitOptions round;
  round.shape = PipeShape::Round;
  const Ring r1 = make_ring(ConeSensor::pirate_aligned(), tilted, Camera{}, 0.05, 3);
  const PipeFit good = fit(r1, round);
  EXPECT_NEAR(good.tilt_y_deg, 3.0, 0.15);
  EXPECT_NEAR(good.diameter_mm(), 118.0, 0.05);
  PipeFitOptions oval;
  oval.shape = PipeShape::Oval;
  const PipeFit oval_on_round = fit(r1, oval);
  EXPECT_NEAR(oval_on_round.diameter_mm(), 118.0, 0.15);
  EXPECT_GT(oval_on_round.tilt_error_deg, 3 * good.tilt_error_deg) << "the oval model is honest about it";
  Wall oval_pipe;
  oval_pipe.ovality = 0.01;
  const Ring r2 = make_ring(ConeSensor::pirate_aligned(), oval_pipe, Camera{}, 0.05, 3);
  const PipeFit bad = fit(r2, round);
  EXPECT_GT(bad.tilt_deg, 4.0);
  EXPECT_GT(std::abs(bad.diameter_mm() - 118.0), 0.3);
  const PipeFit right = fit(r2, oval);
  EXPECT_NEAR(right.diameter_mm(), 118.0, 0.05);
  EXPECT_NEAR(right.ovality, 0.01, 0.001);
  EXPECT_LT(right.tilt_deg, 1.0);
}

TEST(PipeFit, MovingWindowMakesTheTiltObservable) {
  /* sensor pushed along its own optical axis through a pipe tilted by 3 deg with 1 % ovality:
   * the wall drifts sideways by tan(3 deg) per mm travelled; 10 rings over 45 mm (the window)
   * pin the tilt down. The current ring is centred on the pipe axis at its depth, so on its own
   * it is nearly planar and its tilt shows mostly as an ellipticity (= ovality). */
  Wall wall;
  wall.tilt_y = 3;
  wall.ovality = 0.01;
  const double ring_depth = 59 / std::tan(17.4 * kDeg) - 76.3;
  wall.offset_x = -ring_depth * std::tan(3 * kDeg);
  std::vector<RingPoint> window;
  Ring current;
  const double step_mm = 5;
  for (int k = 9; k >= 0; --k) {
    /* k rings ago the camera was k * step behind (at z = -k step today): in its frame the
     * fixed axis o + l a sits k * step further ahead, crossing its z = 0 plane at
     * o - (k step / a_z) a (x, y) */
    Wall at = wall;
    const Eigen::Vector3d axis = at.frame().col(2);
    const Eigen::Vector3d ahead = Eigen::Vector3d(wall.offset_x, wall.offset_y, 0) -
                                  (k * step_mm / axis.z()) * axis;
    at.offset_x = ahead.x();
    at.offset_y = ahead.y();
    Ring r = make_ring(ConeSensor::pirate_aligned(), at, Camera{}, 0.2, 20 + uint32_t(k));
    for (RingPoint p : r.points) {
      if (k > 0) {
        p.index = -1;
        p.position.z() -= k * step_mm; /* what conetriangulate does with speed x dt */
      }
      window.push_back(p);
    }
    if (k == 0) current = r;
  }
  PipeFitOptions oval;
  oval.shape = PipeShape::Oval;
  const PipeFit f = fit_pipe(window, current.samples, current.sample_angle, true, oval);
  ASSERT_TRUE(f.valid) << f.reason;
  EXPECT_NEAR(f.tilt_y_deg, 3.0, 0.15);
  EXPECT_NEAR(f.tilt_x_deg, 0.0, 0.15);
  EXPECT_NEAR(f.ovality, 0.01, 0.001);
  EXPECT_NEAR(f.diameter_mm(), 118.0, 0.1);
  const PipeFit alone = fit(current, oval);
  ASSERT_TRUE(alone.valid);
  EXPECT_GT(alone.tilt_error_deg, 4 * f.tilt_error_deg) << "one ring: " << alone.tilt_error_deg
                                                         << " deg, window: " << f.tilt_error_deg;
  EXPECT_GT(std::abs(alone.tilt_y_deg - 3.0), std::abs(f.tilt_y_deg - 3.0));
}

/* The default wall model (pipe-shape=auto) on a run of rings mixing round and oval stretches,
 * fitted in sequence with the warm start (PipeFitOptions::previous) as conetriangulate does: the
 * walls come from Wall::wall_radius (the ellipse equation of scene.h, semi-axes R (1 +- ov / 2),
 * written out in this file), so the reference does not depend on the fit. Issue 13: ovality
 * within 0.002 and the diameter within 0.1 mm on every ring, the model of each ring its own (a
 * round ring after oval ones is not reported oval, nor the reverse). */
TEST(PipeFit, AutoModelFollowsRoundAndOvalRingsThroughTheWarmStart) {
  struct Stretch {
    double ovality, angle, tilt_x, tilt_y;
  };
  const Stretch run[] = {{0, 0, 1.0, -1.5},    {0, 0, 1.0, -1.5},     {0.02, 30, 1.0, -1.5},
                         {0.04, 30, 1.0, -1.5}, {0.04, 30, 0.5, -1.0}, {0, 0, 0.5, -1.0},
                         {0, 0, -2.0, 0.5},     {0.01, -40, -2.0, 0.5}, {0.05, 75, 0, 0},
                         {0.05, 75, 0, 0},      {0, 0, 0, 0},           {0.03, 120, 1.5, 1.5},
                         {0, 0, 1.5, 1.5}};
  std::optional<PipeFit> previous;
  int warm = 0, oval = 0;
  uint32_t seed = 100;
  for (const Stretch &st : run) {
    Wall wall;
    wall.offset_x = 1.5;
    wall.offset_y = -1.0;
    wall.ovality = st.ovality;
    wall.ovality_angle = st.angle;
    wall.tilt_x = st.tilt_x;
    wall.tilt_y = st.tilt_y;
    const Ring ring = make_ring(ConeSensor::pirate_aligned(), wall, Camera{}, 0.05, seed++);
    PipeFitOptions options; /* the defaults */
    options.previous = previous ? &*previous : nullptr;
    const PipeFit f = fit(ring, options);
    ASSERT_TRUE(f.valid) << f.reason;
    SCOPED_TRACE("ring " + std::to_string(seed - 100) + ": ovality " + std::to_string(st.ovality) +
                 " tilt " + std::to_string(st.tilt_x) + "," + std::to_string(st.tilt_y) +
                 " (fitted " + to_string(f.shape) + ", evidence " + std::to_string(f.oval_evidence) + ")");
    EXPECT_NEAR(f.ovality, st.ovality, 0.002);
    EXPECT_NEAR(f.diameter_mm(), 118.0, 0.1);
    if (st.ovality >= 0.01) {
      EXPECT_EQ(f.shape, PipeShape::Oval);
      EXPECT_NEAR(std::remainder(f.ovality_angle_deg - st.angle, 180.0), 0, 3.0);
      /* the deformation is modelled, not rejected */
      EXPECT_GT(f.inliers, int(0.97 * double(ring.points.size())));
    }
    EXPECT_TRUE(f.ovality_valid);
    EXPECT_GT(f.ovality_error, 0);
    EXPECT_LT(f.ovality_error, 0.001);
    warm += f.warm_start;
    oval += f.shape == PipeShape::Oval;
    previous = f;
  }
  EXPECT_GE(warm, 6) << "consecutive rings of a stretch start from the previous fit";
  EXPECT_EQ(oval, 7);
}

TEST(PipeFit, AutoModelKeepsDentsAsOutliersOnAnOvalWall) {
  /* smooth ovality is modelled, a dent is still rejected and measured against the oval wall */
  Wall wall;
  wall.offset_x = 2;
  wall.ovality = 0.03;
  wall.ovality_angle = 30;
  wall.dent_depth = 2;
  wall.dent_angle = 200;
  const Ring ring = make_ring(ConeSensor::pirate_aligned(), wall, Camera{}, 0.05, 21);
  const PipeFit f = fit(ring);
  ASSERT_TRUE(f.valid) << f.reason;
  EXPECT_EQ(f.shape, PipeShape::Oval);
  EXPECT_NEAR(f.ovality, 0.03, 0.002);
  EXPECT_NEAR(f.diameter_mm(), 118.0, 0.1);
  EXPECT_NEAR(f.deepest_deviation_mm, -2.0, 0.3);
  EXPECT_NEAR(std::remainder(f.deepest_angle_deg - 200, 360.0), 0.0, 2.0);
  ASSERT_FALSE(f.outlier_sectors.empty());
  int rejected = 0;
  for (uint8_t o : f.outlier) rejected += o;
  EXPECT_LT(rejected, 40) << "only the dent's core is rejected, not the oval's extremes";
}

TEST(PipeFit, TrigonometricRegressionReproduces002Statistics) {
  /* 002 III.D.1: r-bar = 172.0 px, sigma_est = 0.4 px over a ring with 4 Fourier terms */
  std::mt19937 rng(2014);
  std::normal_distribution<double> noise(0.0, 0.4);
  std::vector<double> theta, r;
  for (int j = 0; j < 720; ++j) {
    const double t = j * M_PI / 360;
    theta.push_back(t);
    r.push_back(172.0 + 3.0 * std::cos(t) - 1.2 * std::sin(t) + 0.8 * std::cos(2 * t) +
                0.3 * std::sin(3 * t) - 0.2 * std::cos(4 * t) + noise(rng));
  }
  const TrigRegression fit4 = fit_trigonometric(theta, r);
  ASSERT_TRUE(fit4.valid);
  EXPECT_EQ(fit4.n, 720);
  EXPECT_NEAR(fit4.mean, 172.0, 0.05);
  EXPECT_NEAR(fit4.sigma_est, 0.4, 0.03);
  EXPECT_NEAR(fit4.cos[0], 3.0, 0.06);
  EXPECT_NEAR(fit4.sin[0], -1.2, 0.06);
  EXPECT_NEAR(fit4.cos[1], 0.8, 0.06);
  EXPECT_NEAR(fit4.sin[2], 0.3, 0.06);
  EXPECT_NEAR(fit4.cos[3], -0.2, 0.06);
  EXPECT_NEAR(fit4.evaluate(1.0), 172.0 + 3 * std::cos(1.0) - 1.2 * std::sin(1.0) +
                                      0.8 * std::cos(2.0) + 0.3 * std::sin(3.0) -
                                      0.2 * std::cos(4.0),
              0.15);
  /* the document's outliers (pixels 168-174) are excluded by `use` */
  std::vector<uint8_t> use(720, 1);
  for (int j = 168; j <= 174; ++j) {
    r[size_t(j)] += 25;
    use[size_t(j)] = 0;
  }
  const TrigRegression without = fit_trigonometric(theta, r, use);
  EXPECT_EQ(without.n, 713);
  EXPECT_NEAR(without.sigma_est, 0.4, 0.03);
  /* too short an arc for nine terms is refused rather than returning wild coefficients */
  const std::vector<double> short_theta(theta.begin(), theta.begin() + 10),
      short_r(r.begin(), r.begin() + 10);
  EXPECT_FALSE(fit_trigonometric(short_theta, short_r).valid);
}

/* The `pipe-fit` fields as docs/elements/conetriangulate.md lists them (what host logs and the
 * demo's awk read from gst-launch -m's text), written out here, not taken from the header. */
const char *const kDocumentedPipeFitFields[] = {
    "timestamp", "stream-time", "running-time", "duration", "valid", "reason", "shape", "rings",
    "points", "inliers", "samples", "diameter", "diameter-error", "radius", "radius-error",
    "center-x", "center-y", "ring-depth", "axis-x", "axis-y", "tilt-x", "tilt-y", "tilt",
    "tilt-error", "rms", "sigma", "ovality", "diameter-max", "diameter-min", "nominal-diameter",
    "ovality-angle", "ovality-error", "ovality-valid", "oval-evidence", "fourier-mean", "fourier-cos", "fourier-sin", "fourier-sigma",
    "fourier-mean-px", "fourier-cos-px", "fourier-sin-px", "fourier-sigma-px",
    "deepest-deviation", "deepest-angle", "deepest-index", "deviations", "outlier-sectors",
    "gap-sectors"};

void expect_same_regression(const TrigRegression &a, const TrigRegression &b, const char *what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.sigma_est, b.sigma_est);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(a.cos[size_t(k)], b.cos[size_t(k)]) << k;
    EXPECT_EQ(a.sin[size_t(k)], b.sin[size_t(k)]) << k;
  }
}

void expect_same_sectors(const std::vector<AngularSector> &a, const std::vector<AngularSector> &b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].start_deg, b[i].start_deg) << i;
    EXPECT_EQ(a[i].end_deg, b[i].end_deg) << i;
  }
}

TEST(PipeFit, StructureRoundTripKeepsEveryField) {
  Wall wall;
  wall.offset_x = 2;
  wall.dent_depth = 2;
  wall.dent_angle = 90;
  Ring ring = make_ring(ConeSensor::pirate_aligned(), wall, Camera{}, 0.05, 4);
  ring.points.erase(std::remove_if(ring.points.begin(), ring.points.end(),
                                   [](const RingPoint &p) { return p.index >= 600 && p.index < 620; }),
                    ring.points.end());
  const PipeFit f = fit(ring);
  ASSERT_TRUE(f.valid);
  ASSERT_FALSE(f.gap_sectors.empty());
  GstStructure *original = gst_structure_new_empty(pipe_fit_field::kMessageName);
  pipe_fit_to_structure(f, original);
  pipe_fit_set_times(original, 5 * GST_SECOND, 4 * GST_SECOND, 2 * GST_SECOND, GST_SECOND / 30);
  /* through the text form (what gst-launch -m prints and a host log keeps), parsed back */
  gchar *text = gst_structure_to_string(original);
  ASSERT_NE(text, nullptr);
  GstStructure *s = gst_structure_from_string(text, nullptr);
  ASSERT_NE(s, nullptr) << text;
  g_free(text);
  EXPECT_TRUE(gst_structure_is_equal(s, original)) << "every field's value survives the text";
  /* exactly the documented fields */
  EXPECT_EQ(gst_structure_n_fields(s), int(G_N_ELEMENTS(kDocumentedPipeFitFields)));
  for (const char *field : kDocumentedPipeFitFields) EXPECT_TRUE(gst_structure_has_field(s, field)) << field;
  gst_structure_free(original);

  const auto back = pipe_fit_from_structure(s);
  ASSERT_TRUE(back);
  /* every member the message carries */
  EXPECT_EQ(back->valid, f.valid);
  EXPECT_EQ(back->reason, f.reason);
  EXPECT_EQ(back->shape, f.shape);
  EXPECT_EQ(back->rings, f.rings);
  EXPECT_EQ(back->points, f.points);
  EXPECT_EQ(back->inliers, f.inliers);
  EXPECT_EQ(back->samples, f.samples);
  EXPECT_EQ(back->radius_mm, f.radius_mm);
  EXPECT_EQ(back->radius_error_mm, f.radius_error_mm);
  EXPECT_EQ(back->center_x_mm, f.center_x_mm);
  EXPECT_EQ(back->center_y_mm, f.center_y_mm);
  EXPECT_EQ(back->ring_depth_mm, f.ring_depth_mm);
  EXPECT_EQ(back->axis_x_mm, f.axis_x_mm);
  EXPECT_EQ(back->axis_y_mm, f.axis_y_mm);
  EXPECT_EQ(back->tilt_x_deg, f.tilt_x_deg);
  EXPECT_EQ(back->tilt_y_deg, f.tilt_y_deg);
  EXPECT_EQ(back->tilt_deg, f.tilt_deg);
  EXPECT_EQ(back->tilt_error_deg, f.tilt_error_deg);
  EXPECT_EQ(back->rms_mm, f.rms_mm);
  EXPECT_EQ(back->sigma_mm, f.sigma_mm);
  EXPECT_EQ(back->ovality, f.ovality);
  EXPECT_EQ(back->diameter_max_mm, f.diameter_max_mm);
  EXPECT_EQ(back->diameter_min_mm, f.diameter_min_mm);
  EXPECT_EQ(back->nominal_diameter_mm, f.nominal_diameter_mm);
  EXPECT_EQ(back->ovality_angle_deg, f.ovality_angle_deg);
  EXPECT_EQ(back->ovality_error, f.ovality_error);
  EXPECT_EQ(back->ovality_valid, f.ovality_valid);
  EXPECT_EQ(back->oval_evidence, f.oval_evidence);
  expect_same_regression(back->fourier_mm, f.fourier_mm, "fourier mm");
  expect_same_regression(back->fourier_px, f.fourier_px, "fourier px");
  EXPECT_EQ(back->deepest_deviation_mm, f.deepest_deviation_mm);
  EXPECT_EQ(back->deepest_angle_deg, f.deepest_angle_deg);
  EXPECT_EQ(back->deepest_index, f.deepest_index);
  ASSERT_EQ(back->deviation_mm.size(), 720u);
  for (size_t i = 0; i < 720; ++i) {
    if (std::isnan(f.deviation_mm[i]))
      EXPECT_TRUE(std::isnan(back->deviation_mm[i])) << i;
    else
      EXPECT_EQ(back->deviation_mm[i], f.deviation_mm[i]) << i;
  }
  expect_same_sectors(back->gap_sectors, f.gap_sectors);
  expect_same_sectors(back->outlier_sectors, f.outlier_sectors);
  /* the fields that are not PipeFit members, as the awk reads them */
  double diameter = 0, diameter_error = 0;
  EXPECT_TRUE(gst_structure_get_double(s, "diameter", &diameter));
  EXPECT_EQ(diameter, f.diameter_mm());
  EXPECT_TRUE(gst_structure_get_double(s, "diameter-error", &diameter_error));
  EXPECT_EQ(diameter_error, 2 * f.radius_error_mm);
  guint64 ts = 0, st = 0, rt = 0, duration = 0;
  EXPECT_TRUE(gst_structure_get_uint64(s, "timestamp", &ts));
  EXPECT_TRUE(gst_structure_get_uint64(s, "stream-time", &st));
  EXPECT_TRUE(gst_structure_get_uint64(s, "running-time", &rt));
  EXPECT_TRUE(gst_structure_get_uint64(s, "duration", &duration));
  EXPECT_EQ(ts, 5 * GST_SECOND);
  EXPECT_EQ(st, 4 * GST_SECOND);
  EXPECT_EQ(rt, 2 * GST_SECOND);
  EXPECT_EQ(duration, GST_SECOND / 30);
  gst_structure_free(s);
}

TEST(PipeFit, TooFewPointsIsAnInvalidFitWithAReason) {
  Ring ring = make_ring(ConeSensor::pirate_aligned(), Wall{}, Camera{}, 0.05, 4);
  ring.points.resize(10);
  const PipeFit f = fit(ring);
  EXPECT_FALSE(f.valid);
  EXPECT_NE(f.reason.find("too few points"), std::string::npos);
  EXPECT_EQ(f.points, 10);
  GstStructure *s = gst_structure_new_empty(pipe_fit_field::kMessageName);
  pipe_fit_to_structure(f, s);
  EXPECT_FALSE(gst_structure_has_field(s, pipe_fit_field::kDiameter));
  gboolean valid = TRUE;
  EXPECT_TRUE(gst_structure_get_boolean(s, pipe_fit_field::kValid, &valid));
  EXPECT_FALSE(valid);
  gst_structure_free(s);
}

/* ---- the stages of fit_pipe (pipe_fit_stages.h), each on inputs whose answer is known ---- */

TEST(PipeFitStages, ConsensusCircleIgnoresAStraySector) {
  /* 100 samples around a circle of radius 50 about (3, -2), in angular order; samples 80..99
   * (a 72 deg sector) are stray detections 15 mm inside the wall */
  std::vector<Eigen::Vector2d> xy;
  for (int i = 0; i < 100; ++i) {
    const double a = i * 2 * M_PI / 100, r = i >= 80 ? 35 : 50;
    xy.emplace_back(3 + r * std::cos(a), -2 + r * std::sin(a));
  }
  const auto c = pipe_fit_stages::consensus_circle(xy);
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->centre.x(), 3, 1e-9);
  EXPECT_NEAR(c->centre.y(), -2, 1e-9);
  EXPECT_NEAR(c->radius, 50, 1e-9);
  /* fewer than three points: no circle */
  EXPECT_FALSE(pipe_fit_stages::consensus_circle({Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 1)}));
}

TEST(PipeFitStages, RobustScaleIsTheMadOfANormalSample) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.7, 0.3);
  std::vector<double> r(20001);
  for (double &v : r) v = g(rng);
  const double clean = pipe_fit_stages::robust_scale(r, 0.005);
  EXPECT_NEAR(clean, 0.3, 0.01);
  for (size_t i = 0; i < r.size(); i += 20) r[i] = 50; /* 5 % gross outliers: ~7 % more */
  const double dirty = pipe_fit_stages::robust_scale(r, 0.005);
  EXPECT_GT(dirty, clean);
  EXPECT_LT(dirty, 1.1 * clean);
  EXPECT_EQ(pipe_fit_stages::robust_scale(std::vector<double>(10, 1.0), 0.005), 0.005);
}

TEST(PipeFitStages, WallDiametersOfAnEllipse) {
  /* rho(phi) of an ellipse with semi-axes 61 (at 30 deg) and 57: D_max 122, D_min 114 */
  std::vector<pipe_fit_stages::PointOnWall> wall;
  for (int i = 0; i < 720; ++i) {
    const double phi = -M_PI + i * M_PI / 360, psi = phi - 30 * kDeg;
    const double rho = 61.0 * 57.0 / std::hypot(57.0 * std::cos(psi), 61.0 * std::sin(psi));
    wall.push_back({0, 1, rho, std::cos(phi), std::sin(phi)});
  }
  const auto d = pipe_fit_stages::wall_diameters(wall, 59);
  EXPECT_NEAR(d.max_mm, 122, 0.02);
  EXPECT_NEAR(d.min_mm, 114, 0.02);
  EXPECT_NEAR(d.max_angle_deg, 30, 0.5);
  /* no inlier: both diameters are the fitted 2 R */
  for (auto &p : wall) p.weight = 0;
  const auto none = pipe_fit_stages::wall_diameters(wall, 59);
  EXPECT_EQ(none.max_mm, 118);
  EXPECT_EQ(none.min_mm, 118);
}

TEST(PipeFitStages, DeepestPointIsARunningMedianSoASpikeIsIgnored) {
  std::vector<float> dev(100, 0.f);
  dev[10] = -5.f;                                   /* one stray sample: the median removes it */
  for (int i = 40; i <= 44; ++i) dev[size_t(i)] = -1.f - 0.1f * float(i == 42); /* a dent */
  dev[70] = std::numeric_limits<float>::quiet_NaN();
  const auto d = pipe_fit_stages::deepest_point(dev, true);
  EXPECT_GE(d.index, 40); /* the first sample whose window holds three dent samples */
  EXPECT_LE(d.index, 44);
  EXPECT_FLOAT_EQ(float(d.deviation_mm), -1.f);
  EXPECT_EQ(pipe_fit_stages::deepest_point(std::vector<float>(4, NAN), true).index, -1);
}

TEST(PipeFitStages, SectorsWrapAroundTheFullCircle) {
  /* 8 samples at 45 deg; samples 7, 0, 1 have no point: one gap from 315 to 45 deg */
  std::vector<double> angle;
  for (int i = 0; i < 8; ++i) angle.push_back(i * 45.0);
  std::vector<uint8_t> has_point = {0, 0, 1, 1, 1, 1, 1, 0};
  auto gaps = pipe_fit_stages::gap_sectors(has_point, angle, true, 3);
  ASSERT_EQ(gaps.size(), 1u);
  EXPECT_EQ(gaps[0].start_deg, 315);
  EXPECT_EQ(gaps[0].end_deg, 45);
  EXPECT_EQ(gaps[0].samples, 3);
  EXPECT_TRUE(pipe_fit_stages::gap_sectors(has_point, angle, false, 3).empty()); /* 2 + 1 */
  /* rejected samples 3, 4 and 6 with 5 missing between them: one run of 3 rejected */
  std::vector<uint8_t> outlier = {0, 0, 0, 1, 1, 0, 1, 0};
  std::vector<uint8_t> points = {1, 1, 1, 1, 1, 0, 1, 1};
  auto out = pipe_fit_stages::outlier_sectors(outlier, points, angle, true, 3);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].start_deg, 135);
  EXPECT_EQ(out[0].end_deg, 270);
  EXPECT_EQ(out[0].samples, 3);
}

TEST(PipeFitStages, CylinderFitRecoversATiltedCylinderFromExactPoints) {
  /* points on a cylinder of radius 59, axis through (2, -1, 0) along R_y(3 deg) e_z */
  const Eigen::Vector3d w = Eigen::AngleAxisd(3 * kDeg, Eigen::Vector3d::UnitY()) * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d e1 = (Eigen::Vector3d::UnitX() - w.x() * w).normalized(), e2 = w.cross(e1);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 360; ++i) {
    const double phi = i * kDeg, s = 100 + 15 * std::sin(3 * phi);
    pts.push_back(Eigen::Vector3d(2, -1, 0) + s * w + 59 * (std::cos(phi) * e1 + std::sin(phi) * e2));
  }
  PipeFitOptions options;
  options.tilt_sigma_deg = 10;
  std::vector<double> z;
  for (const auto &p : pts) z.push_back(p.z());
  const double z0 = median(z);
  const auto c = pipe_fit_stages::fit_cylinder(pts, z0, options);
  ASSERT_TRUE(c.ok) << c.failure;
  EXPECT_FALSE(c.warm_start);
  EXPECT_NEAR(c.p(pipe_fit_stages::kR), 59, 1e-3);
  EXPECT_NEAR(c.p(pipe_fit_stages::kA), std::tan(3 * kDeg), 1e-4);
  EXPECT_NEAR(c.p(pipe_fit_stages::kB), 0, 1e-4);
  EXPECT_NEAR(c.p(pipe_fit_stages::kCx) - c.p(pipe_fit_stages::kA) * z0, 2, 1e-3);
  PipeFit out;
  const auto wall = pipe_fit_stages::estimate_cylinder(pts, z0, c, options, &out);
  EXPECT_NEAR(out.tilt_y_deg, 3, 1e-3);
  EXPECT_NEAR(out.axis_x_mm, 2, 1e-3);
  EXPECT_NEAR(out.axis_y_mm, -1, 1e-3);
  EXPECT_EQ(out.inliers, 360);
  for (const auto &p : wall) EXPECT_NEAR(p.residual, 0, 1e-3);
}

}  // namespace
