// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* polarmap geometry and LUT builder (see polar_lut.h for the chain). */
#include "polar_lut.h"

#include <laser3d/core/numeric.h>
#include <laser3d/geometry/cone_model.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <thread>

namespace polarmap {

namespace {

using laser3d::kDeg;

constexpr int kMaxOutputSide = 16384;

std::string format(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char *fmt, ...) {
  char buf[512];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  return buf;
}

void set_why(std::string *why, std::string text) {
  if (why) *why = std::move(text);
}

/* Source pixel -> undistorted, rectified pixel (the inverse chain), for the image border. */
std::optional<Eigen::Vector2d> to_output_plane(const PolarGeometry &g, const Eigen::Vector2d &p) {
  if (!g.camera) return p;
  const laser3d::CameraModel &cam = *g.camera;
  const auto n = cam.pixel_to_normalized(p);
  if (!n) return std::nullopt;
  const Eigen::Vector3d d = g.rectify * Eigen::Vector3d(n->x(), n->y(), 1.0);
  if (!(d.z() > 1e-12)) return std::nullopt;
  return Eigen::Vector2d(cam.fx * d.x() / d.z() + cam.cx, cam.fy * d.y() / d.z() + cam.cy);
}

double farthest_border_pixel(const PolarGeometry &g, const Eigen::Vector2d &center) {
  double best = 0;
  auto visit = [&](double x, double y) {
    if (const auto u = to_output_plane(g, {x, y})) best = std::max(best, (*u - center).norm());
  };
  const int w = g.src_width, h = g.src_height;
  for (int x = 0; x < w; ++x) {
    visit(x, 0);
    visit(x, h - 1);
  }
  for (int y = 1; y + 1 < h; ++y) {
    visit(0, y);
    visit(w - 1, y);
  }
  return best;
}

struct Sample {
  uint32_t offset;
  uint8_t fx, fy;
  bool inside;
};

}  // namespace

bool PolarGeometry::same_output(const PolarGeometry &o) const {
  const auto &a = info, &b = o.info;
  const bool same_k = a.intrinsics.has_value() == b.intrinsics.has_value() &&
                      (!a.intrinsics || (a.intrinsics->fx == b.intrinsics->fx &&
                                         a.intrinsics->fy == b.intrinsics->fy &&
                                         a.intrinsics->cx == b.intrinsics->cx &&
                                         a.intrinsics->cy == b.intrinsics->cy));
  return out_width == o.out_width && out_height == o.out_height &&
         a.grid.center_x == b.grid.center_x && a.grid.center_y == b.grid.center_y &&
         a.grid.radius_start == b.grid.radius_start && a.grid.radius_step == b.grid.radius_step &&
         a.grid.angle_start_deg == b.grid.angle_start_deg &&
         a.grid.angle_step_deg == b.grid.angle_step_deg && a.undistorted == b.undistorted &&
         same_k && a.rectify_phi_deg == b.rectify_phi_deg &&
         a.rectify_omega_deg == b.rectify_omega_deg;
}

static std::optional<PolarGeometry> resolve_radii(PolarGeometry g, const PolarSettings &s,
                                                  std::string *why);

std::optional<PolarGeometry> resolve_geometry(const PolarSettings &s, int src_width,
                                              int src_height, std::string *why) {
  PolarGeometry g;
  g.src_width = src_width;
  g.src_height = src_height;
  if (src_width < 2 || src_height < 2) {
    set_why(why, format("the source image must be at least 2x2 pixels, got %dx%d", src_width,
                        src_height));
    return std::nullopt;
  }
  if (s.camera) g.camera = s.camera->scaled_to(src_width, src_height);
  if ((s.rectify_phi_deg != 0 || s.rectify_omega_deg != 0) && !g.camera) {
    set_why(why,
            "rectify-phi/rectify-omega need a camera-file: the rotation acts on viewing rays, "
            "which need the focal length and principal point");
    return std::nullopt;
  }
  laser3d::ConeSensor rotation; /* only its R_c^p = R_y(omega) R_x(phi) is used */
  rotation.phi_deg = s.rectify_phi_deg;
  rotation.omega_deg = s.rectify_omega_deg;
  g.rectify = rotation.rotation();

  laser3d::PolarGrid &grid = g.info.grid;
  const double auto_cx = g.camera ? g.camera->cx : 0.5 * (src_width - 1);
  const double auto_cy = g.camera ? g.camera->cy : 0.5 * (src_height - 1);
  grid.center_x = s.center_x >= 0 ? s.center_x : auto_cx;
  grid.center_y = s.center_y >= 0 ? s.center_y : auto_cy;
  g.max_radius = farthest_border_pixel(g, {grid.center_x, grid.center_y});

  /* The band fills the radii left on auto; explicit radius-min / radius-max / radius-step /
   * radial-samples always win (docs/elements/polarmap.md, "The band from the sensor"). */
  PolarSettings r = s;
  if (s.sensor) {
    g.band = band_from_sensor(g, s, why);
    if (!g.band) return std::nullopt;
    if (r.radius_min < 0) r.radius_min = g.band->radius_min_px;
    if (r.radius_max < 0) r.radius_max = std::max(g.band->radius_max_px, r.radius_min);
    if (r.radial_samples <= 0 && r.radius_step <= 0) r.radius_step = 1;
  }
  return resolve_radii(g, r, why);
}

/* The radius of the undistorted image beyond which one of its pixels spans less than
 * 1 / kMaxBandMagnification source pixels radially, in the direction that reaches farthest
 * (a fisheye's undistorted plane grows as tan(theta): without a bound its corners are thousands
 * of px out, and rows there resample the same few source pixels). */
static double magnification_limit(const PolarGeometry &g, const Eigen::Vector2d &c) {
  double limit = 0;
  for (int d = 0; d < 16; ++d) {
    const Eigen::Vector2d e(std::cos(d * M_PI / 8), std::sin(d * M_PI / 8));
    double r = 1;
    for (; r < g.max_radius; r += 1) {
      const auto a = source_of_output_pixel(g, c + (r - 0.5) * e),
                 b = source_of_output_pixel(g, c + (r + 0.5) * e);
      if (!a || !b || (*b - *a).norm() * kMaxBandMagnification < 1) break;
    }
    limit = std::max(limit, r);
  }
  return limit;
}

std::optional<Band> band_from_sensor(const PolarGeometry &g, const PolarSettings &s,
                                     std::string *why) {
  if (!g.camera) {
    set_why(why, "sensor-file needs camera-file: the band's radii (f tan(alpha) and the pipes' "
                 "rings) are in px of the undistorted image");
    return std::nullopt;
  }
  const laser3d::Intrinsics k{g.camera->fx, g.camera->fy, g.camera->cx, g.camera->cy};
  const Eigen::Vector2d c(g.info.grid.center_x, g.info.grid.center_y);
  const auto radii = [&](double wall_mm) {
    return laser3d::ring_image_radii(*s.sensor, k, g.rectify, c, wall_mm);
  };
  Band band;
  band.vanishing_min_px = radii(HUGE_VAL).min_px;
  const double inner =
      s.pipe_diameter_max_mm > 0 ? radii(0.5 * s.pipe_diameter_max_mm).min_px : band.vanishing_min_px;
  band.radius_min_px = std::max(0.0, std::max(inner, band.vanishing_min_px) - kBandMarginPx);
  band.radius_max_px = std::min(g.max_radius, magnification_limit(g, c));
  if (s.pipe_diameter_min_mm > 0)
    band.radius_max_px = std::min(g.max_radius, radii(0.5 * s.pipe_diameter_min_mm).max_px + kBandMarginPx);
  if (!(band.radius_max_px > band.radius_min_px + 1)) {
    set_why(why, format("the sensor (sensor-file) sees no ring of pipe-diameter-min %.1f .. "
                        "pipe-diameter-max %.1f mm in this image: the band would be %.2f .. %.2f px "
                        "(the vanishing ring f tan(alpha) is at %.2f px, the farthest source pixel "
                        "at %.2f px)",
                        s.pipe_diameter_min_mm, s.pipe_diameter_max_mm, band.radius_min_px,
                        band.radius_max_px, band.vanishing_min_px, g.max_radius));
    return std::nullopt;
  }
  return band;
}

static std::optional<PolarGeometry> resolve_radii(PolarGeometry g, const PolarSettings &s,
                                                  std::string *why) {
  const int src_width = g.src_width, src_height = g.src_height;
  laser3d::PolarGrid &grid = g.info.grid;
  const double rmin = std::max(0.0, s.radius_min);
  int rows = s.radial_samples > 0 ? s.radial_samples : 256;
  double step = 1;
  if (s.radius_max >= 0 && s.radius_max < rmin) {
    set_why(why, format("radius-max %.2f px is smaller than radius-min %.2f px", s.radius_max, rmin));
    return std::nullopt;
  }
  if (s.radius_max >= 0 && s.radius_step > 0) {
    const double n = std::floor((s.radius_max - rmin) / s.radius_step + 1e-9) + 1;
    if (n > kMaxOutputSide) {
      set_why(why, format("radius-min %.2f .. radius-max %.2f px in steps of %.4f px is %.0f "
                          "rows; at most %d are supported",
                          rmin, s.radius_max, s.radius_step, n, kMaxOutputSide));
      return std::nullopt;
    }
    rows = int(n);
    step = s.radius_step;
  } else if (s.radius_max >= 0) {
    step = rows > 1 ? (s.radius_max - rmin) / (rows - 1) : 1;
    if (!(step > 0)) step = 1; /* radius-max == radius-min: one radius repeated */
  } else if (s.radius_step > 0) {
    step = s.radius_step;
  } else {
    step = 1;
    if (rows > 1 && rmin + (rows - 1) * step > g.max_radius && g.max_radius > rmin)
      step = (g.max_radius - rmin) / (rows - 1);
  }
  const double rlast = rmin + (rows - 1) * step;
  const char *plane = g.camera ? "undistorted" : "source";
  if (rmin > g.max_radius + 1e-9) {
    set_why(why, format("radius-min %.2f px is beyond the image by %.2f px: the farthest source "
                        "pixel is %.2f px from the centre (%.2f, %.2f) of the %s %dx%d image",
                        rmin, rmin - g.max_radius, g.max_radius, grid.center_x, grid.center_y,
                        plane, src_width, src_height));
    return std::nullopt;
  }
  if (rlast > g.max_radius + 1e-9) {
    set_why(why, format("radius-max %.2f px is beyond the image by %.2f px: the maximum is %.2f "
                        "px, the farthest source pixel from the centre (%.2f, %.2f) of the %s "
                        "%dx%d image",
                        rlast, rlast - g.max_radius, g.max_radius, grid.center_x, grid.center_y,
                        plane, src_width, src_height));
    return std::nullopt;
  }
  grid.radius_start = rmin;
  grid.radius_step = step;
  grid.angle_start_deg = s.angle_start_deg;
  grid.angle_step_deg = 360.0 / std::max(1, s.angles);
  g.out_width = std::max(1, s.angles);
  g.out_height = rows;
  g.info.undistorted = g.camera.has_value();
  if (g.camera) g.info.intrinsics = laser3d::Intrinsics{g.camera->fx, g.camera->fy, g.camera->cx, g.camera->cy};
  g.info.rectify_phi_deg = s.rectify_phi_deg;
  g.info.rectify_omega_deg = s.rectify_omega_deg;
  return g;
}

std::optional<Eigen::Vector2d> source_position(const PolarGeometry &g, double column, double row) {
  const laser3d::PolarGrid &grid = g.info.grid;
  const double theta = grid.angle_deg_at(column) * kDeg, r = grid.radius_at(row);
  return source_of_output_pixel(
      g, Eigen::Vector2d(grid.center_x + r * std::cos(theta), grid.center_y + r * std::sin(theta)));
}

std::optional<Eigen::Vector2d> source_of_output_pixel(const PolarGeometry &g, const Eigen::Vector2d &u) {
  if (!g.camera) return u;
  const laser3d::CameraModel &cam = *g.camera;
  const Eigen::Vector3d ray_rectified((u.x() - cam.cx) / cam.fx, (u.y() - cam.cy) / cam.fy, 1.0);
  const Eigen::Vector3d ray = g.rectify.transpose() * ray_rectified;
  if (!(ray.z() > 1e-12)) return std::nullopt;
  return cam.normalized_to_pixel(cam.distort(Eigen::Vector2d(ray.x() / ray.z(), ray.y() / ray.z())));
}

std::shared_ptr<const PolarLut> build_lut(const PolarGeometry &g, const PolarSettings &settings,
                                          LumaLayout luma, size_t stride, int threads) {
  auto lut = std::make_shared<PolarLut>();
  lut->geometry = g;
  RemapTable &t = lut->table;
  t.source = SourceLayout{g.src_width, g.src_height, luma, stride};
  t.out_width = g.out_width;
  t.out_height = g.out_height;
  t.interpolation = settings.interpolation;
  const bool bilinear = settings.interpolation == Interpolation::Bilinear;
  const int W = g.src_width, H = g.src_height, ow = g.out_width, oh = g.out_height;
  const size_t step = size_t(luma_step(luma));
  const bool check_fold = g.camera && g.camera->has_distortion();

  /* Pass 1 (double precision, parallel over output rows): every sample's quantised position. */
  std::vector<Sample> samples(size_t(ow) * size_t(oh));
  std::vector<double> row_error(size_t(oh), 0.0);
  auto work = [&](int row_begin, int row_end) {
    for (int i = row_begin; i < row_end; ++i) {
      double worst = 0;
      for (int j = 0; j < ow; ++j) {
        Sample &s = samples[size_t(i) * size_t(ow) + size_t(j)];
        s = Sample{0, 0, 0, false};
        const auto p = source_position(g, j, i);
        if (!p || !p->allFinite() || std::abs(p->x()) > 1e7 || std::abs(p->y()) > 1e7) continue;
        long x0, y0;
        double ex, ey;
        if (bilinear) {
          const long X = std::lround(p->x() * 256.0), Y = std::lround(p->y() * 256.0);
          if (X < 0 || Y < 0) continue;
          x0 = X >> 8;
          y0 = Y >> 8;
          if (x0 > W - 2 || y0 > H - 2) continue; /* the 2x2 footprint must be inside */
          s.fx = uint8_t(X & 255);
          s.fy = uint8_t(Y & 255);
          ex = double(X) / 256.0 - p->x();
          ey = double(Y) / 256.0 - p->y();
        } else {
          x0 = long(std::floor(p->x() + 0.5));
          y0 = long(std::floor(p->y() + 0.5));
          if (x0 < 0 || y0 < 0 || x0 > W - 1 || y0 > H - 1) continue;
          ex = double(x0) - p->x();
          ey = double(y0) - p->y();
        }
        if (check_fold) {
          /* A polynomial lens model folds back far outside its calibrated field: a ray there
           * would sample a ghost of another part of the image. Keep only samples whose source
           * pixel undistorts back to the same ray. */
          const laser3d::CameraModel &cam = *g.camera;
          const auto back = to_output_plane(g, *p);
          const laser3d::PolarGrid &grid = g.info.grid;
          const double th = grid.angle_deg_at(j) * kDeg, r = grid.radius_at(i);
          const Eigen::Vector2d u(grid.center_x + r * std::cos(th), grid.center_y + r * std::sin(th));
          if (!back || (*back - u).norm() > 1e-6 * std::max(1.0, std::max(cam.fx, cam.fy))) continue;
        }
        s.offset = uint32_t(size_t(y0) * stride + size_t(x0) * step);
        s.inside = true;
        worst = std::max(worst, std::hypot(ex, ey));
      }
      row_error[size_t(i)] = worst;
    }
  };
  threads = std::clamp(threads, 1, 16);
  if (threads == 1 || oh < 2 * threads) {
    work(0, oh);
  } else {
    std::vector<std::thread> pool;
    for (int k = 0; k < threads; ++k)
      pool.emplace_back(work, oh * k / threads, oh * (k + 1) / threads);
    for (std::thread &th : pool) th.join();
  }
  lut->max_position_error = *std::max_element(row_error.begin(), row_error.end());

  /* Pass 2: runs in traversal order, table entries for inside samples only. */
  const int tile = settings.tile_angles > 0 ? std::min(settings.tile_angles, ow) : ow;
  size_t inside = 0;
  for (const Sample &s : samples) inside += s.inside;
  t.offset.reserve(inside);
  if (bilinear) {
    t.fx.reserve(inside);
    t.fy.reserve(inside);
  }
  for (int col0 = 0; col0 < ow; col0 += tile) {
    const int col1 = std::min(ow, col0 + tile);
    for (int i = 0; i < oh; ++i) {
      int j = col0;
      while (j < col1) {
        const Sample *row = &samples[size_t(i) * size_t(ow)];
        const bool in = row[j].inside;
        int k = j;
        while (k < col1 && row[k].inside == in) ++k;
        t.runs.push_back(Run{uint16_t(i), uint16_t(j), uint16_t(k - j), uint16_t(in),
                             uint32_t(t.offset.size())});
        if (in) {
          for (int c = j; c < k; ++c) {
            t.offset.push_back(row[c].offset);
            if (bilinear) {
              t.fx.push_back(row[c].fx);
              t.fy.push_back(row[c].fy);
            }
          }
        }
        j = k;
      }
    }
  }

  /* Valid rows per column (laser3d::attach_polar_valid_ranges). */
  lut->valid.assign(size_t(ow), laser3d::ColumnRange{0, -1});
  for (int i = 0; i < oh; ++i)
    for (int j = 0; j < ow; ++j)
      if (samples[size_t(i) * size_t(ow) + size_t(j)].inside) {
        laser3d::ColumnRange &r = lut->valid[size_t(j)];
        if (r.first > r.last) r.first = i;
        r.last = i;
      }
  return lut;
}

}  // namespace polarmap
