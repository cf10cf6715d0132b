// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* Synthetic laser scenes: exact stripe curves (ground truth) and the renderer.
 * Conventions and equations are in scene.h; parameters, files and structures in
 * scene_params.cpp. */
#include "scene.h"

#include <laser3d/core/numeric.h>

#include <Eigen/Dense>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <stdexcept>

namespace laser3d {

namespace {

constexpr double kTwoPi = 2 * M_PI;
/* Stripe polylines: neighbours at most this far apart in the image (the chord of a 200 px
 * ring over 0.75 px deviates from the arc by 0.0004 px). */
constexpr double kMaxSegmentPx = 0.75;
/* Neighbours of the same surface still farther apart than this when the parameter interval
 * is exhausted are a discontinuity (e.g. the first hit jumps past a dent rim). */
constexpr double kJumpPx = 3.0;
constexpr double kParamTolerance = 1e-11; /* rad: boundaries are located to this */
constexpr double kJoinMm = 1e-5;          /* boundary points closer than this are one kink */
constexpr int kMaxDepth = 48;
constexpr double kImageMarginPx = 8; /* curve points kept this far outside the image */
constexpr int kInitialSamples = 1024;

double normal_cdf(double z) { return 0.5 * std::erfc(-z * M_SQRT1_2); }

/* Average over the unit pixel square of exp(-(d + n.u)^2 / (2 sigma^2)), u uniform in the
 * square: the Gaussian stripe profile at perpendicular distance d, area-integrated exactly.
 * n.u has the density of two boxes of widths |n_x| and |n_y| convolved, so the integral is a
 * second difference of F1(x) = x Phi(x / sigma) + sigma phi(x / sigma), the antiderivative of
 * the Gaussian CDF. Evaluated at -|d| (the profile is even) to avoid cancellation. */
double pixel_gaussian(double d, double nx, double ny, double sigma) {
  double w1 = std::abs(nx), w2 = std::abs(ny);
  if (w1 < w2) std::swap(w1, w2);
  const double x = -std::abs(d);
  const double scale = sigma * std::sqrt(2 * M_PI);
  if (w2 < 1e-6)
    return scale * (normal_cdf((x + w1 / 2) / sigma) - normal_cdf((x - w1 / 2) / sigma)) / w1;
  const auto f1 = [sigma](double v) {
    const double z = v / sigma;
    return v * normal_cdf(z) + sigma * std::exp(-0.5 * z * z) / std::sqrt(2 * M_PI);
  };
  const double a = w1 / 2, b = w2 / 2;
  return scale * (f1(x + a + b) - f1(x + a - b) - f1(x - a + b) + f1(x - a - b)) / (w1 * w2);
}

/* ---- counter-based random numbers: a value depends only on (seed, frame, stream, pixel) */
inline uint32_t mix32(uint32_t x) {
  /* lowbias32 (Chris Wellons' hash-prospector): full avalanche, 32-bit multiplies only, so
   * the per-pixel loops vectorise on SSE2/AVX2 and NEON alike */
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

uint32_t stream_key(uint32_t seed, uint64_t frame, uint32_t stream) {
  return mix32(seed ^ mix32(uint32_t(frame) ^ mix32(uint32_t(frame >> 32) + 0x9e3779b9U * stream)));
}

/* Unit-variance, zero-mean, approximately Gaussian (Irwin-Hall: the sum of four uniforms,
 * truncated at +-3.46 sigma) from two hashes. */
inline float gaussian_from(uint32_t key, uint32_t index) {
  const uint32_t h1 = mix32(key + 2 * index), h2 = mix32(key + 2 * index + 1);
  const float sum = float(h1 & 0xffffu) + float(h1 >> 16) + float(h2 & 0xffffu) + float(h2 >> 16);
  /* (sum + 2) / 65536 - 2 has mean 0 and variance 1/3 */
  return ((sum + 2.0f) * (1.0f / 65536.0f) - 2.0f) * 1.7320508f;
}

struct Box2 {
  int x0, y0, x1, y1; /* inclusive; empty when x0 > x1 */
  bool empty() const { return x0 > x1 || y0 > y1; }
  void unite(const Box2 &o) {
    if (o.empty()) return;
    if (empty()) {
      *this = o;
      return;
    }
    x0 = std::min(x0, o.x0);
    y0 = std::min(y0, o.y0);
    x1 = std::max(x1, o.x1);
    y1 = std::max(y1, o.y1);
  }
};

/* Convex polygon clipping (Sutherland-Hodgman) against one axis-aligned half plane. */
struct Polygon {
  double p[12][2] = {};
  int n = 0;
  double area() const {
    double a = 0;
    for (int i = 0; i < n; ++i) {
      const double *u = p[i], *v = p[(i + 1) % n];
      a += u[0] * v[1] - v[0] * u[1];
    }
    return 0.5 * std::abs(a);
  }
};

Polygon clip(const Polygon &in, int axis, double bound, bool keep_above) {
  Polygon out;
  for (int i = 0; i < in.n; ++i) {
    const double *u = in.p[i], *v = in.p[(i + 1) % in.n];
    const bool uin = keep_above ? u[axis] >= bound : u[axis] <= bound;
    const bool vin = keep_above ? v[axis] >= bound : v[axis] <= bound;
    if (uin && out.n < 12) {
      out.p[out.n][0] = u[0];
      out.p[out.n++][1] = u[1];
    }
    if (uin != vin && out.n < 12) {
      const double f = (bound - u[axis]) / (v[axis] - u[axis]);
      out.p[out.n][0] = u[0] + f * (v[0] - u[0]);
      out.p[out.n++][1] = u[1] + f * (v[1] - u[1]);
    }
  }
  return out;
}

enum class Seen { None, Visible, Hidden };

struct Sample {
  Seen seen = Seen::None;
  int state = 0; /* surface id: different states are never interpolated across */
  StripePoint point;
};

/* Collects samples into visible and hidden polylines. */
class CurveBuilder {
 public:
  void add(const Sample &s) {
    if (s.seen == Seen::None) {
      close();
      return;
    }
    if (s.seen != kind_) {
      close();
      kind_ = s.seen;
      current_started_at_first_ = samples_ == 0;
    }
    current_.points.push_back(s.point);
    ++samples_;
  }
  void add_first(const Sample &s) {
    samples_ = 0;
    add(s);
    if (s.seen == Seen::None) samples_ = 1;
  }
  void brk() { close(); }
  /* Ends the sampling; for a closed parameter range the curve running through the end joins
   * the one that began at the start. */
  void finish(bool closed_range, std::vector<StripeCurve> *visible,
              std::vector<StripeCurve> *hidden) {
    if (closed_range && kind_ != Seen::None && !current_.points.empty()) {
      std::vector<StripeCurve> &list = kind_ == Seen::Visible ? visible_ : hidden_;
      const bool first_is_open = !list.empty() && first_started_at_first_[kind_ == Seen::Visible];
      current_.points.pop_back(); /* the sample at start + 2 pi repeats the first one */
      if (current_started_at_first_) {
        current_.closed = true; /* never broken: a full ring */
        list.insert(list.begin(), std::move(current_));
      } else if (first_is_open) {
        StripeCurve &first = list.front();
        current_.points.insert(current_.points.end(), first.points.begin(), first.points.end());
        first = std::move(current_);
      } else {
        list.push_back(std::move(current_));
      }
      current_ = StripeCurve{};
      kind_ = Seen::None;
    }
    close();
    for (auto *out : {visible, hidden}) {
      std::vector<StripeCurve> &list = out == visible ? visible_ : hidden_;
      for (StripeCurve &c : list)
        if (c.points.size() >= 2) out->push_back(std::move(c));
    }
  }

 private:
  void close() {
    if (kind_ != Seen::None && !current_.points.empty()) {
      std::vector<StripeCurve> &list = kind_ == Seen::Visible ? visible_ : hidden_;
      if (list.empty()) first_started_at_first_[kind_ == Seen::Visible] = current_started_at_first_;
      list.push_back(std::move(current_));
    }
    current_ = StripeCurve{};
    kind_ = Seen::None;
    current_started_at_first_ = false;
  }
  std::vector<StripeCurve> visible_, hidden_;
  StripeCurve current_;
  Seen kind_ = Seen::None;
  bool current_started_at_first_ = false;
  bool first_started_at_first_[2] = {false, false};
  size_t samples_ = 0;
};

/* Adaptive sampling of a one-parameter family of lit points (cone angle, fan angle): uniform
 * start, then bisection until neighbours are <= kMaxSegmentPx apart in the image, and down to
 * kParamTolerance wherever the surface, the visibility or the validity changes, so curves end
 * exactly at edges, shadows, occlusions and the image border. */
template <class Eval>
class CurveSampler {
 public:
  CurveSampler(const Eval &eval, CurveBuilder *builder) : eval_(eval), out_(builder) {}

  void run(double p0, double p1, int n0, bool closed) {
    Sample a = eval_(p0);
    out_->add_first(a);
    double pa = p0;
    for (int i = 1; i <= n0; ++i) {
      const double pb = i == n0 ? p1 : p0 + (p1 - p0) * i / n0;
      Sample b = eval_(pb);
      refine(pa, a, pb, b, 0);
      a = std::move(b);
      pa = pb;
    }
    (void)closed;
  }

 private:
  void refine(double pa, const Sample &a, double pb, const Sample &b, int depth) {
    const bool same = a.seen == b.seen && a.state == b.state;
    const bool exhausted = depth >= kMaxDepth || pb - pa < kParamTolerance;
    if (same) {
      if (a.seen == Seen::None) {
        out_->add(b);
        return;
      }
      const double gap = (b.point.pixel - a.point.pixel).norm();
      if (gap <= kMaxSegmentPx) {
        out_->add(b);
        return;
      }
      if (exhausted) {
        if (gap > kJumpPx) out_->brk();
        out_->add(b);
        return;
      }
    } else if (exhausted) {
      const bool kink = a.seen == b.seen && a.seen != Seen::None &&
                        (a.point.camera_point - b.point.camera_point).norm() < kJoinMm;
      if (!kink) out_->brk();
      out_->add(b);
      return;
    }
    const double pm = 0.5 * (pa + pb);
    const Sample m = eval_(pm);
    refine(pa, a, pm, m, depth + 1);
    refine(pm, m, pb, b, depth + 1);
  }

  const Eval &eval_;
  CurveBuilder *out_;
};

template <class Eval>
void sample_curves(double p0, double p1, bool closed, const Eval &eval,
                   std::vector<StripeCurve> *visible, std::vector<StripeCurve> *hidden) {
  CurveBuilder builder;
  CurveSampler<Eval> sampler(eval, &builder);
  sampler.run(p0, p1, kInitialSamples, closed);
  builder.finish(closed, visible, hidden);
}

/* ---- ray / solid intervals (conveyor objects). Faces: box 0..5 (axis * 2 + max side),
 * bottle side 10, top 11, bottom 12, bud k 20 + k. */
struct Interval {
  double enter, leave;
  int face;
};

bool box_interval(const Eigen::Vector3d &o, const Eigen::Vector3d &d, const Eigen::Vector3d &lo,
                  const Eigen::Vector3d &hi, Interval *out) {
  double t0 = -std::numeric_limits<double>::infinity(), t1 = -t0;
  int face = 0;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < 1e-300) {
      if (o[k] < lo[k] || o[k] > hi[k]) return false;
      continue;
    }
    double a = (lo[k] - o[k]) / d[k], b = (hi[k] - o[k]) / d[k];
    int fa = 2 * k, fb = 2 * k + 1;
    if (a > b) {
      std::swap(a, b);
      std::swap(fa, fb);
    }
    if (a > t0) {
      t0 = a;
      face = fa;
    }
    t1 = std::min(t1, b);
  }
  if (!(t0 <= t1)) return false;
  *out = {t0, t1, face};
  return true;
}

bool cylinder_interval(const Eigen::Vector3d &o, const Eigen::Vector3d &d, double cx, double cy,
                       double radius, double height, Interval *out) {
  const double ox = o.x() - cx, oy = o.y() - cy;
  const double a = d.x() * d.x() + d.y() * d.y();
  const double b = ox * d.x() + oy * d.y();
  const double c = ox * ox + oy * oy - radius * radius;
  double s0, s1;
  if (a < 1e-300) {
    if (c > 0) return false;
    s0 = -std::numeric_limits<double>::infinity();
    s1 = -s0;
  } else {
    const double disc = b * b - a * c;
    if (disc < 0) return false;
    const double q = std::sqrt(disc);
    s0 = (-b - q) / a;
    s1 = (-b + q) / a;
  }
  double z0, z1;
  int f0 = 12, f1 = 11;
  if (std::abs(d.z()) < 1e-300) {
    if (o.z() < 0 || o.z() > height) return false;
    z0 = -std::numeric_limits<double>::infinity();
    z1 = -z0;
  } else {
    z0 = -o.z() / d.z();
    z1 = (height - o.z()) / d.z();
    if (z0 > z1) {
      std::swap(z0, z1);
      std::swap(f0, f1);
    }
  }
  const double enter = std::max(s0, z0), leave = std::min(s1, z1);
  if (!(enter <= leave)) return false;
  *out = {enter, leave, s0 >= z0 ? 10 : f0};
  return true;
}

bool ellipsoid_interval(const Eigen::Vector3d &o, const Eigen::Vector3d &d,
                        const Eigen::Vector3d &centre, const Eigen::Vector3d &semi, int face,
                        Interval *out) {
  const Eigen::Vector3d oo = (o - centre).cwiseQuotient(semi), dd = d.cwiseQuotient(semi);
  const double a = dd.squaredNorm(), b = oo.dot(dd), c = oo.squaredNorm() - 1;
  const double disc = b * b - a * c;
  if (!(a > 0) || disc < 0) return false;
  const double q = std::sqrt(disc);
  *out = {(-b - q) / a, (-b + q) / a, face};
  return true;
}

/* An object placed at a time: its centre moved by speed * t and its yaw's cos/sin, computed
 * once per frame rather than per ray. */
struct Placed {
  const ConveyorObject *obj;
  double cx, cy, cos_yaw, sin_yaw;
};

std::vector<Placed> place(const std::vector<ConveyorObject> &objects, double dy) {
  std::vector<Placed> out;
  for (const ConveyorObject &o : objects)
    out.push_back({&o, o.x_mm, o.y_mm + dy, std::cos(o.yaw_deg * kDeg), std::sin(o.yaw_deg * kDeg)});
  return out;
}

/* Calls fn(Interval) for every convex part of the object (box; bottle cylinder and buds). */
template <class Fn>
void for_each_part(const Placed &placed, const Eigen::Vector3d &o, const Eigen::Vector3d &d,
                   Fn &&fn) {
  Interval iv;
  const ConveyorObject &obj = *placed.obj;
  const double cx = placed.cx, cy = placed.cy;
  if (obj.type == ObjectType::Bottle) {
    if (cylinder_interval(o, d, cx, cy, obj.radius_mm, obj.height_mm, &iv)) fn(iv);
    for (size_t k = 0; k < obj.buds.size(); ++k) {
      const Bud &b = obj.buds[k];
      if (ellipsoid_interval(o, d, {cx + b.dx_mm, cy + b.dy_mm, obj.height_mm},
                             {b.radius_mm, b.radius_mm, b.height_mm}, 20 + int(k), &iv))
        fn(iv);
    }
    return;
  }
  /* box frame: rotate by -yaw about the object's vertical axis */
  const double c = placed.cos_yaw, s = placed.sin_yaw;
  const Eigen::Vector3d rel = o - Eigen::Vector3d(cx, cy, 0);
  const Eigen::Vector3d lo(c * rel.x() + s * rel.y(), -s * rel.x() + c * rel.y(), rel.z());
  const Eigen::Vector3d ld(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  if (box_interval(lo, ld, {-obj.width_mm / 2, -obj.length_mm / 2, 0},
                   {obj.width_mm / 2, obj.length_mm / 2, obj.height_mm}, &iv))
    fn(iv);
}

}  // namespace

/* ------------------------------------------------------------------------------------------ */

struct Scene::Impl {
  /* What differs between scene kinds: one class per kind, chosen once in init() */
  struct Geometry;
  struct PipeGeometry;
  struct ConveyorGeometry;
  struct PlaneGeometry;

  SceneParams params;
  std::unique_ptr<const Geometry> geometry;
  CameraModel camera; /* scaled to the output */
  int width = 0, height = 0;
  double ideal_radius_limit2 = 0; /* squared normalised radius where projection is trusted */

  /* pipe */
  Eigen::Matrix3d pipe_rotation = Eigen::Matrix3d::Identity(); /* pipe -> camera */
  Eigen::Vector3d pipe_origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d pipe_axis = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d apex = Eigen::Vector3d::Zero(); /* params.cone.apex(), once */
  double ellipse_a = 0, ellipse_b = 0, wall_min = 0, wall_max = 0;

  /* conveyor rig (conveyor, plane lit by the line) */
  Eigen::Isometry3d world_to_camera = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d camera_to_world = Eigen::Isometry3d::Identity();

  /* normalised ideal coordinates of every pixel corner (c - 0.5, r - 0.5), (W+1) x (H+1);
   * NaN where the lens model does not invert. For per-pixel albedo (conveyor, plane). */
  mutable std::vector<Eigen::Vector2d> corner_rays; /* built once, on first use */
  mutable std::once_flag corner_rays_once;
  const std::vector<Eigen::Vector2d> &pixel_corner_rays() const;
  Eigen::Vector2d centre_ray(int c, int r) const {
    const size_t stride = size_t(width + 1), i = size_t(r) * stride + size_t(c);
    return 0.25 * (corner_rays[i] + corner_rays[i + 1] + corner_rays[i + stride] +
                   corner_rays[i + stride + 1]);
  }
  /* The pixel-integrated stripe profile pixel_gaussian(d, n) tabulated for this sigma. */
  struct ProfileTable {
    double sigma = 0, cutoff = 0;
    int d_steps = 0;
    std::vector<float> values; /* (kRatioSteps + 1) x (d_steps + 1) */
    static constexpr int kPerPx = 64, kRatioSteps = 32;
    void build(double sigma, double cutoff);
    float at(double d, double nx, double ny) const;
  };
  ProfileTable profile;

  void init();
  std::optional<Eigen::Vector2d> project_ideal(const Eigen::Vector3d &p,
                                               Eigen::Vector2d *ideal_pixel) const;
  bool fill_projection(StripePoint *sp) const;

  /* pipe */
  double wall_radius(double phi, double s) const;
  std::optional<double> wall_hit(const Eigen::Vector3d &origin, const Eigen::Vector3d &dir,
                                 double time_s) const;
  std::optional<StripePoint> pipe_point(double theta, double time_s) const;

  /* conveyor */
  struct Hit {
    double t;
    int object, face;
  };
  static std::optional<Hit> first_hit(const Eigen::Vector3d &o, const Eigen::Vector3d &d,
                                      const std::vector<Placed> &objects);
  static bool blocked(const Eigen::Vector3d &from, const Eigen::Vector3d &to,
                      const std::vector<Placed> &objects);
  Sample conveyor_sample(double fan, const std::vector<Placed> &objects) const;

  /* plane */
  double board_albedo(double bx, double by) const;
  /* The lines where the board albedo changes (sorted x and y breaks, board coordinates). */
  struct BoardGrid {
    std::vector<double> xs, ys;
    std::vector<double> cell_albedo; /* (xs.size() + 1) x (ys.size() + 1), x fastest */
    int32_t cell_of(const Eigen::Vector2d &p) const {
      const size_t ix = size_t(std::upper_bound(xs.begin(), xs.end(), p.x()) - xs.begin());
      const size_t iy = size_t(std::upper_bound(ys.begin(), ys.end(), p.y()) - ys.begin());
      return int32_t(iy * (xs.size() + 1) + ix);
    }
    double coverage(const Eigen::Vector2d quad[4], const Impl &scene) const;
  };
  BoardGrid board_grid() const;
  Sample plane_sample(const Eigen::Vector3d &origin, const Eigen::Vector3d &dir, double theta,
                      const Eigen::Isometry3d &board_to_camera) const;

  FrameTruth truth(uint64_t frame, double time_s) const;
  void spot(FrameTruth *truth, const Eigen::Isometry3d *board_to_camera, double time_s) const;
  Box2 object_image_box(const ConveyorObject &obj, double dy) const;
  void render(uint64_t frame, double time_s, float *luma, size_t stride, FrameTruth *truth) const;
};

void Scene::Impl::init() {
  const SceneParams &p = params;
  /* the calibrated camera scaled to the output (exactly unchanged at its own size) */
  camera = (p.camera.width == width && p.camera.height == height)
               ? p.camera
               : p.camera.scaled_to(width, height);

  /* Projection is trusted up to the normalised radius where the lens model folds over
   * (beyond it a far point could map back into the image) and a little past the image
   * corners. */
  double fold = 4.0;
  if (camera.lens == LensModel::Pinhole) {
    const auto &k = camera.dist;
    auto radial = [&k](double r) {
      const double r2 = r * r;
      return r * (1 + k[0] * r2 + k[1] * r2 * r2 + k[4] * r2 * r2 * r2) /
             (1 + k[5] * r2 + k[6] * r2 * r2 + k[7] * r2 * r2 * r2);
    };
    for (double r = 0.002; r < 4.0; r += 0.002)
      if (!(radial(r + 0.002) > radial(r))) {
        fold = r;
        break;
      }
  } else {
    const auto &k = camera.dist;
    for (double t = 0.002; t < 1.55; t += 0.002) {
      auto td = [&k](double th) {
        const double t2 = th * th;
        return th * (1 + k[0] * t2 + k[1] * t2 * t2 + k[2] * t2 * t2 * t2 + k[3] * t2 * t2 * t2 * t2);
      };
      if (!(td(t + 0.002) > td(t))) {
        fold = std::tan(t);
        break;
      }
      fold = std::tan(t + 0.002);
    }
  }
  double corner = 0;
  bool corners_ok = true;
  for (double u : {-0.5, width / 2.0 - 0.5, width - 0.5})
    for (double v : {-0.5, height / 2.0 - 0.5, height - 0.5}) {
      const auto n = camera.pixel_to_normalized({u, v});
      if (n) corner = std::max(corner, n->norm());
      else corners_ok = false;
    }
  const double limit = corners_ok ? std::min(0.98 * fold, 1.25 * corner) : 0.98 * fold;
  ideal_radius_limit2 = limit * limit;

  /* pipe frame (scene.h) */
  pipe_rotation = (Eigen::AngleAxisd(p.pipe.tilt_y_deg * kDeg, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(p.pipe.tilt_x_deg * kDeg, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  pipe_origin = Eigen::Vector3d(p.pipe.offset_x_mm, p.pipe.offset_y_mm, 0);
  apex = p.cone.apex();
  pipe_axis = pipe_rotation.col(2);
  ellipse_a = p.pipe.radius_mm * (1 + p.pipe.ovality / 2);
  ellipse_b = p.pipe.radius_mm * (1 - p.pipe.ovality / 2);
  /* the wall lies between these cylinders whatever the stretch and however the dents overlap */
  double dents = 0, ovality_max = p.pipe.ovality;
  for (const PipeDent &d : p.pipe_dents()) dents += std::max(0.0, d.depth_mm);
  for (const OvalStretch &o : p.pipe_run.oval_stretches) ovality_max = std::max(ovality_max, o.ovality);
  wall_min = p.pipe.radius_mm * (1 - ovality_max / 2) - dents;
  wall_max = p.pipe.radius_mm * (1 + ovality_max / 2);

  camera_to_world = p.conveyor.camera.camera_to_world();
  world_to_camera = camera_to_world.inverse();

  profile.build(p.image.stripe_sigma_px, 5 * p.image.stripe_sigma_px + 1.5);
}

const std::vector<Eigen::Vector2d> &Scene::Impl::pixel_corner_rays() const {
  std::call_once(corner_rays_once, [this] {
    corner_rays.resize(size_t(width + 1) * size_t(height + 1));
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (int r = 0; r <= height; ++r)
      for (int c = 0; c <= width; ++c) {
        const auto n = camera.pixel_to_normalized({c - 0.5, r - 0.5});
        corner_rays[size_t(r) * size_t(width + 1) + size_t(c)] =
            n && n->squaredNorm() <= 1.2 * ideal_radius_limit2 ? *n : Eigen::Vector2d(nan, nan);
      }
  });
  return corner_rays;
}

void Scene::Impl::ProfileTable::build(double s, double c) {
  sigma = s;
  cutoff = c;
  d_steps = int(std::ceil(c * kPerPx)) + 2;
  values.resize(size_t(kRatioSteps + 1) * size_t(d_steps + 1));
  for (int k = 0; k <= kRatioSteps; ++k) {
    /* |n_y| / |n_x| = k / kRatioSteps, |n| = 1 */
    const double ratio = double(k) / kRatioSteps, nx = 1 / std::hypot(1.0, ratio), ny = ratio * nx;
    for (int i = 0; i <= d_steps; ++i)
      values[size_t(k) * size_t(d_steps + 1) + size_t(i)] =
          float(pixel_gaussian(double(i) / kPerPx, nx, ny, sigma));
  }
}

/* Bilinear in |d| (1/64 px: interpolation error < 2e-5 of the peak) and in the direction; even
 * in d, so the stripe centre is not biased. */
float Scene::Impl::ProfileTable::at(double d, double nx, double ny) const {
  double a = std::abs(nx), b = std::abs(ny);
  if (a < b) std::swap(a, b);
  const double pos = std::abs(d) * kPerPx;
  if (!(pos < d_steps)) return 0.0f;
  const int i = int(pos);
  const double fi = pos - i;
  const double rpos = (a > 0 ? b / a : 0) * kRatioSteps;
  const int k = std::min(kRatioSteps - 1, int(rpos));
  const double fk = rpos - k;
  const float *row0 = &values[size_t(k) * size_t(d_steps + 1)];
  const float *row1 = row0 + (d_steps + 1);
  const double v0 = row0[i] + fi * (row0[i + 1] - row0[i]);
  const double v1 = row1[i] + fi * (row1[i + 1] - row1[i]);
  return float(v0 + fk * (v1 - v0));
}

std::optional<Eigen::Vector2d> Scene::Impl::project_ideal(const Eigen::Vector3d &p,
                                                          Eigen::Vector2d *ideal_pixel) const {
  if (!(p.z() > 1e-9)) return std::nullopt;
  const Eigen::Vector2d ideal(p.x() / p.z(), p.y() / p.z());
  if (ideal.squaredNorm() > ideal_radius_limit2) return std::nullopt;
  const Eigen::Vector2d pixel = camera.normalized_to_pixel(camera.distort(ideal));
  if (pixel.x() < -0.5 - kImageMarginPx || pixel.x() > width - 0.5 + kImageMarginPx ||
      pixel.y() < -0.5 - kImageMarginPx || pixel.y() > height - 0.5 + kImageMarginPx)
    return std::nullopt;
  if (ideal_pixel) *ideal_pixel = camera.normalized_to_pixel(ideal);
  return pixel;
}

bool Scene::Impl::fill_projection(StripePoint *sp) const {
  const auto pixel = project_ideal(sp->camera_point, &sp->ideal_pixel);
  if (!pixel) return false;
  sp->pixel = *pixel;
  return true;
}

/* ---- pipe ---------------------------------------------------------------------------------- */

double Scene::Impl::wall_radius(double phi, double s) const {
  const PipeParams &pipe = params.pipe;
  double a = ellipse_a, b = ellipse_b, angle_deg = pipe.ovality_angle_deg;
  if (!params.pipe_run.oval_stretches.empty()) {
    const double ovality = params.pipe_ovality_at(s, &angle_deg);
    a = pipe.radius_mm * (1 + ovality / 2);
    b = pipe.radius_mm * (1 - ovality / 2);
  }
  const double rel = phi - angle_deg * kDeg;
  const double c = b * std::cos(rel), d = a * std::sin(rel);
  return a * b / std::sqrt(c * c + d * d) - params.pipe_dent_depth_at(phi, s);
}

/* First crossing of the ray origin + u dir (u > 0) with the wall. The wall lies between the
 * cylinders of radius wall_min and wall_max: before the ray reaches wall_min it is inside,
 * after wall_max outside; the first sign change of F(u) = rho(u) - r_wall(phi(u), s(u)) in
 * between is bracketed on a grid and polished by Newton kept inside the bracket. */
std::optional<double> Scene::Impl::wall_hit(const Eigen::Vector3d &origin,
                                            const Eigen::Vector3d &dir, double time_s) const {
  const Eigen::Vector3d q0 = pipe_rotation.transpose() * (origin - pipe_origin);
  const Eigen::Vector3d w = pipe_rotation.transpose() * dir;
  const double s0 = pipe_axis.dot(origin) + params.speed_mm_s * time_s, ds = pipe_axis.dot(dir);
  const double a2 = w.x() * w.x() + w.y() * w.y();
  if (a2 < 1e-20) return std::nullopt; /* parallel to the pipe: never meets the wall */
  const double b2 = q0.x() * w.x() + q0.y() * w.y();
  const double c2 = q0.x() * q0.x() + q0.y() * q0.y();
  if (c2 >= wall_min * wall_min) return std::nullopt; /* starts outside */
  auto radius_root = [&](double r) {
    const double disc = b2 * b2 - a2 * (c2 - r * r);
    return (-b2 + std::sqrt(std::max(disc, 0.0))) / a2;
  };
  auto f = [&](double u) {
    const double x = q0.x() + u * w.x(), y = q0.y() + u * w.y();
    return std::hypot(x, y) - wall_radius(std::atan2(y, x), s0 + u * ds);
  };
  const double ulo = radius_root(wall_min), uhi = radius_root(wall_max);
  if (uhi - ulo <= 1e-13 * std::max(1.0, uhi)) return ulo; /* a round, undented pipe */
  constexpr int kBrackets = 32;
  double ua = ulo, fa = f(ua);
  if (fa >= 0) return ua;
  for (int i = 1; i <= kBrackets; ++i) {
    double ub = ulo + (uhi - ulo) * i / kBrackets, fb = f(ub);
    if (fb < 0) {
      ua = ub;
      fa = fb;
      continue;
    }
    double u = ua - fa * (ub - ua) / (fb - fa);
    for (int it = 0; it < 60; ++it) {
      const double fu = f(u);
      if (fu == 0) return u;
      if (fu < 0) {
        ua = u;
        fa = fu;
      } else {
        ub = u;
        fb = fu;
      }
      const double h = 1e-7 * (1 + std::abs(u));
      const double slope = (f(u + h) - f(u - h)) / (2 * h);
      double next = u - fu / slope;
      if (!std::isfinite(next) || !(next > ua && next < ub)) next = 0.5 * (ua + ub);
      if (std::abs(next - u) <= 1e-14 * (1 + std::abs(u)) || ub - ua <= 1e-14 * (1 + std::abs(u)))
        return next;
      u = next;
    }
    return u;
  }
  return uhi;
}

std::optional<StripePoint> Scene::Impl::pipe_point(double theta, double time_s) const {
  const Eigen::Vector3d g = params.cone.generator(theta);
  const auto u = wall_hit(apex, g, time_s);
  if (!u) return std::nullopt;
  StripePoint sp;
  sp.camera_point = apex + *u * g;
  if (!fill_projection(&sp)) return std::nullopt;
  const Eigen::Vector3d q = pipe_rotation.transpose() * (sp.camera_point - pipe_origin);
  const double s = pipe_axis.dot(sp.camera_point) + params.speed_mm_s * time_s;
  sp.scene_point = Eigen::Vector3d(q.x(), q.y(), s);
  sp.theta_rad = theta;
  sp.wall_angle_rad = std::atan2(q.y(), q.x());
  sp.wall_radius_mm = std::hypot(q.x(), q.y());
  sp.deviation_mm = sp.wall_radius_mm - params.pipe.radius_mm;
  sp.level = params.image.peak_level * params.pipe.albedo;
  return sp;
}

/* ---- conveyor ------------------------------------------------------------------------------ */

std::optional<Scene::Impl::Hit> Scene::Impl::first_hit(const Eigen::Vector3d &o,
                                                       const Eigen::Vector3d &d,
                                                       const std::vector<Placed> &objects) {
  std::optional<Hit> best;
  if (d.z() < 0) best = Hit{-o.z() / d.z(), -1, 0};
  for (size_t i = 0; i < objects.size(); ++i)
    for_each_part(objects[i], o, d, [&](const Interval &iv) {
      /* a tangent touch (zero-length interval) is not a hit */
      if (iv.enter > 1e-9 && iv.leave - iv.enter > 1e-9 && (!best || iv.enter < best->t))
        best = Hit{iv.enter, int(i), iv.face};
    });
  return best;
}

bool Scene::Impl::blocked(const Eigen::Vector3d &from, const Eigen::Vector3d &to,
                          const std::vector<Placed> &objects) {
  Eigen::Vector3d d = to - from;
  const double length = d.norm();
  d /= length;
  constexpr double kEps = 1e-6; /* mm: the surface the point lies on does not block it */
  bool hit = false;
  for (const Placed &obj : objects) {
    for_each_part(obj, from, d, [&](const Interval &iv) {
      if (std::min(iv.leave, length) - std::max(iv.enter, 0.0) > kEps) hit = true;
    });
    if (hit) return true;
  }
  return false;
}

Sample Scene::Impl::conveyor_sample(double fan, const std::vector<Placed> &objects) const {
  Sample s;
  const LineLaser &laser = params.conveyor.laser;
  const Eigen::Vector3d d = laser.ray(fan);
  const auto hit = first_hit(laser.origin_mm, d, objects);
  if (!hit) return s;
  StripePoint &sp = s.point;
  const Eigen::Vector3d world = laser.origin_mm + hit->t * d;
  sp.camera_point = world_to_camera * world;
  if (!fill_projection(&sp)) return s;
  sp.scene_point = world;
  sp.theta_rad = fan;
  sp.height_mm = world.z();
  sp.object = hit->object;
  sp.face = hit->face;
  const double albedo =
      hit->object < 0 ? params.conveyor.belt_albedo : params.conveyor.objects[size_t(hit->object)].albedo;
  sp.level = params.image.peak_level * albedo;
  s.state = (hit->object + 1) * 64 + hit->face;
  s.seen = blocked(world, camera_to_world.translation(), objects) ? Seen::Hidden : Seen::Visible;
  return s;
}

/* ---- plane --------------------------------------------------------------------------------- */

double Scene::Impl::board_albedo(double bx, double by) const {
  const Checkerboard &b = params.plane.board;
  if (!b.enabled()) return params.plane.albedo;
  if (std::abs(bx) > b.width_mm() / 2 || std::abs(by) > b.height_mm() / 2)
    return params.plane.background_albedo;
  const double sx = bx + (b.cols + 1) * b.square_mm / 2, sy = by + (b.rows + 1) * b.square_mm / 2;
  if (sx < 0 || sy < 0 || sx >= (b.cols + 1) * b.square_mm || sy >= (b.rows + 1) * b.square_mm)
    return b.white_albedo; /* margin */
  const long ix = long(std::floor(sx / b.square_mm)), iy = long(std::floor(sy / b.square_mm));
  return ((ix + iy) & 1) ? b.white_albedo : b.black_albedo;
}

Scene::Impl::BoardGrid Scene::Impl::board_grid() const {
  const Checkerboard &b = params.plane.board;
  BoardGrid g;
  g.xs.push_back(-b.width_mm() / 2);
  g.ys.push_back(-b.height_mm() / 2);
  for (int k = 0; k <= b.cols + 1; ++k) g.xs.push_back(k * b.square_mm - (b.cols + 1) * b.square_mm / 2);
  for (int k = 0; k <= b.rows + 1; ++k) g.ys.push_back(k * b.square_mm - (b.rows + 1) * b.square_mm / 2);
  g.xs.push_back(b.width_mm() / 2);
  g.ys.push_back(b.height_mm() / 2);
  std::sort(g.xs.begin(), g.xs.end());
  std::sort(g.ys.begin(), g.ys.end());
  /* each cell's albedo, read at its centre (outer cells: 1 mm inside) */
  for (size_t iy = 0; iy <= g.ys.size(); ++iy)
    for (size_t ix = 0; ix <= g.xs.size(); ++ix) {
      const double x = ix == 0 ? g.xs.front() - 1 : ix == g.xs.size() ? g.xs.back() + 1 : 0.5 * (g.xs[ix - 1] + g.xs[ix]);
      const double y = iy == 0 ? g.ys.front() - 1 : iy == g.ys.size() ? g.ys.back() + 1 : 0.5 * (g.ys[iy - 1] + g.ys[iy]);
      g.cell_albedo.push_back(board_albedo(x, y));
    }
  return g;
}

double Scene::Impl::BoardGrid::coverage(const Eigen::Vector2d quad[4], const Impl &scene) const {
  double x0 = quad[0].x(), x1 = x0, y0 = quad[0].y(), y1 = y0;
  for (int k = 1; k < 4; ++k) {
    x0 = std::min(x0, quad[k].x());
    x1 = std::max(x1, quad[k].x());
    y0 = std::min(y0, quad[k].y());
    y1 = std::max(y1, quad[k].y());
  }
  /* cell index i covers [xs[i-1], xs[i]) with xs[-1] = -inf, xs[n] = +inf */
  const size_t ix0 = size_t(std::upper_bound(xs.begin(), xs.end(), x0) - xs.begin());
  const size_t ix1 = size_t(std::upper_bound(xs.begin(), xs.end(), x1) - xs.begin());
  const size_t iy0 = size_t(std::upper_bound(ys.begin(), ys.end(), y0) - ys.begin());
  const size_t iy1 = size_t(std::upper_bound(ys.begin(), ys.end(), y1) - ys.begin());
  auto cell_lo = [](const std::vector<double> &v, size_t i) { return i == 0 ? -1e300 : v[i - 1]; };
  auto cell_hi = [](const std::vector<double> &v, size_t i) { return i == v.size() ? 1e300 : v[i]; };
  auto cell_albedo = [&](size_t ix, size_t iy) {
    const double lx = cell_lo(xs, ix), hx = cell_hi(xs, ix), ly = cell_lo(ys, iy), hy = cell_hi(ys, iy);
    const double mx = lx < -1e299 ? hx - 1 : (hx > 1e299 ? lx + 1 : 0.5 * (lx + hx));
    const double my = ly < -1e299 ? hy - 1 : (hy > 1e299 ? ly + 1 : 0.5 * (ly + hy));
    return scene.board_albedo(mx, my);
  };
  if (ix0 == ix1 && iy0 == iy1) return cell_albedo(ix0, iy0);
  Polygon poly;
  for (int k = 0; k < 4; ++k) {
    poly.p[k][0] = quad[k].x();
    poly.p[k][1] = quad[k].y();
  }
  poly.n = 4;
  const double total = poly.area();
  if (!(total > 0)) return cell_albedo(ix0, iy0);
  double sum = 0;
  for (size_t ix = ix0; ix <= ix1; ++ix) {
    Polygon column = poly;
    if (ix > 0) column = clip(column, 0, xs[ix - 1], true);
    if (ix < xs.size()) column = clip(column, 0, xs[ix], false);
    if (column.n < 3) continue;
    for (size_t iy = iy0; iy <= iy1; ++iy) {
      Polygon cell = column;
      if (iy > 0) cell = clip(cell, 1, ys[iy - 1], true);
      if (iy < ys.size()) cell = clip(cell, 1, ys[iy], false);
      if (cell.n < 3) continue;
      sum += cell.area() * cell_albedo(ix, iy);
    }
  }
  return sum / total;
}

Sample Scene::Impl::plane_sample(const Eigen::Vector3d &origin, const Eigen::Vector3d &dir,
                                 double theta, const Eigen::Isometry3d &board_to_camera) const {
  Sample s;
  const Eigen::Vector3d n = board_to_camera.linear().col(2), centre = board_to_camera.translation();
  const double denom = n.dot(dir);
  if (std::abs(denom) < 1e-12) return s;
  const double u = n.dot(centre - origin) / denom;
  if (!(u > 0)) return s;
  /* the laser and the camera must light and see the same side of the target */
  if ((n.dot(origin - centre) > 0) != (n.dot(-centre) > 0)) return s;
  StripePoint &sp = s.point;
  sp.camera_point = origin + u * dir;
  const Eigen::Vector3d b = board_to_camera.inverse() * sp.camera_point;
  const Checkerboard &board = params.plane.board;
  if (board.enabled() && (std::abs(b.x()) > board.width_mm() / 2 || std::abs(b.y()) > board.height_mm() / 2))
    return s; /* past the edge of a finite target: nothing to light */
  if (!fill_projection(&sp)) return s;
  sp.scene_point = Eigen::Vector3d(b.x(), b.y(), 0);
  sp.theta_rad = theta;
  sp.level = params.image.peak_level * board_albedo(b.x(), b.y());
  s.seen = Seen::Visible;
  return s;
}

/* ---- truth --------------------------------------------------------------------------------- */

void Scene::Impl::spot(FrameTruth *truth, const Eigen::Isometry3d *board_to_camera,
                       double time_s) const {
  /* the 0th (undiffracted) order leaves the apex along the cone axis (002 I-C.2) */
  const Eigen::Vector3d apex = params.cone.apex(), axis = params.cone.axis();
  std::optional<Eigen::Vector3d> point;
  if (board_to_camera) {
    const Eigen::Vector3d n = board_to_camera->linear().col(2), c = board_to_camera->translation();
    const double denom = n.dot(axis);
    if (std::abs(denom) > 1e-12) {
      const double u = n.dot(c - apex) / denom;
      if (u > 0) point = apex + u * axis;
    }
  } else {
    const auto u = wall_hit(apex, axis, time_s);
    if (u) point = apex + *u * axis;
  }
  truth->spot_point = point;
  /* no hit: the spot is far down the pipe, at the vanishing point of the axis */
  const Eigen::Vector3d target = point ? *point : Eigen::Vector3d(apex + 1e7 * axis);
  const auto pixel = project_ideal(target, nullptr);
  if (pixel) truth->spot_pixel = *pixel;
}

/* ---- the scene kinds ---------------------------------------------------------------------- */

/* What one kind of scene contributes to a frame: the exact stripe curves and the rest of the
 * frame's truth, the albedo of the surfaces the camera sees, and which light and lens effects
 * apply. Scene::Impl holds the camera, the projection, the renderer and the kinds' shapes
 * (pipe wall, conveyor objects, calibration target); a new kind is one more class here and
 * one more line in make(). */
struct Scene::Impl::Geometry {
  virtual ~Geometry() = default;
  /* The stripe curves (visible and hidden) of frame `frame` at `time_s` and the kind's other
   * truth (spot, objects, target pose and corners); `t` has frame and time set. */
  virtual void trace(const Impl &scene, uint64_t frame, double time_s, FrameTruth *t) const = 0;
  /* The albedo of every pixel (width x height) for the frame `t` describes. */
  virtual void albedo(const Impl &scene, const FrameTruth &t, float *albedo) const = 0;
  /* The cone laser lights this scene: its undiffracted spot and stray glow are drawn. */
  virtual bool cone_lit() const = 0;
  /* The albedo varies across the image, so the lens blur changes it (a uniform surface under a
   * linear ambient gradient is left as it is). */
  virtual bool textured() const = 0;

  static std::unique_ptr<const Geometry> make(const SceneParams &params);
};

/* The pipe profiler (002): the cone laser inside a pipe with a uniform wall. */
struct Scene::Impl::PipeGeometry final : Geometry {
  void trace(const Impl &scene, uint64_t, double time_s, FrameTruth *t) const override {
    auto eval = [&](double theta) {
      Sample s;
      if (scene.params.occlusion.blocks(theta)) return s;
      const auto p = scene.pipe_point(theta, time_s);
      if (p) {
        s.seen = Seen::Visible;
        s.point = *p;
      }
      return s;
    };
    sample_curves(0.0, kTwoPi, true, eval, &t->curves, &t->hidden);
    scene.spot(t, nullptr, time_s);
    t->ring = ring_truth(scene.params, t->curves);
  }
  /* The ring's chainage (mean s), its ovality and the deepest dent point over the lit points. */
  static RingTruth ring_truth(const SceneParams &params, const std::vector<StripeCurve> &curves) {
    RingTruth ring;
    double sum_s = 0;
    size_t n = 0;
    for (const StripeCurve &c : curves)
      for (const StripePoint &p : c.points) {
        sum_s += p.scene_point.z();
        ++n;
        const double depth = params.pipe_dent_depth_at(p.wall_angle_rad, p.scene_point.z());
        if (depth > ring.deepest_dent_mm) {
          ring.deepest_dent_mm = depth;
          ring.deepest_dent_angle_deg = std::fmod(p.wall_angle_rad / kDeg + 360.0, 360.0);
        }
      }
    if (n == 0) return ring;
    ring.lit = true;
    ring.position_mm = sum_s / double(n);
    ring.ovality = params.pipe_ovality_at(ring.position_mm, &ring.ovality_angle_deg);
    return ring;
  }
  void albedo(const Impl &scene, const FrameTruth &, float *albedo) const override {
    /* a uniform wall fills the view */
    std::fill(albedo, albedo + size_t(scene.width) * size_t(scene.height),
              float(scene.params.pipe.albedo));
  }
  bool cone_lit() const override { return true; }
  bool textured() const override { return false; }
};

/* The conveyor scanner (000): the line laser over a belt carrying objects (the calibration
 * slabs are objects too). */
struct Scene::Impl::ConveyorGeometry final : Geometry {
  void trace(const Impl &scene, uint64_t, double time_s, FrameTruth *t) const override {
    const SceneParams &params = scene.params;
    const double dy = params.speed_mm_s * time_s;
    const double half = params.conveyor.laser.fan_half_angle_deg * kDeg;
    const std::vector<Placed> placed = place(params.conveyor.objects, dy);
    auto eval = [&](double fan) { return scene.conveyor_sample(fan, placed); };
    sample_curves(-half, half, false, eval, &t->curves, &t->hidden);
    t->objects = params.conveyor.objects;
    for (ConveyorObject &o : t->objects) o.y_mm += dy;
    t->world_to_camera = scene.world_to_camera;
  }
  void albedo(const Impl &scene, const FrameTruth &truth, float *albedo) const override;
  bool cone_lit() const override { return false; }
  bool textured() const override { return true; }

 private:
  /* the static belt, per pixel: its albedo wherever a pixel's ray descends, built once */
  const std::vector<float> &belt(const Impl &scene) const;
  mutable std::vector<float> belt_albedo_;
  mutable std::once_flag belt_once_;
};

/* The calibration target (plane-poses): a plain plane or a checkerboard, lit by the cone, by
 * the line laser or by nothing (camera calibration). */
struct Scene::Impl::PlaneGeometry final : Geometry {
  void trace(const Impl &scene, uint64_t frame, double time_s, FrameTruth *t) const override;
  void albedo(const Impl &scene, const FrameTruth &truth, float *albedo) const override;
  bool cone_lit() const override { return laser_ == PlaneLaser::Cone; }
  bool textured() const override { return board_; }

  explicit PlaneGeometry(const PlaneParams &plane)
      : laser_(plane.laser), board_(plane.board.enabled()) {}

 private:
  PlaneLaser laser_;
  bool board_;
};

std::unique_ptr<const Scene::Impl::Geometry> Scene::Impl::Geometry::make(const SceneParams &params) {
  switch (params.kind) {
    case SceneKind::Pipe: return std::make_unique<PipeGeometry>();
    case SceneKind::Conveyor: return std::make_unique<ConveyorGeometry>();
    case SceneKind::Plane: return std::make_unique<PlaneGeometry>(params.plane);
  }
  throw std::invalid_argument("scene: unknown scene kind");
}

void Scene::Impl::PlaneGeometry::trace(const Impl &scene, uint64_t frame, double time_s,
                                       FrameTruth *t) const {
  const SceneParams &params = scene.params;
  const auto &poses = params.plane.poses;
  t->pose_index = int(frame % poses.size());
  const Eigen::Isometry3d b2c = poses[size_t(t->pose_index)].board_to_camera();
  t->board_to_camera = b2c;
  if (laser_ == PlaneLaser::Cone) {
    const ConeSensor &cone = params.cone;
    const Eigen::Vector3d apex = cone.apex();
    auto eval = [&](double theta) {
      if (params.occlusion.blocks(theta)) return Sample{};
      return scene.plane_sample(apex, cone.generator(theta), theta, b2c);
    };
    sample_curves(0.0, kTwoPi, true, eval, &t->curves, &t->hidden);
    scene.spot(t, &b2c, time_s);
  } else if (laser_ == PlaneLaser::Line) {
    const LineLaser &laser = params.conveyor.laser;
    const Eigen::Vector3d origin = scene.world_to_camera * laser.origin_mm;
    const double half = laser.fan_half_angle_deg * kDeg;
    auto eval = [&](double fan) {
      return scene.plane_sample(origin, scene.world_to_camera.linear() * laser.ray(fan), fan, b2c);
    };
    sample_curves(-half, half, false, eval, &t->curves, &t->hidden);
    t->world_to_camera = scene.world_to_camera;
  }
  const Checkerboard &board = params.plane.board;
  if (!board.enabled()) return;
  for (int j = 0; j < board.rows; ++j)
    for (int i = 0; i < board.cols; ++i) {
      CheckerCorner c;
      c.i = i;
      c.j = j;
      const Eigen::Vector2d b = board.corner(i, j);
      c.board_point = Eigen::Vector3d(b.x(), b.y(), 0);
      c.camera_point = b2c * c.board_point;
      const auto pixel = scene.project_ideal(c.camera_point, nullptr);
      if (!pixel) continue;
      c.pixel = *pixel;
      t->corners.push_back(c);
    }
}

FrameTruth Scene::Impl::truth(uint64_t frame, double time_s) const {
  FrameTruth t;
  t.frame = frame;
  t.time_s = time_s;
  geometry->trace(*this, frame, time_s, &t);
  return t;
}

/* ---- rendering ----------------------------------------------------------------------------- */

namespace {

/* One row of the nearest-segment search: squared distance of pixel i (dx0 + i, dy relative to
 * the segment start) to the segment of direction (tx, ty) and `length`; keeps the smaller
 * distance and its segment id. Branch-free (masks), restrict pointers: vectorised with SSE2 /
 * AVX2 and NEON (checked with -fopt-info-vec for x86-64 and aarch64). */
void nearest_segment_row(float *__restrict best, int32_t *__restrict owner, int count, float dx0,
                         float dy, float tx, float ty, float length, int32_t id) {
  for (int i = 0; i < count; ++i) {
    const float dx = dx0 + float(i);
    const float tau = std::min(std::max(dx * tx + dy * ty, 0.0f), length);
    const float ex = dx - tau * tx, ey = dy - tau * ty;
    const float d2 = ex * ex + ey * ey;
    const float b = best[i];
    const int32_t closer = -int32_t(d2 < b);
    best[i] = std::min(d2, b);
    owner[i] = (id & closer) | (owner[i] & ~closer);
  }
}

/* Adds one stripe curve to `laser` (W x H floats) and returns the pixels it touched. Each
 * pixel takes its nearest segment: level * the pixel-integrated Gaussian of its perpendicular
 * distance (pixel_gaussian, tabulated) times, for an open curve, the Gaussian fall-off past its
 * ends, Phi((S_end - S) / sigma) - Phi((S_start - S) / sigma) with S the arc length of the foot
 * point (exact for a straight stripe; two pieces meeting at a point sum to an unbroken
 * stripe). */
template <class Profile>
Box2 splat_curve(const StripeCurve &curve, int width, int height, const Profile &profile,
                 float *laser) {
  const double sigma = profile.sigma, cutoff = profile.cutoff;
  const auto &pts = curve.points;
  Box2 none{0, 0, -1, -1};
  if (pts.size() < 2) return none;
  struct Segment {
    Eigen::Vector2d p, dir, normal;
    double length, s0, level0, level1;
  };
  std::vector<Segment> segs;
  const size_t n = pts.size();
  const size_t count = curve.closed ? n : n - 1;
  double s = 0;
  for (size_t i = 0; i < count; ++i) {
    const StripePoint &a = pts[i], &b = pts[(i + 1) % n];
    const Eigen::Vector2d d = b.pixel - a.pixel;
    const double length = d.norm();
    if (length < 1e-9) continue; /* a kink's twin boundary points */
    const Eigen::Vector2d dir = d / length;
    segs.push_back({a.pixel, dir, Eigen::Vector2d(-dir.y(), dir.x()), length, s, a.level, b.level});
    s += length;
  }
  if (segs.empty()) return none;
  const double total = s;
  double minx = 1e300, miny = 1e300, maxx = -1e300, maxy = -1e300;
  for (const StripePoint &p : pts) {
    minx = std::min(minx, p.pixel.x());
    maxx = std::max(maxx, p.pixel.x());
    miny = std::min(miny, p.pixel.y());
    maxy = std::max(maxy, p.pixel.y());
  }
  const Box2 box{std::max(0, int(std::floor(minx - cutoff))), std::max(0, int(std::floor(miny - cutoff))),
                 std::min(width - 1, int(std::ceil(maxx + cutoff))),
                 std::min(height - 1, int(std::ceil(maxy + cutoff)))};
  if (box.empty()) return none;
  const int bw = box.x1 - box.x0 + 1, bh = box.y1 - box.y0 + 1;
  /* nearest segment per pixel: squared distances in float (only the winner matters; its
   * distance is recomputed in double), branch-free so the row loop vectorises */
  std::vector<float> best(size_t(bw) * size_t(bh), float(cutoff * cutoff));
  std::vector<int32_t> owner(size_t(bw) * size_t(bh), -1);
  for (size_t k = 0; k < segs.size(); ++k) {
    const Segment &g = segs[k];
    const Eigen::Vector2d e = g.p + g.length * g.dir;
    const int x0 = std::max(box.x0, int(std::floor(std::min(g.p.x(), e.x()) - cutoff)));
    const int x1 = std::min(box.x1, int(std::ceil(std::max(g.p.x(), e.x()) + cutoff)));
    const int y0 = std::max(box.y0, int(std::floor(std::min(g.p.y(), e.y()) - cutoff)));
    const int y1 = std::min(box.y1, int(std::ceil(std::max(g.p.y(), e.y()) + cutoff)));
    const float tx = float(g.dir.x()), ty = float(g.dir.y()), length = float(g.length);
    const int32_t id = int32_t(k);
    for (int y = y0; y <= y1; ++y) {
      float *brow = &best[size_t(y - box.y0) * size_t(bw) + size_t(x0 - box.x0)];
      int32_t *orow = &owner[size_t(y - box.y0) * size_t(bw) + size_t(x0 - box.x0)];
      nearest_segment_row(brow, orow, x1 - x0 + 1, float(x0 - g.p.x()), float(y - g.p.y()), tx,
                          ty, length, id);
    }
  }
  const size_t last = segs.size() - 1;
  for (int y = box.y0; y <= box.y1; ++y) {
    const int32_t *orow = &owner[size_t(y - box.y0) * size_t(bw)];
    float *out = laser + size_t(y) * size_t(width);
    for (int x = box.x0; x <= box.x1; ++x) {
      const int32_t k = orow[x - box.x0];
      if (k < 0) continue;
      const Segment &g = segs[size_t(k)];
      const double dx = x - g.p.x(), dy = y - g.p.y();
      const double tau = dx * g.dir.x() + dy * g.dir.y();
      const bool past_start = !curve.closed && k == 0 && tau < 0;
      const bool past_end = !curve.closed && size_t(k) == last && tau > g.length;
      double d, nx, ny;
      if ((tau >= 0 && tau <= g.length) || past_start || past_end) {
        d = dx * g.normal.x() + dy * g.normal.y();
        nx = g.normal.x();
        ny = g.normal.y();
      } else {
        /* outside a convex vertex: the nearest point is the vertex itself */
        const double vt = tau < 0 ? 0 : g.length;
        const double vx = dx - vt * g.dir.x(), vy = dy - vt * g.dir.y();
        d = std::hypot(vx, vy);
        nx = d > 1e-12 ? vx / d : g.normal.x();
        ny = d > 1e-12 ? vy / d : g.normal.y();
      }
      const double f = std::clamp(tau / g.length, 0.0, 1.0);
      const double level = g.level0 + (g.level1 - g.level0) * f;
      double along = 1;
      if (!curve.closed) {
        const double arc = g.s0 + ((past_start || past_end) ? tau : std::clamp(tau, 0.0, g.length));
        if (arc < 7 * sigma || total - arc < 7 * sigma)
          along = normal_cdf((total - arc) / sigma) - normal_cdf(-arc / sigma);
      }
      out[x] += float(level * along) * profile.at(d, nx, ny);
    }
  }
  return box;
}

/* One output row: lit surfaces + laser light (+ noise), clipped. Plain loops over floats (and
 * the integer hash) that the compiler vectorises. */
void compose_row(float *out, const float *surface, const float *laser, float saturation,
                 int width) {
  for (int x = 0; x < width; ++x) out[x] = std::min(std::max(surface[x] + laser[x], 0.0f), saturation);
}

void compose_row_noisy(float *out, const float *surface, const float *laser, float sigma,
                       float saturation, uint32_t key, uint32_t index, int width) {
  for (int x = 0; x < width; ++x) {
    const float v = surface[x] + laser[x] + sigma * gaussian_from(key, index + uint32_t(x));
    out[x] = std::min(std::max(v, 0.0f), saturation);
  }
}

/* The ambient light (with its gradient) on the surfaces, in place over the albedo. */
void light_row(float *albedo, float base, float gx, int width) {
  for (int x = 0; x < width; ++x) albedo[x] *= std::max(0.0f, base + gx * float(x));
}

}  // namespace

void Scene::Impl::PlaneGeometry::albedo(const Impl &scene, const FrameTruth &truth,
                                        float *albedo) const {
  const int width = scene.width, height = scene.height;
  if (!board_) {
    /* an infinite plain target: everything in front of the camera is target */
    std::fill(albedo, albedo + size_t(width) * size_t(height), float(scene.params.plane.albedo));
    return;
  }
  const std::vector<Eigen::Vector2d> &corner_rays = scene.pixel_corner_rays();
  const size_t stride = size_t(width + 1);
  const Eigen::Isometry3d c2b = truth.board_to_camera.inverse();
  const Eigen::Vector3d n = truth.board_to_camera.linear().col(2);
  const double nc = n.dot(truth.board_to_camera.translation());
  std::vector<Eigen::Vector2d> board(corner_rays.size()); /* of every pixel corner */
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (size_t i = 0; i < corner_rays.size(); ++i) {
    const Eigen::Vector2d &r = corner_rays[i];
    const Eigen::Vector3d ray(r.x(), r.y(), 1.0);
    const double denom = n.dot(ray);
    const double u = nc / denom;
    if (!std::isfinite(r.x()) || !(u > 0) || !std::isfinite(u)) {
      board[i] = Eigen::Vector2d(nan, nan);
      continue;
    }
    const Eigen::Vector3d b = c2b * (u * ray);
    board[i] = b.head<2>();
  }
  /* Exact anti-aliasing: the albedo is piecewise constant on an axis-aligned grid of board
   * coordinates (square edges, margin and target edges), and a pixel maps to the
   * quadrilateral of its corners' board coordinates (straight sides; the Jacobian varies by
   * ~1e-3 across a pixel). Its level is the area-weighted albedo of the quad clipped
   * against every grid cell it overlaps. */
  const BoardGrid grid = scene.board_grid();
  /* the grid cell of every pixel corner: a pixel whose four corners share a cell lies in
   * it entirely (cells are convex), which is most pixels */
  std::vector<int32_t> cell(board.size());
  for (size_t i = 0; i < board.size(); ++i)
    cell[i] = board[i].allFinite() ? grid.cell_of(board[i]) : -1;
  for (int r = 0; r < height; ++r)
    for (int c = 0; c < width; ++c) {
      const size_t i = size_t(r) * stride + size_t(c);
      float &out = albedo[size_t(r) * size_t(width) + size_t(c)];
      const int32_t k = cell[i];
      if (k >= 0 && k == cell[i + 1] && k == cell[i + stride] && k == cell[i + stride + 1]) {
        out = float(grid.cell_albedo[size_t(k)]);
        continue;
      }
      const Eigen::Vector2d quad[4] = {board[i], board[i + 1], board[i + stride + 1],
                                       board[i + stride]};
      bool finite = true;
      for (const Eigen::Vector2d &q : quad) finite = finite && q.allFinite();
      out = float(finite ? grid.coverage(quad, scene) : scene.params.plane.background_albedo);
    }
}

const std::vector<float> &Scene::Impl::ConveyorGeometry::belt(const Impl &scene) const {
  std::call_once(belt_once_, [&] {
    scene.pixel_corner_rays();
    const int width = scene.width, height = scene.height;
    belt_albedo_.resize(size_t(width) * size_t(height));
    const Eigen::Matrix3d rot = scene.camera_to_world.linear();
    for (int r = 0; r < height; ++r)
      for (int c = 0; c < width; ++c) {
        const Eigen::Vector2d n = scene.centre_ray(c, r);
        const bool down = n.allFinite() && (rot * Eigen::Vector3d(n.x(), n.y(), 1.0)).z() < 0;
        belt_albedo_[size_t(r) * size_t(width) + size_t(c)] =
            down ? float(scene.params.conveyor.belt_albedo) : 0.0f;
      }
  });
  return belt_albedo_;
}

void Scene::Impl::ConveyorGeometry::albedo(const Impl &scene, const FrameTruth &truth,
                                           float *albedo) const {
  /* the belt wherever a pixel's ray descends; objects where their image boxes are */
  const std::vector<float> &belt_albedo = belt(scene);
  const double dy = scene.params.speed_mm_s * truth.time_s;
  const Eigen::Vector3d centre = scene.camera_to_world.translation();
  const Eigen::Matrix3d rot = scene.camera_to_world.linear();
  const auto &objects = scene.params.conveyor.objects;
  const std::vector<Placed> placed = place(objects, dy);
  auto world_ray = [&](int c, int r, Eigen::Vector3d *d) {
    const Eigen::Vector2d n = scene.centre_ray(c, r);
    if (!n.allFinite()) return false;
    *d = rot * Eigen::Vector3d(n.x(), n.y(), 1.0);
    return true;
  };
  std::copy(belt_albedo.begin(), belt_albedo.end(), albedo);
  for (const ConveyorObject &obj : objects) {
    const Box2 box = scene.object_image_box(obj, dy);
    for (int r = box.y0; r <= box.y1; ++r)
      for (int c = box.x0; c <= box.x1; ++c) {
        Eigen::Vector3d d;
        if (!world_ray(c, r, &d)) continue;
        double nearest = d.z() < 0 ? -centre.z() / d.z() : std::numeric_limits<double>::infinity();
        int which = -1;
        for (size_t i = 0; i < objects.size(); ++i)
          for_each_part(placed[i], centre, d, [&](const Interval &iv) {
            if (iv.enter > 0 && iv.enter < nearest) {
              nearest = iv.enter;
              which = int(i);
            }
          });
        if (which >= 0)
          albedo[size_t(r) * size_t(scene.width) + size_t(c)] = float(objects[size_t(which)].albedo);
      }
  }
}

/* Pixel box covering an object's image (its bounding solid sampled along its edges), clipped
 * to the image; the whole image when part of it cannot be projected. */
Box2 Scene::Impl::object_image_box(const ConveyorObject &obj, double dy) const {
  const Box2 all{0, 0, width - 1, height - 1};
  double half_x, half_y, top;
  if (obj.type == ObjectType::Bottle) {
    half_x = half_y = obj.radius_mm;
    top = obj.height_mm;
    for (const Bud &b : obj.buds) top = std::max(top, obj.height_mm + b.height_mm);
  } else {
    const double c = std::abs(std::cos(obj.yaw_deg * kDeg)), s = std::abs(std::sin(obj.yaw_deg * kDeg));
    half_x = 0.5 * (c * obj.width_mm + s * obj.length_mm);
    half_y = 0.5 * (s * obj.width_mm + c * obj.length_mm);
    top = obj.height_mm;
  }
  const Eigen::Vector3d centre(obj.x_mm, obj.y_mm + dy, 0);
  double minx = 1e300, miny = 1e300, maxx = -1e300, maxy = -1e300;
  constexpr int kSteps = 8;
  for (int i = 0; i <= kSteps; ++i)
    for (int j = 0; j <= kSteps; ++j)
      for (int k = 0; k <= kSteps; ++k) {
        /* only points on the surface of the box */
        if (i % kSteps && j % kSteps && k % kSteps) continue;
        const Eigen::Vector3d w = centre + Eigen::Vector3d((2.0 * i / kSteps - 1) * half_x,
                                                           (2.0 * j / kSteps - 1) * half_y,
                                                           top * k / kSteps);
        const Eigen::Vector3d p = world_to_camera * w;
        if (!(p.z() > 1e-6)) return all;
        const Eigen::Vector2d ideal(p.x() / p.z(), p.y() / p.z());
        if (ideal.squaredNorm() > ideal_radius_limit2) return all;
        const Eigen::Vector2d px = camera.normalized_to_pixel(camera.distort(ideal));
        minx = std::min(minx, px.x());
        maxx = std::max(maxx, px.x());
        miny = std::min(miny, px.y());
        maxy = std::max(maxy, px.y());
      }
  constexpr double kMargin = 3;
  return Box2{std::max(0, int(std::floor(minx - kMargin))), std::max(0, int(std::floor(miny - kMargin))),
              std::min(width - 1, int(std::ceil(maxx + kMargin))),
              std::min(height - 1, int(std::ceil(maxy + kMargin)))};
}

void Scene::Impl::render(uint64_t frame, double time_s, float *luma, size_t stride,
                         FrameTruth *truth_out) const {
  const ImageModel &im = params.image;
  FrameTruth t = truth(frame, time_s);
  const size_t w = size_t(width), total = size_t(width) * size_t(height);

  /* laser light: the stripe curves, then speckle (coherent light only) */
  std::vector<float> laser(total, 0.0f);
  Box2 touched{0, 0, -1, -1};
  for (const StripeCurve &c : t.curves)
    touched.unite(splat_curve(c, width, height, profile, laser.data()));
  if (im.speckle > 0 && !touched.empty()) {
    /* white field over the touched box + 1 px, blurred by the 3x3 binomial kernel: speckle
     * correlated over ~1 px; the kernel's sum of squared weights 36/256 rescales it to unit
     * variance */
    const int x0 = std::max(0, touched.x0 - 1), x1 = std::min(width - 1, touched.x1 + 1);
    const int y0 = std::max(0, touched.y0 - 1), y1 = std::min(height - 1, touched.y1 + 1);
    const int bw = x1 - x0 + 1, bh = y1 - y0 + 1;
    const uint32_t key = stream_key(im.seed, frame, 2);
    std::vector<float> white(size_t(bw) * size_t(bh)), across(size_t(bw) * size_t(bh));
    for (int y = 0; y < bh; ++y) {
      const uint32_t base = uint32_t(y + y0) * uint32_t(width) + uint32_t(x0);
      float *row = &white[size_t(y) * size_t(bw)];
      for (int x = 0; x < bw; ++x) row[x] = gaussian_from(key, base + uint32_t(x));
    }
    for (int y = 0; y < bh; ++y) {
      const float *in = &white[size_t(y) * size_t(bw)];
      float *out = &across[size_t(y) * size_t(bw)];
      out[0] = 0.75f * in[0] + 0.25f * in[std::min(1, bw - 1)];
      for (int x = 1; x + 1 < bw; ++x) out[x] = 0.25f * in[x - 1] + 0.5f * in[x] + 0.25f * in[x + 1];
      if (bw > 1) out[bw - 1] = 0.25f * in[bw - 2] + 0.75f * in[bw - 1];
    }
    const float amplitude = float(im.speckle / 0.375);
    for (int y = touched.y0; y <= touched.y1; ++y) {
      const int yy = y - y0;
      const float *up = &across[size_t(std::max(0, yy - 1)) * size_t(bw)];
      const float *mid = &across[size_t(yy) * size_t(bw)];
      const float *down = &across[size_t(std::min(bh - 1, yy + 1)) * size_t(bw)];
      float *row = &laser[size_t(y) * w];
      for (int x = touched.x0; x <= touched.x1; ++x) {
        const int xx = x - x0;
        const float field = 0.25f * up[xx] + 0.5f * mid[xx] + 0.25f * down[xx];
        row[x] *= std::max(0.0f, 1.0f + amplitude * field);
      }
    }
  }

  /* the cone's undiffracted spot and the stray-light glow around it (002 III.A) */
  if (geometry->cone_lit() && t.spot_pixel && (im.spot_level > 0 || im.glow_level > 0)) {
    const double sx = t.spot_pixel->x(), sy = t.spot_pixel->y();
    if (im.glow_level > 0) {
      const float inv_r2 = float(1.0 / (im.glow_radius_px * im.glow_radius_px));
      const float level = float(im.glow_level);
      for (int y = 0; y < height; ++y) {
        const float dy2 = float((y - sy) * (y - sy));
        float *row = &laser[size_t(y) * w];
        for (int x = 0; x < width; ++x) {
          const float dx = float(x - sx);
          row[x] += level / (1.0f + (dx * dx + dy2) * inv_r2);
        }
      }
    }
    if (im.spot_level > 0) {
      const double reach = 6 * im.spot_sigma_px + 1;
      const int x0 = std::max(0, int(std::floor(sx - reach))), x1 = std::min(width - 1, int(std::ceil(sx + reach)));
      const int y0 = std::max(0, int(std::floor(sy - reach))), y1 = std::min(height - 1, int(std::ceil(sy + reach)));
      const double k = 1.0 / (2 * im.spot_sigma_px * im.spot_sigma_px);
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x)
          laser[size_t(y) * w + size_t(x)] +=
              float(im.spot_level * std::exp(-((x - sx) * (x - sx) + (y - sy) * (y - sy)) * k));
    }
  }

  /* ambient light on the surfaces, blurred by the lens; sensor noise; clipping */
  std::vector<float> surface(total);
  geometry->albedo(*this, t, surface.data());
  const float gx = width > 1 ? float(im.ambient_gradient_x / (width - 1)) : 0.0f;
  const float gy = height > 1 ? float(im.ambient_gradient_y / (height - 1)) : 0.0f;
  const float ambient0 = float(im.ambient - im.ambient_gradient_x / 2 - im.ambient_gradient_y / 2);
  for (int y = 0; y < height; ++y) light_row(&surface[size_t(y) * w], ambient0 + gy * float(y), gx, width);
  /* uniform surfaces (the pipe wall, a plain target) under a linear gradient stay unchanged */
  if (im.blur_px > 0 && geometry->textured()) {
    cv::Mat plane(height, width, CV_32F, surface.data());
    cv::GaussianBlur(plane, plane, cv::Size(0, 0), im.blur_px, im.blur_px, cv::BORDER_REPLICATE);
  }
  const float sigma = float(im.noise_sigma), saturation = float(im.saturation);
  const uint32_t key = stream_key(im.seed, frame, 1);
  for (int y = 0; y < height; ++y) {
    float *out = luma + size_t(y) * stride;
    const float *srow = &surface[size_t(y) * w], *lrow = &laser[size_t(y) * w];
    if (sigma > 0)
      compose_row_noisy(out, srow, lrow, sigma, saturation, key, uint32_t(y) * uint32_t(width), width);
    else
      compose_row(out, srow, lrow, saturation, width);
  }
  if (truth_out) *truth_out = std::move(t);
}

Scene::Scene(const SceneParams &params, int width, int height) : impl_(std::make_unique<Impl>()) {
  if (width < 1 || height < 1) throw std::invalid_argument("scene: image size must be positive");
  params.validate();
  impl_->params = params;
  impl_->width = width;
  impl_->height = height;
  impl_->init();
  impl_->geometry = Impl::Geometry::make(impl_->params);
}

Scene::~Scene() = default;

const SceneParams &Scene::params() const { return impl_->params; }
const CameraModel &Scene::camera() const { return impl_->camera; }
int Scene::width() const { return impl_->width; }
int Scene::height() const { return impl_->height; }

FrameTruth Scene::truth(uint64_t frame, double time_s) const { return impl_->truth(frame, time_s); }

std::vector<PipeDent> SceneParams::pipe_dents() const {
  std::vector<PipeDent> out;
  if (pipe.dent.depth_mm > 0) out.push_back(pipe.dent);
  out.insert(out.end(), pipe_run.dents.begin(), pipe_run.dents.end());
  return out;
}

double SceneParams::pipe_ovality_at(double s_mm, double *angle_deg) const {
  for (const OvalStretch &o : pipe_run.oval_stretches)
    if (s_mm >= o.start_mm && s_mm < o.end_mm) {
      if (angle_deg) *angle_deg = o.angle_deg;
      const double inside = std::min(s_mm - o.start_mm, o.end_mm - s_mm);
      if (!(o.taper_mm > 0) || inside >= o.taper_mm) return o.ovality;
      const double w = 0.5 * (1 - std::cos(M_PI * inside / o.taper_mm)); /* raised cosine */
      return pipe.ovality + (o.ovality - pipe.ovality) * w;
    }
  if (angle_deg) *angle_deg = pipe.ovality_angle_deg;
  return pipe.ovality;
}

/* depth * g(arc) * h(s) per dent (scene.h), summed */
double SceneParams::pipe_dent_depth_at(double phi, double s) const {
  const double radius_mm = pipe.radius_mm;
  auto one = [&](const PipeDent &d) {
    if (!(d.depth_mm > 0)) return 0.0;
    const double arc = radius_mm * std::abs(std::remainder(phi - d.angle_deg * kDeg, kTwoPi));
    if (arc >= d.width_mm / 2) return 0.0;
    double h = 1;
    if (d.length_mm > 0) {
      const double ds = std::abs(s - d.position_mm);
      h = ds < d.length_mm / 2 ? 0.5 * (1 + std::cos(kTwoPi * ds / d.length_mm)) : 0;
    }
    return d.depth_mm * h * 0.5 * (1 + std::cos(kTwoPi * arc / d.width_mm));
  };
  double depth = one(pipe.dent);
  for (const PipeDent &d : pipe_run.dents) depth += one(d);
  return depth;
}

double Scene::pipe_wall_radius(double phi_rad, double s_mm) const {
  return impl_->wall_radius(phi_rad, s_mm);
}

std::optional<StripePoint> Scene::pipe_point(double theta_rad, double time_s) const {
  return impl_->pipe_point(theta_rad, time_s);
}

Eigen::Isometry3d Scene::pipe_to_camera(double time_s) const {
  const Impl &m = *impl_;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = m.pipe_rotation;
  const double shift = m.params.speed_mm_s * time_s + m.pipe_axis.dot(m.pipe_origin);
  t.translation() = m.pipe_origin - shift * m.pipe_axis;
  return t;
}

double Scene::conveyor_height_at(double x_mm, double y_mm, double time_s) const {
  double top = 0;
  const double dy = impl_->params.speed_mm_s * time_s;
  for (const ConveyorObject &o : impl_->params.conveyor.objects)
    if (const auto h = o.height_at(x_mm, y_mm, dy)) top = std::max(top, *h);
  return top;
}

std::optional<Eigen::Vector2d> Scene::project(const Eigen::Vector3d &camera_point) const {
  return impl_->project_ideal(camera_point, nullptr);
}

void Scene::render(uint64_t frame, double time_s, float *luma, size_t stride,
                   FrameTruth *truth) const {
  impl_->render(frame, time_s, luma, stride, truth);
}

void quantize_luma(const float *luma, size_t luma_stride, int width, int height,
                   SceneFormat format, uint8_t *dst, size_t dst_stride) {
  for (int y = 0; y < height; ++y) {
    const float *in = luma + size_t(y) * luma_stride;
    uint8_t *row = dst + size_t(y) * dst_stride;
    switch (format) {
      case SceneFormat::Gray8:
        for (int x = 0; x < width; ++x)
          row[x] = uint8_t(int32_t(std::min(std::max(in[x], 0.0f), 255.0f) + 0.5f));
        break;
      case SceneFormat::Gray16: {
        /* rows of GRAY16_LE are 2-byte aligned in GStreamer buffers (stride multiple of 4) */
        uint16_t *row16 = reinterpret_cast<uint16_t *>(row);
        for (int x = 0; x < width; ++x)
          row16[x] = uint16_t(int32_t(std::min(std::max(in[x] * 257.0f, 0.0f), 65535.0f) + 0.5f));
        break;
      }
      case SceneFormat::Yuy2:
        for (int x = 0; x < width; ++x) {
          row[2 * x] = uint8_t(int32_t(std::min(std::max(in[x], 0.0f), 255.0f) + 0.5f));
          row[2 * x + 1] = 128;
        }
        break;
    }
  }
}

}  // namespace laser3d
