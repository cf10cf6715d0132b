// SPDX-License-Identifier: LGPL-2.1-or-later
/* The synthetic rig renderer; the model is documented in rig_scene.h. */
#include "rig_scene.h"

#include <laser3d/core/numeric.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Dense>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace laser3d {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/* ---- the face height field -------------------------------------------------------------- */

/* Value and gradient (d/dx, d/dy): the face is written once, evaluated with doubles (ray
 * casting) or with these (shading normals, Lipschitz bounds). */
struct Dual {
  double v = 0, dx = 0, dy = 0;
  Dual() = default;
  Dual(double value) : v(value) {}  // NOLINT: constants promote implicitly
  Dual(double value, double gx, double gy) : v(value), dx(gx), dy(gy) {}
};
inline Dual operator+(Dual a, Dual b) { return {a.v + b.v, a.dx + b.dx, a.dy + b.dy}; }
inline Dual operator-(Dual a, Dual b) { return {a.v - b.v, a.dx - b.dx, a.dy - b.dy}; }
inline Dual operator-(Dual a) { return {-a.v, -a.dx, -a.dy}; }
inline Dual operator*(Dual a, Dual b) {
  return {a.v * b.v, a.dx * b.v + a.v * b.dx, a.dy * b.v + a.v * b.dy};
}
inline Dual operator/(Dual a, double b) { return {a.v / b, a.dx / b, a.dy / b}; }
inline Dual operator/(Dual a, Dual b) {
  const double inv = 1.0 / b.v;
  return {a.v * inv, (a.dx - a.v * inv * b.dx) * inv, (a.dy - a.v * inv * b.dy) * inv};
}
/* exp() of arguments far below zero takes libm's slow underflow path; the face's Gaussians
 * are evaluated far from their centres all the time, and exp(-60) is 0 at this precision. */
inline double exp(double a) { return a < -60 ? 0.0 : std::exp(a); }
inline Dual exp(Dual a) {
  const double e = exp(a.v);
  return {e, e * a.dx, e * a.dy};
}
inline double value(double a) { return a; }
inline double value(const Dual &a) { return a.v; }

/* C1 smoothstep on [0, 1]: 0 below, 1 above. */
template <class T>
T smoothstep(T u) {
  if (value(u) <= 0) return T(0.0);
  if (value(u) >= 1) return T(1.0);
  return u * u * (T(3.0) - u * 2.0);
}
template <class T>
T gauss2(T a, double sa, T b, double sb) {
  return exp(-(a * a) / (2 * sa * sa) - (b * b) / (2 * sb * sb));
}
template <class T>
T sq(T a) {
  return a * a;
}

/* D of the unit face (face_scale 1), mm; see rig_scene.h. */
template <class T>
T unit_face(T x, T y) {
  T d = x * x / 160.0 + y * y / 300.0;                       /* head curvature */
  d = d + gauss2(x - 31.0, 12, y + 10.0, 8) * 11.0;          /* eye sockets */
  d = d + gauss2(x + 31.0, 12, y + 10.0, 8) * 11.0;
  d = d - gauss2(x, 35, y + 28.0, 6) * 3.0;                  /* brow ridge */
  d = d - gauss2(x - 40.0, 16, y - 22.0, 16) * 5.0;          /* cheeks */
  d = d - gauss2(x + 40.0, 16, y - 22.0, 16) * 5.0;
  d = d - gauss2(x, 16, y - 45.0, 4) * 4.0;                  /* lips */
  d = d + gauss2(x, 14, y - 45.0, 1.2) * 2.0;                /* mouth groove */
  d = d - gauss2(x, 18, y - 80.0, 12) * 5.0;                 /* chin */
  /* nose: a ridge from the bridge (y = -30) to the tip (y = 20), 21 mm high, steep sides
   * (exp(-q^8) across) and a steep underside (exp(-(y - 20)^4 / 4.5^4)) */
  const T rise = smoothstep((y + 30.0) / 50.0);
  T height = (rise * 0.85 + 0.15) * 21.0;
  if (value(y) < -30) height = height * exp(-sq((y + 30.0) / 10.0));
  if (value(y) > 20) height = height * exp(-sq(sq((y - 20.0) / 4.5)));
  const T half_width = rise * 4.0 + 6.0;
  const T q = sq(sq(x * x / (half_width * half_width)));     /* (x / w)^8 */
  d = d - height * exp(-q);
  return d;
}

constexpr double kOvalA = 78, kOvalB = 110; /* region of interest semi-axes at scale 1, mm */
constexpr double kOvalCut = 1.15;           /* the face ends at this multiple of the oval */

/* ---- random numbers ----------------------------------------------------------------------- */

inline uint64_t mix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
/* A standard normal number from a counter (Box-Muller on two hashed uniforms). */
inline double hashed_normal(uint64_t key) {
  const uint64_t a = mix64(key), b = mix64(a ^ 0x5851f42d4c957f2dull);
  const double u1 = (double(a >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  const double u2 = double(b >> 11) * (1.0 / 9007199254740992.0);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2 * M_PI * u2);
}

/* ---- a band-limited texture on a grid, Catmull-Rom interpolated -------------------------- */

struct Texture {
  double x0 = 0, y0 = 0, step = 1; /* texel (0, 0) at (x0, y0), mm */
  int w = 0, h = 0;
  std::vector<float> t;

  /* Unit-variance difference of Gaussians of white noise, peaking at `wavelength` mm. */
  void make(double xmin, double xmax, double ymin, double ymax, double texel, double wavelength,
            uint64_t seed) {
    step = texel;
    x0 = xmin;
    y0 = ymin;
    w = int(std::ceil((xmax - xmin) / texel)) + 4;
    h = int(std::ceil((ymax - ymin) / texel)) + 4;
    cv::Mat noise(h, w, CV_32F);
    cv::RNG rng(seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
    /* DoG with sigma2 = 2 sigma1 peaks at f = sqrt(ln 4 / (6 pi^2 sigma1^2)) = 0.153 / sigma1 */
    const double sigma1 = wavelength * 0.153 / texel;
    cv::Mat a, b;
    cv::GaussianBlur(noise, a, cv::Size(0, 0), sigma1, sigma1, cv::BORDER_REFLECT);
    cv::GaussianBlur(noise, b, cv::Size(0, 0), 2 * sigma1, 2 * sigma1, cv::BORDER_REFLECT);
    cv::Mat dog = a - b;
    cv::Scalar mean, stddev;
    cv::meanStdDev(dog, mean, stddev);
    dog = (dog - mean[0]) / std::max(stddev[0], 1e-12);
    t.assign(dog.begin<float>(), dog.end<float>());
  }

  double at(double x, double y) const {
    const double gx = (x - x0) / step, gy = (y - y0) / step;
    const double fx0 = std::floor(gx), fy0 = std::floor(gy);
    const int ix = int(fx0), iy = int(fy0);
    if (ix < 1 || iy < 1 || ix > w - 3 || iy > h - 3) return 0;
    const double fx = gx - fx0, fy = gy - fy0;
    double wx[4], wy[4];
    catmull_rom(fx, wx);
    catmull_rom(fy, wy);
    double sum = 0;
    for (int j = 0; j < 4; ++j) {
      const float *row = &t[size_t(iy - 1 + j) * size_t(w) + size_t(ix - 1)];
      sum += wy[j] * (wx[0] * row[0] + wx[1] * row[1] + wx[2] * row[2] + wx[3] * row[3]);
    }
    return sum;
  }
  static void catmull_rom(double f, double *wt) {
    const double f2 = f * f, f3 = f2 * f;
    wt[0] = 0.5 * (-f3 + 2 * f2 - f);
    wt[1] = 0.5 * (3 * f3 - 5 * f2 + 2);
    wt[2] = 0.5 * (-3 * f3 + 4 * f2 + f);
    wt[3] = 0.5 * (f3 - f2);
  }
};

/* ---- local Lipschitz bound of D: a max-pyramid of |grad D| over square cells --------------- */

struct SlopeBound {
  double x0 = 0, y0 = 0, cell = 2; /* level 0 cell (0, 0) covers [x0, x0 + cell) x ... */
  struct Level {
    int w = 0, h = 0;
    std::vector<float> max_slope;
  };
  std::vector<Level> levels;
  double global = 0;

  /* Max of |grad D| over the cells that a disc of radius r around (x, y) can touch. */
  double query(double x, double y, double r) const {
    size_t level = 0;
    double size = cell;
    while (level + 1 < levels.size() && size < 2 * r) {
      ++level;
      size *= 2;
    }
    if (size < 2 * r) return global;
    const Level &l = levels[level];
    const int i0 = int(std::floor((x - r - x0) / size)), i1 = int(std::floor((x + r - x0) / size));
    const int j0 = int(std::floor((y - r - y0) / size)), j1 = int(std::floor((y + r - y0) / size));
    if (i0 < 0 || j0 < 0 || i1 >= l.w || j1 >= l.h) return global;
    double m = 0;
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) m = std::max(m, double(l.max_slope[size_t(j) * size_t(l.w) + size_t(i)]));
    return m;
  }
};

struct Hit {
  double s = HUGE_VAL;          /* distance along the unit ray, mm */
  uint8_t surface = kRigNothing;
  Eigen::Vector3d point_ref;    /* reference frame */
  double x_s = 0, y_s = 0;      /* subject frame (face) or board frame (board) */
  Eigen::Vector3d normal{0, 0, -1}; /* board: its normal towards the rig */
};

}  // namespace

const char *to_string(RigSceneMode mode) {
  return mode == RigSceneMode::Face ? "face" : "checkerboard";
}

Eigen::Isometry3d RigBoardPose::board_to_reference() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = (Eigen::AngleAxisd(pan_deg * kDeg, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(tilt_deg * kDeg, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  t.translation() = Eigen::Vector3d(x_mm, y_mm, z_mm);
  return t;
}

/* ---- the rig -------------------------------------------------------------------------------- */

Rig synthetic_plus_rig(double baseline_mm, double toe_in_deg) {
  struct Spec {
    const char *name;
    double cx, cy, cz;      /* centre, in units of the baseline for x/y; z in mm */
    double roll_deg;        /* mounting error about the optical axis */
    double f, ppx, ppy;     /* focal length and principal point offset from the centre, px */
    double k1, k2, p1, p2;
  };
  /* 001 measured translations of 73.7-75.1 mm, off-axis -1.2..0.7 mm, z 4.3 and 5.2 mm for
   * the angled cameras and rotations below 6 deg: the same kind of imperfections here. */
  const Spec specs[5] = {
      {"centre", 0, 0, 0, 0, 700.0, 1.8, -1.2, -0.100, 0.060, 0.0004, -0.0003},
      {"left", -1, 0.008, 0.4, 0.4, 702.5, -2.1, 0.9, -0.095, 0.052, -0.0002, 0.0005},
      {"right", 1, -0.006, -0.6, -0.3, 698.0, 1.2, 2.0, -0.108, 0.066, 0.0003, 0.0001},
      {"top", 0.007, -1, 4.3, 0.6, 701.2, 0.5, -2.4, -0.098, 0.058, -0.0004, -0.0002},
      {"bottom", -0.004, 1, 5.2, -0.5, 699.4, -1.0, 1.5, -0.103, 0.063, 0.0001, 0.0004},
  };
  Rig rig;
  rig.comment = "synthetic 001 rig (laser3d::synthetic_plus_rig): the truth of the rig scene";
  const double aim_z = toe_in_deg > 0 ? baseline_mm / std::tan(toe_in_deg * kDeg) : 0;
  for (const Spec &s : specs) {
    RigCamera c;
    c.name = s.name;
    c.camera = CameraModel::ideal(640, 480, s.f, 319.5 + s.ppx, 239.5 + s.ppy);
    c.camera.dist = {s.k1, s.k2, s.p1, s.p2, 0, 0, 0, 0};
    c.camera.num_coefficients = 5;
    const Eigen::Vector3d centre(s.cx * baseline_mm, s.cy * baseline_mm, s.cz);
    Eigen::Matrix3d camera_to_reference = Eigen::Matrix3d::Identity();
    if (s.cx != 0 || s.cy != 0) {
      /* toe-in: the optical axis points at (0, 0, aim_z), the x axis stays horizontal */
      const Eigen::Vector3d z =
          toe_in_deg > 0 ? (Eigen::Vector3d(0, 0, aim_z) - centre).normalized() : Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z).normalized();
      const Eigen::Vector3d y = z.cross(x);
      camera_to_reference.col(0) = x;
      camera_to_reference.col(1) = y;
      camera_to_reference.col(2) = z;
      camera_to_reference = camera_to_reference * Eigen::AngleAxisd(s.roll_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    }
    c.rotation = camera_to_reference.transpose();
    c.translation_mm = -c.rotation * centre;
    rig.cameras.push_back(c);
  }
  return rig;
}

std::vector<RigBoardPose> default_board_poses(const Rig &rig, int width, int height, int cols, int rows,
                                              double square_mm, double margin_mm) {
  std::vector<RigBoardPose> poses;
  const double half_w = 0.5 * (cols + 1) * square_mm, half_h = 0.5 * (rows + 1) * square_mm;
  (void)margin_mm;
  std::vector<CameraModel> cams;
  for (const RigCamera &c : rig.cameras) cams.push_back(c.camera.scaled_to(width, height));
  const double depths[3] = {430, 520, 620};
  int k = 0;
  for (double z : depths)
    for (int iy = -1; iy <= 1; ++iy)
      for (int ix = -1; ix <= 1; ++ix, ++k) {
        RigBoardPose p;
        p.z_mm = z;
        p.x_mm = ix * 0.09 * z;
        p.y_mm = iy * 0.07 * z;
        /* turned towards the middle camera, plus an alternating extra angle (001: 30-45 deg
         * in total, here 20-35 deg so that all five cameras see every corner) */
        const double extra = (k % 2 ? 1 : -1) * 12.0;
        p.pan_deg = -std::atan2(p.x_mm, z) / kDeg + (ix == 0 ? extra : ix * 14.0);
        p.tilt_deg = std::atan2(p.y_mm, z) / kDeg + (iy == 0 ? -extra * 0.8 : -iy * 12.0);
        const Eigen::Isometry3d b2r = p.board_to_reference();
        bool visible = true;
        for (size_t c = 0; c < cams.size() && visible; ++c) {
          const Eigen::Isometry3d r2c = rig.cameras[c].reference_to_camera();
          for (int j = 0; j < rows && visible; ++j)
            for (int i = 0; i < cols && visible; ++i) {
              const Eigen::Vector3d q((i - 0.5 * (cols - 1)) * square_mm, (j - 0.5 * (rows - 1)) * square_mm, 0);
              const auto px = cams[c].project(r2c * (b2r * q));
              visible = px && px->x() > 10 && px->y() > 10 && px->x() < width - 11 && px->y() < height - 11;
            }
          /* the whole board (with its squares) must also face the camera */
          const Eigen::Vector3d n = b2r.linear().col(2);
          const Eigen::Vector3d to_camera = rig.cameras[c].centre_mm() - b2r.translation();
          if (n.dot(to_camera) > 0) visible = false; /* board z axis points away from the rig */
          (void)half_w;
          (void)half_h;
        }
        if (visible) poses.push_back(p);
      }
  return poses;
}

RigSceneParams RigSceneParams::defaults(RigSceneMode mode) {
  RigSceneParams p;
  p.mode = mode;
  p.rig = synthetic_plus_rig(p.baseline_mm, p.toe_in_deg);
  if (mode == RigSceneMode::Checkerboard)
    p.board_poses = default_board_poses(p.rig, p.width, p.height, p.board_cols, p.board_rows,
                                        p.board_square_mm, p.board_margin_mm);
  return p;
}

void RigSceneParams::validate() const {
  auto range = [](const char *name, double v, double lo, double hi) {
    if (!(v >= lo && v <= hi)) {
      std::ostringstream s;
      s << "rig scene: " << name << " = " << v << " is outside [" << lo << ", " << hi << "]";
      throw std::invalid_argument(s.str());
    }
  };
  range("width", width, 16, 4096);
  range("height", height, 16, 4096);
  rig.validate();
  range("distance_mm", distance_mm, 150, 2000);
  range("offset_x_mm", offset_x_mm, -500, 500);
  range("offset_y_mm", offset_y_mm, -500, 500);
  if (!velocity_mm_s.allFinite()) throw std::invalid_argument("rig scene: velocity_mm_s is not finite");
  range("face_scale", face_scale, 0.5, 2);
  range("texture_scale_mm", texture_scale_mm, 0.3, 50);
  range("texture_contrast", texture_contrast, 0, 1);
  range("face_albedo", face_albedo, 0, 1);
  range("patch_width_mm", patch_width_mm, 0, 100);
  range("patch_height_mm", patch_height_mm, 0, 100);
  range("background_mm", background_mm, distance_mm + 100, 20000);
  range("background_albedo", background_albedo, 0, 1);
  range("background_contrast", background_contrast, 0, 1);
  range("illumination", illumination, 0, 1000);
  range("ambient", ambient, 0, 1);
  if (!light_mm.allFinite()) throw std::invalid_argument("rig scene: light_mm is not finite");
  if (gains.size() < rig.cameras.size() || offsets.size() < rig.cameras.size())
    throw std::invalid_argument("rig scene: gains and offsets need one value per camera (" +
                                std::to_string(rig.cameras.size()) + ")");
  for (double g : gains) range("gains", g, 0.1, 10);
  for (double o : offsets) range("offsets", o, -50, 50);
  range("vignetting", vignetting, 0, 0.9);
  range("read_noise", read_noise, 0, 50);
  range("shot_noise", shot_noise, 0, 1);
  range("samples", samples, 1, 8);
  range("edge_samples", edge_samples, 1, 16);
  range("threads", threads, 0, 64);
  if (mode == RigSceneMode::Checkerboard) {
    range("board_cols", board_cols, 2, 40);
    range("board_rows", board_rows, 2, 40);
    range("board_square_mm", board_square_mm, 1, 500);
    range("board_margin_mm", board_margin_mm, 0, 500);
    if (board_poses.empty()) throw std::invalid_argument("rig scene: checkerboard mode needs board_poses");
    if (view_interval_ns <= 0) throw std::invalid_argument("rig scene: view_interval_ns must be > 0");
  }
}

/* ---- the scene ------------------------------------------------------------------------------ */

struct RigScene::Impl {
  RigSceneParams p;
  Rig rig;                              /* scaled to width x height */
  std::vector<Eigen::Matrix3d> cam_to_ref;
  std::vector<Eigen::Vector3d> centre;
  /* normalised undistorted coordinates of every pixel corner, (W + 1) x (H + 1) per camera */
  std::vector<std::vector<Eigen::Vector2f>> corner_rays;
  Texture skin, wall;
  SlopeBound slope;
  double d_min = 0, d_max = 0;          /* range of D over the face, mm */
  double oval_a = kOvalA, oval_b = kOvalB;
  std::vector<Eigen::Isometry3d> boards; /* board -> reference */

  double face(double x, double y) const {
    const double s = p.face_scale;
    return s * unit_face(x / s, y / s);
  }
  Dual face_grad(double x, double y) const {
    const double s = p.face_scale;
    const Dual d = unit_face(Dual(x / s, 1.0 / s, 0), Dual(y / s, 0, 1.0 / s));
    return {s * d.v, s * d.dx, s * d.dy};
  }
  bool in_face(double x, double y) const {
    return sq(x / oval_a) + sq(y / oval_b) <= kOvalCut * kOvalCut;
  }
  bool in_roi(double x, double y) const { return sq(x / oval_a) + sq(y / oval_b) <= 1.0; }
  /* 1 inside the untextured patch, 0 outside, blended over 1 mm at its edge */
  double patch_weight(double x, double y) const {
    if (p.patch_width_mm <= 0 || p.patch_height_mm <= 0) return 0;
    const double a = 0.5 * p.patch_width_mm * p.face_scale, b = 0.5 * p.patch_height_mm * p.face_scale;
    const double cy = -60 * p.face_scale;
    const double r = std::sqrt(sq(x / a) + sq((y - cy) / b)); /* 1 on the edge */
    const double edge = 1.0 / std::min(a, b);                  /* 1 mm in units of r */
    return 1.0 - std::clamp((r - 1.0 + edge) / edge, 0.0, 1.0);
  }

  Eigen::Vector3d origin(int64_t t_ns) const {
    return Eigen::Vector3d(p.offset_x_mm, p.offset_y_mm, p.distance_mm) + p.velocity_mm_s * (double(t_ns) * 1e-9);
  }

  void build_slope_bound() {
    const double cell = 2.0;
    const double xr = kOvalCut * oval_a + cell, yr = kOvalCut * oval_b + cell;
    slope.x0 = -xr;
    slope.y0 = -yr;
    slope.cell = cell;
    SlopeBound::Level l0;
    l0.w = int(std::ceil(2 * xr / cell));
    l0.h = int(std::ceil(2 * yr / cell));
    l0.max_slope.assign(size_t(l0.w) * size_t(l0.h), 0.f);
    const int n = 6; /* samples per cell side, edges included: spacing 0.4 mm */
    const double h = cell / (n - 1);
    d_min = HUGE_VAL;
    d_max = -HUGE_VAL;
    for (int j = 0; j < l0.h; ++j)
      for (int i = 0; i < l0.w; ++i) {
        double m = 0, change = 0;
        Dual prev_row[n];
        for (int b = 0; b < n; ++b) {
          Dual prev;
          for (int a = 0; a < n; ++a) {
            const double x = slope.x0 + i * cell + a * h, y = slope.y0 + j * cell + b * h;
            const Dual g = face_grad(x, y);
            m = std::max(m, std::hypot(g.dx, g.dy));
            if (a > 0) change = std::max(change, std::hypot(g.dx - prev.dx, g.dy - prev.dy));
            if (b > 0) change = std::max(change, std::hypot(g.dx - prev_row[a].dx, g.dy - prev_row[a].dy));
            prev = g;
            prev_row[a] = g;
            if (in_face(x, y)) {
              d_min = std::min(d_min, g.v);
              d_max = std::max(d_max, g.v);
            }
          }
        }
        /* between samples the gradient changes by at most about the largest change between
         * neighbours; the 1.25 factor and the margin make the bound safe */
        l0.max_slope[size_t(j) * size_t(l0.w) + size_t(i)] = float(1.25 * (m + change) + 0.05);
      }
    slope.levels.push_back(l0);
    while (slope.levels.back().w > 1 || slope.levels.back().h > 1) {
      const SlopeBound::Level &f = slope.levels.back();
      SlopeBound::Level c;
      c.w = (f.w + 1) / 2;
      c.h = (f.h + 1) / 2;
      c.max_slope.assign(size_t(c.w) * size_t(c.h), 0.f);
      for (int j = 0; j < f.h; ++j)
        for (int i = 0; i < f.w; ++i) {
          float &m = c.max_slope[size_t(j / 2) * size_t(c.w) + size_t(i / 2)];
          m = std::max(m, f.max_slope[size_t(j) * size_t(f.w) + size_t(i)]);
        }
      slope.levels.push_back(std::move(c));
    }
    slope.global = slope.levels.back().max_slope[0];
    d_min -= 0.5; /* sampling margin: the slope bound times half the spacing is far below this */
    d_max += 0.5;
  }

  /* First intersection of the ray o + s d (subject frame, |d| = 1, d.z > 0) with the face
   * surface, for s in [s_min, s_max]; HUGE_VAL if none. */
  double intersect_face(const Eigen::Vector3d &o, const Eigen::Vector3d &d, double s_max) const {
    if (!(d.z() > 1e-9)) return HUGE_VAL;
    /* the ray's (x, y) inside the oval cut: a quadratic in s */
    const double A = sq(d.x() / oval_a) + sq(d.y() / oval_b);
    const double B = 2 * (o.x() * d.x() / sq(oval_a) + o.y() * d.y() / sq(oval_b));
    const double C = sq(o.x() / oval_a) + sq(o.y() / oval_b) - kOvalCut * kOvalCut;
    double s_in = -HUGE_VAL, s_out = HUGE_VAL;
    if (A > 1e-300) {
      const double disc = B * B - 4 * A * C;
      if (disc <= 0) return HUGE_VAL;
      const double r = std::sqrt(disc);
      s_in = (-B - r) / (2 * A);
      s_out = (-B + r) / (2 * A);
    } else if (C > 0) {
      return HUGE_VAL;
    }
    double s_lo = std::max({s_in, 0.0, (d_min - o.z()) / d.z()});
    const double s_hi = std::min({s_out, s_max, (d_max - o.z()) / d.z()});
    if (!(s_lo < s_hi)) return HUGE_VAL;
    auto gap = [&](double s) { /* > 0 in front of the surface */
      return face(o.x() + s * d.x(), o.y() + s * d.y()) - (o.z() + s * d.z());
    };
    double s = s_lo, g = gap(s);
    if (g <= 0) return s; /* entering through the cliff at the oval's edge */
    const double dxy = std::hypot(d.x(), d.y());
    double s_prev = s, g_prev = g;
    for (int it = 0; it < 4000; ++it) {
      if (g < 1e-5) return s;
      /* a safe step: within it the ray moves at most g |d_xy| / d_z sideways */
      const double reach = g * dxy / d.z() + 1e-9;
      const double lip = slope.query(o.x() + s * d.x(), o.y() + s * d.y(), reach);
      const double safe = g / (lip * dxy + d.z());
      /* near the surface, try to bracket the root with a secant step */
      if (g < 0.05 && it > 0 && g_prev > g) {
        const double predicted = g * (s - s_prev) / (g_prev - g);
        const double trial = 1.5 * predicted + 1e-6;
        if (trial < 0.5) {
          const double sb = s + trial;
          if (sb > s_hi) return HUGE_VAL;
          const double gb = gap(sb);
          if (gb <= 0) {
            /* Illinois regula falsi on [s, sb] */
            double a = s, ga = g, b = sb, gb2 = gb;
            int side = 0;
            for (int k = 0; k < 60; ++k) {
              const double c = (a * gb2 - b * ga) / (gb2 - ga);
              const double gc = gap(c);
              if (std::abs(gc) < 1e-6 || b - a < 1e-7) return c;
              if (gc > 0) {
                a = c;
                ga = gc;
                if (side == 1) gb2 *= 0.5;
                side = 1;
              } else {
                b = c;
                gb2 = gc;
                if (side == -1) ga *= 0.5;
                side = -1;
              }
            }
            return 0.5 * (a + b);
          }
          /* no sign change: the secant landed in front of the surface, continue safely */
        }
      }
      s_prev = s;
      g_prev = g;
      s += safe;
      if (s > s_hi) return HUGE_VAL;
      g = gap(s);
      if (g <= 0) return s; /* cannot happen with a safe step; guards rounding */
    }
    return s;
  }

  /* First hit of the ray from `from` (reference frame) along unit `dir` at time t. */
  Hit cast(const Eigen::Vector3d &from, const Eigen::Vector3d &dir, int64_t t_ns, int board_view) const {
    Hit hit;
    if (dir.z() > 1e-12) {
      const double s_bg = (p.background_mm - from.z()) / dir.z();
      if (s_bg > 0) {
        hit.s = s_bg;
        hit.surface = kRigBackground;
      }
    }
    if (p.mode == RigSceneMode::Face) {
      const Eigen::Vector3d o = from - origin(t_ns);
      const double s = intersect_face(o, dir, hit.s);
      if (s < hit.s) {
        hit.s = s;
        hit.x_s = o.x() + s * dir.x();
        hit.y_s = o.y() + s * dir.y();
        hit.surface = !in_roi(hit.x_s, hit.y_s) ? kRigHead : patch_weight(hit.x_s, hit.y_s) > 0.5 ? kRigPatch : kRigFace;
      }
    } else if (board_view >= 0) {
      const Eigen::Isometry3d &b2r = boards[size_t(board_view)];
      const Eigen::Vector3d ob = b2r.inverse() * from, db = b2r.linear().transpose() * dir;
      if (std::abs(db.z()) > 1e-12) {
        const double s = -ob.z() / db.z();
        if (s > 0 && s < hit.s) {
          const double x = ob.x() + s * db.x(), y = ob.y() + s * db.y();
          const double hw = 0.5 * (p.board_cols + 1) * p.board_square_mm + p.board_margin_mm;
          const double hh = 0.5 * (p.board_rows + 1) * p.board_square_mm + p.board_margin_mm;
          if (std::abs(x) <= hw && std::abs(y) <= hh) {
            hit.s = s;
            hit.surface = kRigBoard;
            hit.x_s = x;
            hit.y_s = y;
            hit.normal = -b2r.linear().col(2);
          }
        }
      }
    }
    if (hit.surface != kRigNothing) hit.point_ref = from + hit.s * dir;
    return hit;
  }

  /* Albedo class for anti-aliasing decisions on the board: 0 margin/white, 1 black. */
  int board_square(double x, double y) const {
    const double q = p.board_square_mm;
    const double hx = 0.5 * (p.board_cols + 1) * q, hy = 0.5 * (p.board_rows + 1) * q;
    if (std::abs(x) >= hx || std::abs(y) >= hy) return 0;
    const int i = int(std::floor((x + hx) / q)), j = int(std::floor((y + hy) / q));
    return ((i + j) % 2 == 0) ? 1 : 0; /* the corner squares are black */
  }

  double shading(const Eigen::Vector3d &point, const Eigen::Vector3d &normal) const {
    const Eigen::Vector3d l = (p.light_mm - point).normalized();
    return p.ambient + (1 - p.ambient) * std::max(0.0, normal.dot(l));
  }

  /* Radiance (DN before gain) of a hit. */
  double radiance(const Hit &h) const {
    switch (h.surface) {
      case kRigBackground: {
        const double a = p.background_albedo * (1 + p.background_contrast * wall.at(h.point_ref.x(), h.point_ref.y()));
        return p.illumination * std::max(0.0, a) * shading(h.point_ref, Eigen::Vector3d(0, 0, -1));
      }
      case kRigHead:
      case kRigFace:
      case kRigPatch: {
        const Dual g = face_grad(h.x_s, h.y_s);
        const Eigen::Vector3d n = Eigen::Vector3d(g.dx, g.dy, -1).normalized();
        const double texture = (1 - patch_weight(h.x_s, h.y_s)) * skin.at(h.x_s, h.y_s);
        const double a = std::clamp(p.face_albedo * (1 + p.texture_contrast * texture), 0.02, 1.0);
        return p.illumination * a * shading(h.point_ref, n);
      }
      case kRigBoard: {
        const double a = board_square(h.x_s, h.y_s) ? p.board_black : p.board_white;
        return p.illumination * a * shading(h.point_ref, h.normal);
      }
      default:
        return 0;
    }
  }

  template <class Fn>
  void parallel_rows(int rows, Fn &&fn) const {
    int n = p.threads > 0 ? p.threads : int(std::thread::hardware_concurrency());
    n = std::clamp(n, 1, 64);
    if (n == 1 || rows < 2 * n) {
      fn(0, rows);
      return;
    }
    std::vector<std::thread> pool;
    /* interleaved blocks of rows: the face is not uniform in cost */
    const int block = 8;
    std::atomic<int> next{0};
    for (int k = 0; k < n; ++k)
      pool.emplace_back([&] {
        for (;;) {
          const int b = next.fetch_add(block);
          if (b >= rows) break;
          fn(b, std::min(rows, b + block));
        }
      });
    for (std::thread &t : pool) t.join();
  }
};

RigScene::RigScene(const RigSceneParams &params) : impl_(std::make_unique<Impl>()) {
  params.validate();
  Impl &m = *impl_;
  m.p = params;
  m.rig = params.rig;
  for (RigCamera &c : m.rig.cameras) c.camera = c.camera.scaled_to(params.width, params.height);
  m.oval_a = kOvalA * params.face_scale;
  m.oval_b = kOvalB * params.face_scale;
  const int W = params.width, H = params.height;
  for (const RigCamera &c : m.rig.cameras) {
    m.cam_to_ref.push_back(c.rotation.transpose());
    m.centre.push_back(c.centre_mm());
  }
  m.corner_rays.resize(m.rig.cameras.size());
  for (size_t i = 0; i < m.rig.cameras.size(); ++i) {
    std::vector<Eigen::Vector2f> &rays = m.corner_rays[i];
    rays.assign(size_t(W + 1) * size_t(H + 1), Eigen::Vector2f(NAN, NAN));
    const CameraModel &cam = m.rig.cameras[i].camera;
    m.parallel_rows(H + 1, [&](int r0, int r1) {
      for (int v = r0; v < r1; ++v)
        for (int u = 0; u <= W; ++u) {
          const auto n = cam.pixel_to_normalized(Eigen::Vector2d(u - 0.5, v - 0.5));
          if (n) rays[size_t(v) * size_t(W + 1) + size_t(u)] = n->cast<float>();
        }
    });
  }
  if (params.mode == RigSceneMode::Face) {
    const double xr = kOvalCut * m.oval_a + 4, yr = kOvalCut * m.oval_b + 4;
    m.skin.make(-xr, xr, -yr, yr, std::min(0.25, params.texture_scale_mm / 8), params.texture_scale_mm,
                uint64_t(params.seed) * 2 + 1);
    m.build_slope_bound();
  } else {
    for (const RigBoardPose &b : params.board_poses) m.boards.push_back(b.board_to_reference());
  }
  /* the wall: what the cameras can see of it (their image borders cast onto it), texture
   * wavelength scaled with the distance so that it looks alike in the images */
  double x_lo = HUGE_VAL, x_hi = -HUGE_VAL, y_lo = HUGE_VAL, y_hi = -HUGE_VAL;
  for (size_t i = 0; i < m.rig.cameras.size(); ++i)
    for (int k = 0; k <= 40; ++k) {
      const double f = k / 40.0;
      const Eigen::Vector2d border[4] = {{f * W, 0}, {f * W, H}, {0, f * H}, {W, f * H}};
      for (const Eigen::Vector2d &b : border) {
        const Eigen::Vector2f n = m.corner_rays[i][size_t(std::lround(b.y())) * size_t(W + 1) + size_t(std::lround(b.x()))];
        if (!n.allFinite()) continue;
        const Eigen::Vector3d dir = m.cam_to_ref[i] * Eigen::Vector3d(n.x(), n.y(), 1);
        if (!(dir.z() > 1e-6)) continue;
        const Eigen::Vector3d q = m.centre[i] + dir * ((params.background_mm - m.centre[i].z()) / dir.z());
        x_lo = std::min(x_lo, q.x());
        x_hi = std::max(x_hi, q.x());
        y_lo = std::min(y_lo, q.y());
        y_hi = std::max(y_hi, q.y());
      }
    }
  const double wall_wavelength = params.texture_scale_mm * params.background_mm / params.distance_mm;
  m.wall.make(x_lo - 20, x_hi + 20, y_lo - 20, y_hi + 20, std::max(0.25, wall_wavelength / 6), wall_wavelength,
              uint64_t(params.seed) * 2 + 2);
}

RigScene::~RigScene() = default;

const RigSceneParams &RigScene::params() const { return impl_->p; }
const Rig &RigScene::rig() const { return impl_->rig; }
int RigScene::camera_count() const { return impl_->rig.size(); }

int RigScene::board_view_at(int64_t time_ns) const {
  const Impl &m = *impl_;
  if (m.p.mode != RigSceneMode::Checkerboard || m.boards.empty()) return -1;
  const int64_t k = time_ns >= 0 ? time_ns / m.p.view_interval_ns : 0;
  return int(k % int64_t(m.boards.size()));
}

Eigen::Isometry3d RigScene::board_to_reference(int view) const { return impl_->boards.at(size_t(view)); }

std::vector<RigCorner> RigScene::corners(int camera, int view) const {
  const Impl &m = *impl_;
  std::vector<RigCorner> out;
  const Eigen::Isometry3d b2c = m.rig.cameras.at(size_t(camera)).reference_to_camera() * m.boards.at(size_t(view));
  for (int j = 0; j < m.p.board_rows; ++j)
    for (int i = 0; i < m.p.board_cols; ++i) {
      RigCorner c;
      c.i = i;
      c.j = j;
      c.board_mm = Eigen::Vector3d((i - 0.5 * (m.p.board_cols - 1)) * m.p.board_square_mm,
                                   (j - 0.5 * (m.p.board_rows - 1)) * m.p.board_square_mm, 0);
      const auto px = m.rig.cameras[size_t(camera)].camera.project(b2c * c.board_mm);
      c.pixel = px ? *px : Eigen::Vector2d(NAN, NAN);
      out.push_back(c);
    }
  return out;
}

Eigen::Vector3d RigScene::subject_origin(int64_t time_ns) const { return impl_->origin(time_ns); }

double RigScene::face_depth(double x_mm, double y_mm) const {
  return impl_->in_face(x_mm, y_mm) ? impl_->face(x_mm, y_mm) : kNaN;
}

bool RigScene::in_region_of_interest(double x_mm, double y_mm) const { return impl_->in_roi(x_mm, y_mm); }

RigView RigScene::render(int camera, int64_t time_ns) const {
  const Impl &m = *impl_;
  if (camera < 0 || camera >= camera_count())
    throw std::out_of_range("rig scene: camera " + std::to_string(camera) + " does not exist (" +
                            std::to_string(camera_count()) + " cameras)");
  const int W = m.p.width, H = m.p.height;
  RigView view;
  view.camera = camera;
  view.width = W;
  view.height = H;
  view.time_ns = time_ns;
  view.board_view = board_view_at(time_ns);
  view.luma.assign(size_t(W) * size_t(H), 0.f);
  view.depth_mm.assign(size_t(W) * size_t(H), NAN);
  view.surface.assign(size_t(W) * size_t(H), kRigNothing);
  const std::vector<Eigen::Vector2f> &rays = m.corner_rays[size_t(camera)];
  const Eigen::Matrix3d &c2r = m.cam_to_ref[size_t(camera)];
  const Eigen::Vector3d &from = m.centre[size_t(camera)];
  const CameraModel &cam = m.rig.cameras[size_t(camera)].camera;
  const double gain = m.p.gains[size_t(camera)], offset = m.p.offsets[size_t(camera)];
  const double corner_r2 = std::max(sq(cam.cx + 0.5), sq(W - 0.5 - cam.cx)) + std::max(sq(cam.cy + 0.5), sq(H - 0.5 - cam.cy));
  const uint64_t noise_key = mix64(mix64(uint64_t(m.p.seed) ^ (uint64_t(camera) << 56)) ^ uint64_t(time_ns));
  const int view_index = view.board_view;

  m.parallel_rows(H, [&](int r0, int r1) {
    struct Sample {
      Hit hit;
      double radiance;
    };
    std::vector<Sample> samples;
    for (int v = r0; v < r1; ++v)
      for (int u = 0; u < W; ++u) {
        const Eigen::Vector2f &c00 = rays[size_t(v) * size_t(W + 1) + size_t(u)];
        const Eigen::Vector2f &c10 = rays[size_t(v) * size_t(W + 1) + size_t(u + 1)];
        const Eigen::Vector2f &c01 = rays[size_t(v + 1) * size_t(W + 1) + size_t(u)];
        const Eigen::Vector2f &c11 = rays[size_t(v + 1) * size_t(W + 1) + size_t(u + 1)];
        if (!c00.allFinite() || !c10.allFinite() || !c01.allFinite() || !c11.allFinite()) continue;
        auto ray_at = [&](double fu, double fv) { /* fu, fv in [0, 1] across the pixel */
          const Eigen::Vector2d n = ((1 - fv) * ((1 - fu) * c00 + fu * c10) + fv * ((1 - fu) * c01 + fu * c11)).cast<double>();
          return (c2r * Eigen::Vector3d(n.x(), n.y(), 1)).normalized();
        };
        auto shoot = [&](int k) {
          samples.clear();
          for (int b = 0; b < k; ++b)
            for (int a = 0; a < k; ++a) {
              const Hit h = m.cast(from, ray_at((a + 0.5) / k, (b + 0.5) / k), time_ns, view_index);
              samples.push_back(Sample{h, m.radiance(h)});
            }
        };
        shoot(m.p.samples);
        bool uniform = true;
        const Sample &first = samples.front();
        for (const Sample &s : samples) {
          if (s.hit.surface != first.hit.surface && !(s.hit.surface >= kRigHead && s.hit.surface <= kRigPatch &&
                                                      first.hit.surface >= kRigHead && first.hit.surface <= kRigPatch))
            uniform = false;
          if (std::abs(s.hit.s - first.hit.s) > 2.0) uniform = false;
          if (s.hit.surface == kRigBoard && first.hit.surface == kRigBoard &&
              m.board_square(s.hit.x_s, s.hit.y_s) != m.board_square(first.hit.x_s, first.hit.y_s))
            uniform = false;
        }
        if (!uniform && m.p.edge_samples > m.p.samples) shoot(m.p.edge_samples);
        double sum = 0;
        for (const Sample &s : samples) sum += s.radiance;
        const double radiance = sum / double(samples.size());
        /* the truth: the ray through the pixel centre */
        const Hit centre = m.cast(from, ray_at(0.5, 0.5), time_ns, view_index);
        const size_t idx = size_t(v) * size_t(W) + size_t(u);
        if (centre.surface != kRigNothing) {
          view.depth_mm[idx] = float((m.rig.cameras[size_t(camera)].reference_to_camera() * centre.point_ref).z());
          view.surface[idx] = centre.surface;
        }
        const double r2 = (sq(u - cam.cx) + sq(v - cam.cy)) / corner_r2;
        const double signal = gain * (1 - m.p.vignetting * r2) * radiance + offset;
        const double sigma = std::sqrt(sq(m.p.read_noise) + m.p.shot_noise * std::max(0.0, signal));
        const double dn = signal + sigma * hashed_normal(noise_key ^ mix64(idx));
        view.luma[idx] = float(std::clamp(dn, 0.0, 255.0));
      }
  });
  return view;
}

RigTruth RigScene::truth(int camera, int64_t time_ns, const CameraModel &grid, double margin_px) const {
  const Impl &m = *impl_;
  if (camera < 0 || camera >= camera_count())
    throw std::out_of_range("rig scene: camera " + std::to_string(camera) + " does not exist");
  RigTruth t;
  t.width = grid.width;
  t.height = grid.height;
  const size_t n = size_t(grid.width) * size_t(grid.height);
  t.depth_mm.assign(n, NAN);
  t.surface.assign(n, kRigNothing);
  t.seen_by.assign(n, 0);
  const Eigen::Matrix3d &c2r = m.cam_to_ref[size_t(camera)];
  const Eigen::Vector3d &from = m.centre[size_t(camera)];
  const int view_index = board_view_at(time_ns);
  m.parallel_rows(grid.height, [&](int r0, int r1) {
    for (int v = r0; v < r1; ++v)
      for (int u = 0; u < grid.width; ++u) {
        const auto ray = grid.ray(Eigen::Vector2d(u, v));
        if (!ray) continue;
        const Eigen::Vector3d dir = (c2r * *ray).normalized();
        const Hit h = m.cast(from, dir, time_ns, view_index);
        if (h.surface == kRigNothing) continue;
        const size_t idx = size_t(v) * size_t(grid.width) + size_t(u);
        t.depth_mm[idx] = float((m.rig.cameras[size_t(camera)].reference_to_camera() * h.point_ref).z());
        t.surface[idx] = h.surface;
        uint16_t seen = 0;
        for (int j = 0; j < camera_count(); ++j) {
          const RigCamera &cj = m.rig.cameras[size_t(j)];
          const Eigen::Vector3d pc = cj.reference_to_camera() * h.point_ref;
          const auto px = cj.camera.project(pc);
          if (!px || px->x() < -0.5 + margin_px || px->y() < -0.5 + margin_px ||
              px->x() > cj.camera.width - 0.5 - margin_px || px->y() > cj.camera.height - 0.5 - margin_px)
            continue;
          if (j == camera) {
            seen |= uint16_t(1u << j);
            continue;
          }
          const Eigen::Vector3d to = h.point_ref - m.centre[size_t(j)];
          const double dist = to.norm();
          const Hit back = m.cast(m.centre[size_t(j)], to / dist, time_ns, view_index);
          if (back.s >= dist - 0.01) seen |= uint16_t(1u << j);
        }
        t.seen_by[idx] = seen;
      }
  });
  return t;
}

DepthScore score_depth_map(const float *depth_mm, const RigTruth &truth, int min_views) {
  DepthScore s;
  double sum2 = 0, sum = 0;
  size_t rest = 0;
  const size_t n = size_t(truth.width) * size_t(truth.height);
  for (size_t i = 0; i < n; ++i) {
    const float d = depth_mm[i], t = truth.depth_mm[i];
    const bool has = std::isfinite(d) && d > 0;
    const uint8_t surface = truth.surface[i];
    const bool roi = surface == kRigFace || surface == kRigPatch;
    const double err = has && std::isfinite(t) ? double(d) - double(t) : kNaN;
    if (has) {
      ++s.valid_total;
      if (!(std::abs(err) <= 10)) ++s.gross_total;
    }
    if (surface == kRigBackground) {
      ++s.background;
      if (has) ++s.background_valid;
    }
    if (!roi) continue;
    ++s.roi;
    const bool occluded = __builtin_popcount(truth.seen_by[i]) < min_views;
    if (surface == kRigPatch) {
      ++s.patch;
      if (has) {
        ++s.patch_valid;
        if (!(std::abs(err) <= 3)) ++s.patch_wrong;
      }
    }
    if (occluded) {
      ++s.occluded;
      if (has) {
        ++s.occluded_valid;
        if (!(std::abs(err) <= 3)) ++s.occluded_wrong;
      }
    }
    if (!has) continue;
    ++s.roi_valid;
    const double a = std::abs(err);
    if (a <= 0.5) ++s.within_05;
    if (a <= 1) ++s.within_1;
    if (a <= 3) ++s.within_3;
    if (!(a <= 10)) {
      ++s.gross;
    } else {
      sum2 += err * err;
      sum += err;
      ++rest;
    }
  }
  s.rms_rest_mm = rest ? std::sqrt(sum2 / double(rest)) : 0;
  s.mean_rest_mm = rest ? sum / double(rest) : 0;
  return s;
}

std::vector<uint8_t> RigView::gray8() const {
  std::vector<uint8_t> out(luma.size());
  for (size_t i = 0; i < luma.size(); ++i) out[i] = uint8_t(int(std::clamp(luma[i], 0.f, 255.f) + 0.5f));
  return out;
}

std::vector<uint16_t> RigView::gray16() const {
  std::vector<uint16_t> out(luma.size());
  for (size_t i = 0; i < luma.size(); ++i)
    out[i] = uint16_t(int(std::clamp(luma[i] * 257.f, 0.f, 65535.f) + 0.5f));
  return out;
}

}  // namespace laser3d
