// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* polarmap LUT builder and kernels against independent double-precision references:
 * position accuracy (vs. 002's double-nearest scheme), analytic-image remap error bound,
 * outside handling and valid ranges, every luma layout bit-identical, strides, 16-bit,
 * SIMD (AVX2, AVX2 gather; NEON intrinsics under qemu on ARM) == portable, threads/tiles == single pass, the radial rule and its errors, and a
 * synthetic ring that must land on its predicted row. */
#include "polar_kernels.h"
#include "polar_lut.h"

#include <laser3d/core/numeric.h>
#include <laser3d/geometry/camera_model.h>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <cstring>

using namespace polarmap;
using laser3d::CameraModel;
using laser3d::kDeg;

namespace {


/* A realistic barrel-distorted 1280x960 calibration (002 calibrates at 1280x960). */
CameraModel pirate_like_camera() {
  CameraModel c = CameraModel::ideal(1280, 960, 751.0, 641.3, 478.9);
  c.dist = {-0.28, 0.09, 0.0008, -0.0005, -0.012, 0, 0, 0};
  c.num_coefficients = 5;
  return c;
}

CameraModel fisheye_camera() {
  CameraModel c = CameraModel::ideal(640, 480, 300.0, 322.0, 236.5);
  c.lens = laser3d::LensModel::Fisheye;
  c.dist = {0.05, -0.01, 0.002, -0.0004, 0, 0, 0, 0};
  c.num_coefficients = 4;
  return c;
}

/* The whole chain written out independently of polar_lut.cpp: polar sample -> undistorted
 * rectified pixel -> ray -> R^T (R = R_y(omega) R_x(phi)) -> distortion -> source pixel. */
std::optional<Eigen::Vector2d> reference(const PolarGeometry &g, const std::optional<CameraModel> &cam,
                                         double phi_deg, double omega_deg, int column, int row) {
  const auto &grid = g.info.grid;
  const double th = (grid.angle_start_deg + column * grid.angle_step_deg) * kDeg;
  const double r = grid.radius_start + row * grid.radius_step;
  const Eigen::Vector2d u(grid.center_x + r * std::cos(th), grid.center_y + r * std::sin(th));
  if (!cam) return u;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(omega_deg * kDeg, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(phi_deg * kDeg, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  const Eigen::Vector3d d = R.transpose() * Eigen::Vector3d((u.x() - cam->cx) / cam->fx,
                                                            (u.y() - cam->cy) / cam->fy, 1.0);
  if (d.z() <= 0) return std::nullopt;
  const Eigen::Vector2d n = cam->distort({d.x() / d.z(), d.y() / d.z()});
  return Eigen::Vector2d(cam->fx * n.x() + cam->cx, cam->fy * n.y() + cam->cy);
}

/* Decodes a table entry back into the position it samples. */
Eigen::Vector2d effective_position(const RemapTable &t, size_t entry) {
  const size_t step = size_t(luma_step(t.source.luma));
  const uint32_t o = t.offset[entry];
  const double x0 = double((o % t.source.stride) / step), y0 = double(o / t.source.stride);
  if (t.interpolation == Interpolation::Nearest) return {x0, y0};
  return {x0 + t.fx[entry] / 256.0, y0 + t.fy[entry] / 256.0};
}

struct Geometry {
  PolarSettings settings;
  PolarGeometry geometry;
};

Geometry resolve(PolarSettings s, int w, int h) {
  std::string why;
  auto g = resolve_geometry(s, w, h, &why);
  EXPECT_TRUE(g) << why;
  return {s, g ? *g : PolarGeometry{}};
}

/* Every inside entry against the reference; returns the max error (px). */
double max_table_error(const PolarLut &lut, const std::optional<CameraModel> &scaled, double phi,
                       double omega, size_t *checked) {
  const RemapTable &t = lut.table;
  double worst = 0;
  *checked = 0;
  for (const polarmap::Run &run : t.runs) {
    if (!run.inside) continue;
    for (int k = 0; k < run.length; ++k) {
      const auto p = reference(lut.geometry, scaled, phi, omega, run.column + k, run.row);
      EXPECT_TRUE(p);
      if (!p) continue;
      worst = std::max(worst, (effective_position(t, run.first + size_t(k)) - *p).norm());
      ++*checked;
    }
  }
  return worst;
}

/* 002's prototype: an undistortion map and a polar map, each quantised to the nearest pixel,
 * composed. Returns the max and RMS error of the composite against the exact chain. */
void double_nearest_error(const PolarGeometry &g, const CameraModel &scaled, double *max_error,
                          double *rms_error) {
  const int w = g.src_width, h = g.src_height;
  std::vector<Eigen::Vector2i> undistort_map(size_t(w) * size_t(h), Eigen::Vector2i(-1, -1));
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Eigen::Vector2d n((x - scaled.cx) / scaled.fx, (y - scaled.cy) / scaled.fy);
      const Eigen::Vector2d p = scaled.normalized_to_pixel(scaled.distort(n));
      undistort_map[size_t(y) * size_t(w) + size_t(x)] =
          Eigen::Vector2i(int(std::lround(p.x())), int(std::lround(p.y())));
    }
  double worst = 0, sum2 = 0;
  size_t n = 0;
  for (int i = 0; i < g.out_height; ++i)
    for (int j = 0; j < g.out_width; ++j) {
      const auto exact = reference(g, scaled, 0, 0, j, i);
      const auto &grid = g.info.grid;
      const double th = grid.angle_deg_at(j) * kDeg, r = grid.radius_at(i);
      const long ux = std::lround(grid.center_x + r * std::cos(th));
      const long uy = std::lround(grid.center_y + r * std::sin(th));
      if (ux < 0 || uy < 0 || ux >= w || uy >= h) continue;
      const Eigen::Vector2i q = undistort_map[size_t(uy) * size_t(w) + size_t(ux)];
      if (q.x() < 0 || q.y() < 0 || q.x() >= w || q.y() >= h) continue;
      const double e = (q.cast<double>() - *exact).norm();
      worst = std::max(worst, e);
      sum2 += e * e;
      ++n;
    }
  *max_error = worst;
  *rms_error = std::sqrt(sum2 / double(std::max<size_t>(n, 1)));
}

/* Luma image in every layout (same values), with padding so strides are not minimal. */
struct Frames {
  int w, h;
  std::vector<uint8_t> luma;            /* w x h, tight */
  std::vector<uint8_t> gray, yuy2, uyvy; /* padded strides */
  std::vector<uint8_t> gray16;
  size_t gray_stride, packed_stride, gray16_stride;
};

Frames make_frames(int w, int h, uint32_t seed) {
  Frames f{w, h, {}, {}, {}, {}, {}, 0, 0, 0};
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> value(0, 255), chroma(0, 255);
  f.luma.resize(size_t(w) * size_t(h));
  for (auto &v : f.luma) v = uint8_t(value(rng));
  f.gray_stride = size_t(w) + 13;
  f.packed_stride = size_t(2 * (w + 1)) + 6; /* odd widths: YUY2 rows hold a whole macro-pixel */
  f.gray16_stride = size_t(2 * w) + 10;
  f.gray.assign(f.gray_stride * size_t(h), 0xAA);
  f.yuy2.assign(f.packed_stride * size_t(h), 0x55);
  f.uyvy.assign(f.packed_stride * size_t(h), 0x33);
  f.gray16.assign(f.gray16_stride * size_t(h), 0x77);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const uint8_t v = f.luma[size_t(y) * size_t(w) + size_t(x)];
      f.gray[size_t(y) * f.gray_stride + size_t(x)] = v;
      f.yuy2[size_t(y) * f.packed_stride + size_t(2 * x)] = v;
      f.yuy2[size_t(y) * f.packed_stride + size_t(2 * x) + 1] = uint8_t(chroma(rng));
      f.uyvy[size_t(y) * f.packed_stride + size_t(2 * x) + 1] = v;
      f.uyvy[size_t(y) * f.packed_stride + size_t(2 * x)] = uint8_t(chroma(rng));
      const uint16_t v16 = uint16_t(v * 257);
      std::memcpy(&f.gray16[size_t(y) * f.gray16_stride + size_t(2 * x)], &v16, 2);
    }
  return f;
}

std::vector<uint8_t> run_table(const RemapTable &t, const uint8_t *plane, uint16_t outside) {
  const size_t bytes = size_t(output_bytes(t.source.luma));
  std::vector<uint8_t> out(size_t(t.out_width) * size_t(t.out_height) * bytes, 0xEE);
  remap(t, plane, out.data(), size_t(t.out_width) * bytes, outside);
  return out;
}

}  // namespace

TEST(PolarLut, DefaultGeometryIs720x256For640x480) {
  const Geometry g = resolve(PolarSettings{}, 640, 480);
  EXPECT_EQ(g.geometry.out_width, 720);
  EXPECT_EQ(g.geometry.out_height, 256);
  EXPECT_DOUBLE_EQ(g.geometry.info.grid.center_x, 319.5);
  EXPECT_DOUBLE_EQ(g.geometry.info.grid.center_y, 239.5);
  EXPECT_DOUBLE_EQ(g.geometry.info.grid.radius_start, 0);
  EXPECT_DOUBLE_EQ(g.geometry.info.grid.radius_step, 1);
  EXPECT_DOUBLE_EQ(g.geometry.info.grid.angle_step_deg, 0.5);
  EXPECT_NEAR(g.geometry.max_radius, std::hypot(319.5, 239.5), 1e-9);
  EXPECT_FALSE(g.geometry.info.undistorted);
}

TEST(PolarLut, RadialRule) {
  PolarSettings s;
  /* Small image: 256 rows of 1 px would pass the farthest pixel, so they end there. */
  Geometry g = resolve(s, 64, 48);
  EXPECT_EQ(g.geometry.out_height, 256);
  EXPECT_NEAR(g.geometry.info.grid.radius_at(255), std::hypot(31.5, 23.5), 1e-9);
  /* radius-max only: step from the row count. */
  s.radius_min = 20;
  s.radius_max = 200;
  s.radial_samples = 181;
  g = resolve(s, 640, 480);
  EXPECT_EQ(g.geometry.out_height, 181);
  EXPECT_DOUBLE_EQ(g.geometry.info.grid.radius_step, 1.0);
  /* radius-max and radius-step: rows from them. */
  s.radius_step = 0.5;
  g = resolve(s, 640, 480);
  EXPECT_EQ(g.geometry.out_height, 361);
  /* radius-step only. */
  s.radius_max = -1;
  s.radial_samples = 100;
  s.radius_step = 2;
  g = resolve(s, 640, 480);
  EXPECT_EQ(g.geometry.out_height, 100);
  EXPECT_DOUBLE_EQ(g.geometry.info.grid.radius_at(99), 20 + 198);
  s = PolarSettings{};
  s.angles = 360;
  s.angle_start_deg = -90;
  g = resolve(s, 640, 480);
  EXPECT_EQ(g.geometry.out_width, 360);
  EXPECT_DOUBLE_EQ(g.geometry.info.grid.angle_deg_at(180), 90);
}

TEST(PolarLut, ErrorsSayWhatAndByHowMuch) {
  PolarSettings s;
  s.radius_max = 500;
  std::string why;
  EXPECT_FALSE(resolve_geometry(s, 640, 480, &why));
  EXPECT_NE(why.find("radius-max 500.00 px is beyond the image by 100.70 px"), std::string::npos) << why;
  EXPECT_NE(why.find("maximum is 399.30 px"), std::string::npos) << why;
  s = PolarSettings{};
  s.radius_step = 2; /* 256 rows of 2 px = 510 px */
  EXPECT_FALSE(resolve_geometry(s, 640, 480, &why));
  EXPECT_NE(why.find("radius-max 510.00 px is beyond"), std::string::npos) << why;
  s = PolarSettings{};
  s.radius_min = 450;
  EXPECT_FALSE(resolve_geometry(s, 640, 480, &why));
  EXPECT_NE(why.find("radius-min 450.00 px is beyond the image by 50.70 px"), std::string::npos) << why;
  s = PolarSettings{};
  s.radius_min = 100;
  s.radius_max = 50;
  EXPECT_FALSE(resolve_geometry(s, 640, 480, &why));
  EXPECT_NE(why.find("smaller than radius-min"), std::string::npos) << why;
  s = PolarSettings{};
  s.rectify_phi_deg = 1;
  EXPECT_FALSE(resolve_geometry(s, 640, 480, &why));
  EXPECT_NE(why.find("need a camera-file"), std::string::npos) << why;
}

/* The band from the sensor against 002's closed forms (not the band code): for the aligned
 * Table I sensor and an ideal camera, the vanishing ring is f tan(alpha) (eq. 6) and the ring of
 * a pipe of radius R images at r_c = f R / (R / tan(alpha) - t_z) (eq. 9); the band is those
 * -/+ the 6 px margin, in 1 px rows, and explicit radii win. */
TEST(PolarLut, BandFromTheSensorFollowsEq6And9) {
  const laser3d::ConeSensor sensor = laser3d::ConeSensor::pirate_aligned();
  const double f = 375.5, t = std::tan(17.4 * kDeg);
  const auto ring = [&](double r_mm) { return f * r_mm / (r_mm / t - 76.3); };
  PolarSettings s;
  s.camera = CameraModel::ideal(640, 480, f, 319.5, 239.5);
  s.sensor = sensor;
  s.pipe_diameter_min_mm = 118;
  Geometry g = resolve(s, 640, 480);
  const laser3d::PolarGrid &grid = g.geometry.info.grid;
  EXPECT_NEAR(grid.radius_start, f * t - 6, 1e-6);
  EXPECT_DOUBLE_EQ(grid.radius_step, 1);
  EXPECT_EQ(g.geometry.out_height, int(std::floor(ring(59) + 6 - (f * t - 6))) + 1);
  s.pipe_diameter_max_mm = 150;
  g = resolve(s, 640, 480);
  EXPECT_NEAR(g.geometry.info.grid.radius_start, ring(75) - 6, 1e-6);
  /* explicit radius-min and radial-samples win; radius-max stays the band's */
  s.radius_min = 50;
  s.radial_samples = 100;
  g = resolve(s, 640, 480);
  EXPECT_DOUBLE_EQ(g.geometry.info.grid.radius_start, 50);
  EXPECT_EQ(g.geometry.out_height, 100);
  EXPECT_NEAR(g.geometry.info.grid.radius_at(99), ring(59) + 6, 1e-6);
  /* without a camera, and with pipes the sensor cannot see in this image: refused */
  std::string why;
  PolarSettings no_camera;
  no_camera.sensor = sensor;
  EXPECT_FALSE(resolve_geometry(no_camera, 640, 480, &why));
  EXPECT_NE(why.find("sensor-file needs camera-file"), std::string::npos) << why;
  s = PolarSettings{};
  s.camera = CameraModel::ideal(640, 480, f, 319.5, 239.5);
  s.sensor = sensor;
  s.pipe_diameter_max_mm = 50; /* its ring (r_c ~ 1100 px) is far beyond the image */
  EXPECT_FALSE(resolve_geometry(s, 640, 480, &why));
  EXPECT_NE(why.find("sees no ring of pipe-diameter-min"), std::string::npos) << why;
}

/* The headline accuracy figure: every table entry samples within 1/64 px of the exact chain
 * (the format guarantees sqrt(2)/512 = 0.0028 px); 002's double-nearest composite for contrast. */
TEST(PolarLut, PositionAccuracyVsDoubleNearest) {
  PolarSettings s;
  s.camera = pirate_like_camera();
  s.radius_min = 20;
  const Geometry g = resolve(s, 640, 480);
  ASSERT_TRUE(g.geometry.info.undistorted);
  const CameraModel scaled = pirate_like_camera().scaled_to(640, 480);
  EXPECT_DOUBLE_EQ(g.geometry.info.intrinsics->fx, scaled.fx);
  EXPECT_DOUBLE_EQ(g.geometry.info.grid.center_x, scaled.cx);
  const auto lut = build_lut(g.geometry, s, LumaLayout::Gray8, 640);
  size_t checked = 0;
  const double worst = max_table_error(*lut, scaled, 0, 0, &checked);
  EXPECT_GT(checked, size_t(150000));
  EXPECT_LE(worst, 1.0 / 64);
  EXPECT_LE(worst, std::sqrt(2.0) / 512 + 1e-9);
  EXPECT_NEAR(worst, lut->max_position_error, 1e-9);
  double dn_max = 0, dn_rms = 0;
  double_nearest_error(g.geometry, scaled, &dn_max, &dn_rms);
  std::printf("[ figures ] fused LUT max position error %.5f px over %zu samples; 002 double "
              "nearest: max %.3f px, rms %.3f px\n",
              worst, checked, dn_max, dn_rms);
  /* Two roundings of up to sqrt(2)/2 px each: the old scheme is far worse. */
  EXPECT_GT(dn_max, 0.7);
  EXPECT_GT(dn_rms, 0.3);
}

TEST(PolarLut, PositionAccuracyRectifiedAndFisheye) {
  for (bool fisheye : {false, true}) {
    PolarSettings s;
    s.camera = fisheye ? fisheye_camera() : pirate_like_camera();
    s.rectify_phi_deg = 1.0; /* 002 Table I misalignment */
    s.rectify_omega_deg = -2.5;
    s.radius_max = 200;
    s.radial_samples = 200;
    s.angles = 1000;
    s.angle_start_deg = 12.25;
    const Geometry g = resolve(s, 640, 480);
    for (Interpolation mode : {Interpolation::Bilinear, Interpolation::Nearest}) {
      s.interpolation = mode;
      const auto lut = build_lut(g.geometry, s, LumaLayout::Yuy2, 1288);
      size_t checked = 0;
      const double worst =
          max_table_error(*lut, s.camera->scaled_to(640, 480), 1.0, -2.5, &checked);
      EXPECT_GT(checked, size_t(100000));
      if (mode == Interpolation::Bilinear) {
        EXPECT_LE(worst, std::sqrt(2.0) / 512 + 1e-9) << "fisheye " << fisheye;
      } else {
        EXPECT_LE(worst, std::sqrt(0.5) + 1e-9) << "fisheye " << fisheye;
      }
    }
  }
}

TEST(PolarLut, PureUnwrapIsExactPolarMap) {
  PolarSettings s;
  s.center_x = 100.25;
  s.center_y = 80.75;
  s.radius_min = 3;
  s.radius_max = 60;
  s.radial_samples = 58;
  const Geometry g = resolve(s, 200, 150);
  const auto lut = build_lut(g.geometry, s, LumaLayout::Gray8, 200);
  size_t checked = 0;
  EXPECT_LE(max_table_error(*lut, std::nullopt, 0, 0, &checked), std::sqrt(2.0) / 512 + 1e-12);
  EXPECT_EQ(checked, size_t(720 * 58)) << "the whole disc is inside";
  for (const auto &r : lut->valid) {
    EXPECT_EQ(r.first, 0);
    EXPECT_EQ(r.last, 57);
  }
}

/* Outside samples: exactly those whose 2x2 footprint leaves the image; they hold the outside
 * value, and the per-column valid ranges bracket the inside rows. */
TEST(PolarLut, OutsideSamplesAndValidRanges) {
  PolarSettings s;
  s.camera = pirate_like_camera();
  s.radius_max = 330; /* past the top/bottom edges of the (barrel-distorted) image */
  s.radial_samples = 331;
  const Geometry g = resolve(s, 640, 480);
  const auto lut = build_lut(g.geometry, s, LumaLayout::Gray8, 640);
  const CameraModel scaled = pirate_like_camera().scaled_to(640, 480);
  std::vector<uint8_t> image(640 * 480, 200);
  const std::vector<uint8_t> out = run_table(lut->table, image.data(), 7);
  size_t outside = 0;
  for (int i = 0; i < g.geometry.out_height; ++i)
    for (int j = 0; j < g.geometry.out_width; ++j) {
      const auto p = reference(g.geometry, scaled, 0, 0, j, i);
      const double X = std::round(p->x() * 256) / 256, Y = std::round(p->y() * 256) / 256;
      const bool inside = X >= 0 && Y >= 0 && std::floor(X) <= 638 && std::floor(Y) <= 478;
      const uint8_t v = out[size_t(i) * 720 + size_t(j)];
      ASSERT_EQ(v, inside ? 200 : 7) << "column " << j << " row " << i;
      outside += !inside;
      const auto &range = lut->valid[size_t(j)];
      if (inside) {
        EXPECT_GE(i, range.first);
        EXPECT_LE(i, range.last);
      }
    }
  EXPECT_GT(outside, size_t(1000)) << "corners and top/bottom leave the image";
  /* First/last valid rows are inside themselves. */
  for (int j = 0; j < 720; ++j) {
    const auto &range = lut->valid[size_t(j)];
    ASSERT_LE(range.first, range.last);
    EXPECT_EQ(out[size_t(range.first) * 720 + size_t(j)], 200);
    EXPECT_EQ(out[size_t(range.last) * 720 + size_t(j)], 200);
  }
  EXPECT_EQ(lut->table.bytes(), lut->table.runs.size() * 12 + lut->table.inside_samples() * 6);
}

/* Analytic image f = 128 + A sin(a x + 0.3) cos(b y) + c x: bilinear output vs f at the exact
 * position. Bound: interpolation (f_xx + f_yy) / 8 (tensor-product linear interpolation, unit
 * spacing) + position quantisation |grad f| sqrt(2) / 512 + source rounding 0.5 + output
 * rounding 0.5 DN. */
TEST(PolarKernels, BilinearMatchesAnalyticImageWithinDerivedBound) {
  const double A = 90, a = 2 * M_PI / 23, b = 2 * M_PI / 31, c = 0.03;
  auto f = [&](double x, double y) { return 128 + A * std::sin(a * x + 0.3) * std::cos(b * y) + c * (x - 320); };
  std::vector<uint8_t> image(640 * 480);
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) image[size_t(y) * 640 + size_t(x)] = uint8_t(std::lround(f(x, y)));
  const double interpolation = (A * a * a + A * b * b) / 8;
  const double gradient = std::hypot(A * a + c, A * b);
  const double bound = interpolation + gradient * std::sqrt(2.0) / 512 + 0.5 + 0.5;
  PolarSettings s;
  s.camera = pirate_like_camera();
  s.rectify_phi_deg = 0.7;
  const Geometry g = resolve(s, 640, 480);
  const auto lut = build_lut(g.geometry, s, LumaLayout::Gray8, 640);
  const std::vector<uint8_t> out = run_table(lut->table, image.data(), 0);
  const CameraModel scaled = pirate_like_camera().scaled_to(640, 480);
  double worst = 0;
  for (const polarmap::Run &run : lut->table.runs) {
    if (!run.inside) continue;
    for (int k = 0; k < run.length; ++k) {
      const auto p = reference(g.geometry, scaled, 0.7, 0, run.column + k, run.row);
      worst = std::max(worst, std::abs(out[size_t(run.row) * 720 + size_t(run.column + k)] -
                                       f(p->x(), p->y())));
    }
  }
  std::printf("[ figures ] analytic image: max |bilinear - f| = %.3f DN, bound %.3f DN\n", worst, bound);
  EXPECT_LE(worst, bound);
  EXPECT_LT(bound, 2.5) << "the bound itself is tight enough to mean something";
}

/* The same luma in GRAY8 (padded stride), YUY2, UYVY (odd width) gives bit-identical output;
 * GRAY16 = 257 x GRAY8 gives the exact 16-bit rounding of the same weighted sum. */
TEST(PolarKernels, EveryLayoutBitIdenticalOddSizesAndStrides) {
  const int w = 161, h = 121;
  const Frames f = make_frames(w, h, 42);
  for (Interpolation mode : {Interpolation::Bilinear, Interpolation::Nearest}) {
    PolarSettings s;
    s.interpolation = mode;
    s.angles = 509;
    s.center_x = 80.3;
    s.center_y = 59.9;
    const Geometry g = resolve(s, w, h);
    const auto lut = build_lut(g.geometry, s, LumaLayout::Gray8, size_t(w));
    const std::vector<uint8_t> tight = run_table(lut->table, f.luma.data(), 3);
    const auto gray = lut->table.relayout(LumaLayout::Gray8, f.gray_stride);
    const auto yuy2 = lut->table.relayout(LumaLayout::Yuy2, f.packed_stride);
    const auto uyvy = lut->table.relayout(LumaLayout::Uyvy, f.packed_stride);
    const auto gray16 = lut->table.relayout(LumaLayout::Gray16, f.gray16_stride);
    EXPECT_EQ(run_table(gray, f.gray.data(), 3), tight);
    EXPECT_EQ(run_table(yuy2, f.yuy2.data(), 3), tight);
    EXPECT_EQ(run_table(uyvy, f.uyvy.data(), 3), tight);
    /* A table built directly for YUY2 equals the relayout. */
    const auto direct = build_lut(g.geometry, s, LumaLayout::Yuy2, f.packed_stride);
    EXPECT_EQ(direct->table.offset, yuy2.offset);
    const std::vector<uint8_t> wide = run_table(gray16, f.gray16.data(), 3 * 257);
    size_t e = 0;
    for (const polarmap::Run &run : gray16.runs)
      for (int k = 0; k < run.length; ++k) {
        const size_t idx = size_t(run.row) * size_t(g.geometry.out_width) + size_t(run.column + k);
        uint16_t v16;
        std::memcpy(&v16, &wide[2 * idx], 2);
        if (!run.inside || mode == Interpolation::Nearest) {
          ASSERT_EQ(v16, 257 * tight[idx]);
          continue;
        }
        /* Exact weighted sum of the 4 samples, rounded at 8 and at 16 bits. */
        const size_t entry = run.first + size_t(k);
        const Eigen::Vector2d p = effective_position(lut->table, entry);
        const int x0 = int(p.x()), y0 = int(p.y());
        const int wx = lut->table.fx[entry], wy = lut->table.fy[entry];
        auto L = [&](int x, int y) { return int(f.luma[size_t(y) * size_t(w) + size_t(x)]); };
        /* int64_t, not long: 257 * sum reaches 2^32 and long is 32 bits on armhf */
        const int64_t sum = int64_t((L(x0, y0) * (256 - wx) + L(x0 + 1, y0) * wx)) * (256 - wy) +
                            int64_t((L(x0, y0 + 1) * (256 - wx) + L(x0 + 1, y0 + 1) * wx)) * wy;
        ASSERT_EQ(tight[idx], (sum + 32768) >> 16);
        ASSERT_EQ(v16, (257 * sum + 32768) >> 16);
        ++e;
      }
    if (mode == Interpolation::Bilinear) {
      EXPECT_GT(e, size_t(20000));
    }
  }
}

TEST(PolarKernels, SimdPathEqualsPortable) {
  const Frames f = make_frames(640, 480, 7);
  PolarSettings s;
  s.camera = pirate_like_camera();
  const Geometry g = resolve(s, 640, 480);
  for (LumaLayout luma : {LumaLayout::Gray8, LumaLayout::Yuy2, LumaLayout::Uyvy, LumaLayout::Gray16}) {
    const size_t stride = luma == LumaLayout::Gray8 ? f.gray_stride
                          : luma == LumaLayout::Gray16 ? f.gray16_stride : f.packed_stride;
    const uint8_t *plane = luma == LumaLayout::Gray8 ? f.gray.data()
                           : luma == LumaLayout::Yuy2 ? f.yuy2.data()
                           : luma == LumaLayout::Uyvy ? f.uyvy.data() : f.gray16.data();
    const auto lut = build_lut(g.geometry, s, luma, stride);
    select_kernels(KernelChoice::Portable);
    const std::vector<uint8_t> portable = run_table(lut->table, plane, 0);
    for (KernelChoice choice : {KernelChoice::Auto, KernelChoice::Avx2, KernelChoice::Avx2Gather}) {
      select_kernels(choice);
      EXPECT_EQ(run_table(lut->table, plane, 0), portable) << "path " << kernel_path();
    }
    select_kernels(KernelChoice::Auto);
  }
  std::printf("[ figures ] kernel path on this CPU: %s\n", kernel_path());
}

/* The last image row/column: loads must stay inside a plane that ends exactly at the image
 * (no padding after the last row): copy the plane to the end of an exactly sized heap block
 * (ASan reports any read past it). */
TEST(PolarKernels, NoReadPastTheLastSample) {
  for (LumaLayout luma : {LumaLayout::Gray8, LumaLayout::Yuy2, LumaLayout::Uyvy, LumaLayout::Gray16}) {
    const int w = 33, h = 17;
    const size_t stride = size_t(w * luma_step(luma));
    PolarSettings s;
    s.center_x = 31.9; /* the circle reaches the last row and column */
    s.center_y = 15.9;
    s.radius_max = 2.5;
    s.radial_samples = 60;
    const Geometry g = resolve(s, w, h);
    const auto lut = build_lut(g.geometry, s, luma, stride);
    std::vector<uint8_t> plane(stride * size_t(h), 100);
    EXPECT_EQ(lut->table.source.required_bytes(), plane.size());
    const std::vector<uint8_t> out = run_table(lut->table, plane.data(), 0);
    size_t inside = 0;
    for (const polarmap::Run &r : lut->table.runs) inside += r.inside ? r.length : 0;
    EXPECT_GT(inside, size_t(1000));
  }
}

TEST(PolarKernels, ThreadSplitsAndTilesGiveTheSameImage) {
  const Frames f = make_frames(640, 480, 9);
  PolarSettings s;
  s.camera = pirate_like_camera();
  const Geometry g = resolve(s, 640, 480);
  const auto rows = build_lut(g.geometry, s, LumaLayout::Gray8, f.gray_stride);
  const std::vector<uint8_t> reference_out = run_table(rows->table, f.gray.data(), 1);
  for (int parts : {2, 3, 4, 7}) {
    const auto bounds = rows->table.split(parts);
    ASSERT_EQ(bounds.size(), size_t(parts) + 1);
    EXPECT_EQ(bounds.front(), 0u);
    EXPECT_EQ(bounds.back(), rows->table.runs.size());
    std::vector<uint8_t> out(reference_out.size(), 0xEE);
    for (int k = parts - 1; k >= 0; --k)
      remap(rows->table, f.gray.data(), out.data(), 720, 1, bounds[size_t(k)], bounds[size_t(k) + 1]);
    EXPECT_EQ(out, reference_out) << parts << " parts";
  }
  s.tile_angles = 32;
  const auto tiles = build_lut(g.geometry, s, LumaLayout::Gray8, f.gray_stride);
  EXPECT_EQ(run_table(tiles->table, f.gray.data(), 1), reference_out);
  /* Building with threads gives the same table. */
  s.tile_angles = 0;
  const auto threaded = build_lut(g.geometry, s, LumaLayout::Gray8, f.gray_stride, 3);
  EXPECT_EQ(threaded->table.offset, rows->table.offset);
  EXPECT_EQ(threaded->table.fx, rows->table.fx);
}

/* A sharp ring of radius R (Gaussian cross-section, sigma 1.0 px in the undistorted image)
 * rendered through the lens: in the unwrapped image it must be on row (R - r0) / step in every
 * column, measured by an intensity-weighted centroid over +-4 rows. */
TEST(PolarKernels, SyntheticRingLandsOnPredictedRow) {
  const CameraModel scaled = pirate_like_camera().scaled_to(640, 480);
  const double R = 172.3, sigma = 1.0; /* 002: ring at r = 172 px */
  std::vector<uint16_t> image16(640 * 480);
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x) {
      const auto n = scaled.pixel_to_normalized({double(x), double(y)});
      const double ux = scaled.fx * n->x(), uy = scaled.fy * n->y(); /* from the centre */
      const double d = std::hypot(ux, uy) - R;
      image16[size_t(y) * 640 + size_t(x)] = uint16_t(std::lround(4000 + 60000 * std::exp(-0.5 * d * d / (sigma * sigma))));
    }
  PolarSettings s;
  s.camera = pirate_like_camera();
  s.radius_min = 140;
  s.radius_max = 204;
  s.radial_samples = 129; /* 0.5 px rows */
  const Geometry g = resolve(s, 640, 480);
  const auto lut = build_lut(g.geometry, s, LumaLayout::Gray16, 1280);
  std::vector<uint8_t> out8 = run_table(lut->table, reinterpret_cast<const uint8_t *>(image16.data()), 0);
  const double predicted = (R - 140) / g.geometry.info.grid.radius_step;
  double worst = 0;
  int columns = 0;
  for (int j = 0; j < 720; ++j) {
    const auto &range = lut->valid[size_t(j)];
    const int centre = int(std::lround(predicted));
    if (range.first > centre - 8 || range.last < centre + 8) continue; /* ring leaves the image */
    double sw = 0, swi = 0;
    for (int i = centre - 8; i <= centre + 8; ++i) {
      uint16_t v;
      std::memcpy(&v, &out8[2 * (size_t(i) * 720 + size_t(j))], 2);
      const double wv = std::max(0.0, double(v) - 4000);
      sw += wv;
      swi += wv * i;
    }
    worst = std::max(worst, std::abs(swi / sw - predicted) * g.geometry.info.grid.radius_step);
    ++columns;
  }
  std::printf("[ figures ] synthetic ring r = %.1f px: max centroid error %.4f px over %d columns\n", R, worst, columns);
  EXPECT_GT(columns, 600);
  EXPECT_LE(worst, 0.05);
}
