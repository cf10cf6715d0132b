// SPDX-License-Identifier: LGPL-2.1-or-later
/* The plane sweep driver; the method is described in plane_sweep.h, the hot loops are in
 * sweep_kernels_impl.h. */
#include "plane_sweep.h"

#include "sweep_kernels.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace multiviewstereo {

namespace {

std::atomic<int> g_choice{int(KernelChoice::Auto)};

const KernelTable &kernels() {
#if MULTIVIEWSTEREO_HAVE_AVX2
  static const bool has_avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  if (has_avx2 && g_choice.load() == int(KernelChoice::Auto)) return avx2_kernels();
#endif
  return portable_kernels();
}

std::string format_range(double a, double b) {
  std::ostringstream s;
  s << "[" << a << ", " << b << "] mm";
  return s.str();
}

struct Range {
  int32_t first = 1, last = 0; /* inclusive; first > last = empty */
};

}  // namespace

const char *to_string(Cost cost) { return cost == Cost::Zncc ? "zncc" : "sssd"; }

void select_kernels(KernelChoice choice) { g_choice.store(int(choice)); }
const char *kernel_path() { return kernels().name; }

struct PlaneSweep::Impl {
  SweepGeometry g;
  SweepSettings s;
  int views = 0;         /* M = N - 1 */
  int k = 1;             /* best views */
  int r = 4;             /* window radius */
  int erosion = 0;       /* how far a used sample stays inside its image's data */
  double zeta_near = 0, zeta_step = 0;
  int planes = 0;
  std::vector<ViewWindow> windows; /* [0] = reference */

  /* per frame: normalised images in window coordinates, eroded valid ranges per row */
  std::vector<std::vector<float>> normalised;
  std::vector<std::vector<Range>> valid;
  std::vector<uint8_t> texture_ok; /* reference, W x H */
  std::vector<float> sssd_weight;  /* reference, W x H: -1 / (2 local variance), sssd only */
  cv::Mat data, mean, mean2;
  /* slant correction: texture-weighted centroid of every reference window (plane_sweep.h) */
  cv::Mat centroid_x, centroid_y;
  void window_centroids();
  void correct_slant(SweepOutput *out) const;
  size_t remove_speckles(SweepOutput *out) const;

  /* coarse to fine: the same sweep at half resolution, every second plane, gives each tile the
   * range of planes to search (plane_sweep.h) */
  std::unique_ptr<PlaneSweep> coarse;
  SweepOutput coarse_out;
  std::vector<std::vector<float>> half;
  std::vector<std::vector<int32_t>> half_first, half_last;

  double zeta(double plane) const { return zeta_near - plane * zeta_step; }
  /* the reference's zero padding: tiles read r + kPad (padding) + kPad (slack) beyond it */
  int reference_pad() const { return r + 2 * kPad; }

  /* view j's virtual coordinate for reference coordinate u (x) or v (y) at plane `plane` */
  void mapping(int j, double plane, double *a, double *bx, double *by) const {
    const Eigen::Vector3d &c = g.centres[size_t(j)];
    const double z = zeta(plane);
    *a = 1.0 / (1.0 - c.z() * z);
    *bx = g.cx * (1 - *a) - *a * g.fx * c.x() * z;
    *by = g.cy * (1 - *a) - *a * g.fy * c.y() * z;
  }

  void normalise(int j, const SweepInput &in);
  void downsample(int j, const SweepInput &in, SweepInput *half_in);
  /* the planes tile (x0, y0, tw, th) must search: [*first, *last]; false when the coarse pass
   * found nothing there */
  bool tile_planes(int x0, int y0, int tw, int th, int *first, int *last) const;
  void process_tile(const KernelTable &kt, int x0, int y0, int tw, int th, int plane_first, int plane_last,
                    SweepOutput *out, SweepStats *st) const;
};

PlaneSweep::PlaneSweep(const SweepGeometry &geometry, const SweepSettings &settings)
    : impl_(std::make_unique<Impl>()) {
  Impl &m = *impl_;
  m.g = geometry;
  m.s = settings;
  const SweepGeometry &g = m.g;
  const SweepSettings &s = m.s;
  if (g.width < 8 || g.height < 8 || g.width > 16384 || g.height > 16384)
    throw std::invalid_argument("multiviewstereo: image size " + std::to_string(g.width) + "x" +
                                std::to_string(g.height) + " is not supported");
  if (!(g.fx > 0) || !(g.fy > 0)) throw std::invalid_argument("multiviewstereo: focal length must be positive");
  if (g.centres.size() < 2) throw std::invalid_argument("multiviewstereo: at least two views are needed");
  if (g.centres[0].norm() > 1e-9)
    throw std::invalid_argument("multiviewstereo: view 0 must be the reference (centre at the origin)");
  if (s.window < 3 || s.window > 31 || s.window % 2 == 0)
    throw std::invalid_argument("multiviewstereo: window must be odd and in [3, 31], got " + std::to_string(s.window));
  if (!(s.min_depth_mm < s.max_depth_mm))
    throw std::invalid_argument("multiviewstereo: empty depth range " + format_range(s.min_depth_mm, s.max_depth_mm));
  double nearest_camera = 0, longest = 0;
  for (const Eigen::Vector3d &c : g.centres) {
    nearest_camera = std::max(nearest_camera, c.z());
    longest = std::max(longest, std::hypot(c.x(), c.y()));
  }
  if (!(s.min_depth_mm > nearest_camera + 1.0))
    throw std::invalid_argument("multiviewstereo: depth range " + format_range(s.min_depth_mm, s.max_depth_mm) +
                                " is behind or at the cameras (it must start in front of every camera centre, z > " +
                                std::to_string(nearest_camera) + " mm)");
  if (!(longest > 1e-3)) throw std::invalid_argument("multiviewstereo: the views have no baseline across the optical axis");
  for (size_t j = 1; j < g.centres.size(); ++j)
    if (!(std::hypot(g.centres[j].x(), g.centres[j].y()) > 1e-3))
      throw std::invalid_argument("multiviewstereo: view " + std::to_string(j) + " has no baseline across the optical axis");
  m.views = int(g.centres.size()) - 1;
  m.k = s.best_views > 0 ? s.best_views : std::max(1, m.views - 1);
  if (m.k > m.views)
    throw std::invalid_argument("multiviewstereo: best-views " + std::to_string(m.k) + " exceeds the " +
                                std::to_string(m.views) + " views besides the reference");
  m.r = s.window / 2;
  m.erosion = 2 * m.r + 2;
  m.zeta_near = 1.0 / s.min_depth_mm;
  const double zeta_far = 1.0 / s.max_depth_mm;
  if (s.planes > 0) {
    if (s.planes < 3 || s.planes > 100000) throw std::invalid_argument("multiviewstereo: planes must be in [3, 100000]");
    m.planes = s.planes;
    m.zeta_step = (m.zeta_near - zeta_far) / (s.planes - 1);
  } else {
    if (!(s.plane_step_px > 0.01 && s.plane_step_px <= 16))
      throw std::invalid_argument("multiviewstereo: plane step must be in (0.01, 16] px");
    m.zeta_step = s.plane_step_px / (std::max(g.fx, g.fy) * longest);
    m.planes = int(std::floor((m.zeta_near - zeta_far) / m.zeta_step + 1e-9)) + 1;
    if (m.planes < 3) {
      m.planes = 3;
      m.zeta_step = (m.zeta_near - zeta_far) / 2;
    }
    if (m.planes > 100000) throw std::invalid_argument("multiviewstereo: more than 100000 planes");
  }
  if (!(s.tile_width >= 8 && s.tile_width <= 4096 && s.tile_height >= 4 && s.tile_height <= 4096))
    throw std::invalid_argument("multiviewstereo: tile size out of range");

  /* the coarse pass: half the size (pixel centres: x = 2 X + 0.5), twice the plane step */
  if (s.coarse_to_fine && g.width >= 64 && g.height >= 64 && m.planes >= 9) {
    SweepGeometry cg = g;
    cg.width = (g.width + 1) / 2;
    cg.height = (g.height + 1) / 2;
    cg.fx = g.fx / 2;
    cg.fy = g.fy / 2;
    cg.cx = (g.cx + 0.5) / 2 - 0.5;
    cg.cy = (g.cy + 0.5) / 2 - 0.5;
    SweepSettings cs = s;
    cs.coarse_to_fine = false;
    cs.planes = (m.planes - 1) / 2 + 1;
    cs.max_depth_mm = 1.0 / m.zeta(2.0 * (cs.planes - 1));
    cs.min_score = s.coarse_min_score;
    cs.min_margin = 0;
    m.coarse = std::make_unique<PlaneSweep>(cg, cs);
  }
  /* what each view must provide: every sample of every extended tile at every plane, with the
   * kernels' slack (tiles padded to kPad columns, vectors past a run's end), and what the
   * coarse pass reads at half resolution */
  const int R = m.r + 2 * kPad + 2;
  m.windows.push_back(ViewWindow{0, 0, g.width, g.height});
  for (int j = 1; j <= m.views; ++j) {
    double x_lo = HUGE_VAL, x_hi = -HUGE_VAL, y_lo = HUGE_VAL, y_hi = -HUGE_VAL;
    for (double plane : {0.0, double(m.planes - 1)}) {
      double a, bx, by;
      m.mapping(j, plane, &a, &bx, &by);
      for (double u : {double(-R), double(g.width - 1 + R)}) {
        x_lo = std::min(x_lo, a * u + bx);
        x_hi = std::max(x_hi, a * u + bx);
      }
      for (double v : {double(-R), double(g.height - 1 + R)}) {
        y_lo = std::min(y_lo, a * v + by);
        y_hi = std::max(y_hi, a * v + by);
      }
    }
    ViewWindow w;
    w.x0 = int(std::floor(x_lo)) - 2;
    w.y0 = int(std::floor(y_lo)) - 2;
    int x1 = int(std::ceil(x_hi)) + 3, y1 = int(std::ceil(y_hi)) + 3;
    if (m.coarse) {
      const ViewWindow &c = m.coarse->window(j);
      w.x0 = std::min(w.x0, 2 * c.x0);
      w.y0 = std::min(w.y0, 2 * c.y0);
      x1 = std::max(x1, 2 * (c.x0 + c.width));
      y1 = std::max(y1, 2 * (c.y0 + c.height));
    }
    w.width = x1 - w.x0;
    w.height = y1 - w.y0;
    m.windows.push_back(w);
  }
}

PlaneSweep::~PlaneSweep() = default;

const SweepGeometry &PlaneSweep::geometry() const { return impl_->g; }
const SweepSettings &PlaneSweep::settings() const { return impl_->s; }
int PlaneSweep::plane_count() const { return impl_->planes; }
double PlaneSweep::inverse_depth(double plane) const { return impl_->zeta(plane); }
const ViewWindow &PlaneSweep::window(int view) const { return impl_->windows.at(size_t(view)); }

void PlaneSweep::Impl::normalise(int j, const SweepInput &in) {
  const ViewWindow &w = windows[size_t(j)];
  const int W = w.width, H = w.height;
  /* a zero-padded copy (outside the data: 0) so that box sums near the edges are defined;
   * the padding of the reference lets tiles read r + 2 pixels beyond the image */
  const int pad = j == 0 ? reference_pad() : 0;
  const int PW = W + 2 * pad, PH = H + 2 * pad;
  std::vector<float> &n = normalised[size_t(j)];
  n.assign(size_t(PW) * size_t(PH), 0.f);
  std::vector<uint8_t> inside(size_t(W) * size_t(H), 0);
  double sum = 0, sum2 = 0;
  size_t count = 0;
  for (int y = 0; y < H; ++y) {
    const float *row = in.pixels + size_t(y) * in.stride;
    const int lo = std::max(0, int(in.first[y])), hi = std::min(W - 1, int(in.last[y]));
    for (int x = lo; x <= hi; ++x) {
      inside[size_t(y) * size_t(W) + size_t(x)] = 1;
      sum += row[x];
      sum2 += double(row[x]) * row[x];
      ++count;
    }
  }
  /* eroded valid ranges: a sample is used only when its whole normalisation window and the
   * matching window around it hold data */
  std::vector<Range> &ranges = valid[size_t(j)];
  ranges.assign(size_t(H), Range{});
  for (int y = 0; y < H; ++y) {
    int32_t lo = INT32_MIN, hi = INT32_MAX;
    for (int dy = -erosion; dy <= erosion; ++dy) {
      const int yy = y + dy;
      if (yy < 0 || yy >= H || in.first[yy] > in.last[yy]) {
        lo = 1;
        hi = 0;
        break;
      }
      lo = std::max(lo, in.first[yy] + erosion);
      hi = std::min(hi, in.last[yy] - erosion);
    }
    ranges[size_t(y)] = Range{lo, hi};
  }
  const double global_sd = count ? std::sqrt(std::max(sum2 / double(count) - (sum / double(count)) * (sum / double(count)), 1e-6)) : 1;
  if (s.cost == Cost::Sssd) {
    const double mu = count ? sum / double(count) : 0;
    const double sd = global_sd;
    for (int y = 0; y < H; ++y)
      for (int x = 0; x < W; ++x)
        if (inside[size_t(y) * size_t(W) + size_t(x)])
          n[size_t(y + pad) * size_t(PW) + size_t(x + pad)] = float((in.pixels[size_t(y) * in.stride + size_t(x)] - mu) / sd);
  }
  const bool need_stats = s.cost == Cost::Zncc || j == 0;
  if (!need_stats) return;
  /* local statistics over the matching window (zero outside the data), about the image mean
   * so that float keeps the digits of nearly flat areas */
  const float offset = float(count ? sum / double(count) : 0);
  data.create(H, W, CV_32F);
  for (int y = 0; y < H; ++y) {
    float *row = data.ptr<float>(y);
    const float *src = in.pixels + size_t(y) * in.stride;
    const uint8_t *mask = &inside[size_t(y) * size_t(W)];
    for (int x = 0; x < W; ++x) row[x] = mask[x] ? src[x] - offset : 0.f;
  }
  const cv::Size window(2 * r + 1, 2 * r + 1);
  cv::boxFilter(data, mean, CV_32F, window, cv::Point(-1, -1), true, cv::BORDER_CONSTANT);
  cv::sqrBoxFilter(data, mean2, CV_32F, window, cv::Point(-1, -1), true, cv::BORDER_CONSTANT);
  const float eps2 = float(s.noise_floor * s.noise_floor);
  const float min_var = float(s.min_texture * s.min_texture);
  if (j == 0) {
    texture_ok.assign(size_t(W) * size_t(H), 0);
    if (s.cost == Cost::Sssd) sssd_weight.assign(size_t(W) * size_t(H), 0.f);
  }
  /* sssd: score = 1 - mean squared difference / (2 local variance of the reference), both in
   * the globally normalised units, so that its scale is a correlation's */
  const float var_unit = float(global_sd * global_sd);
  for (int y = 0; y < H; ++y) {
    const float *d = data.ptr<float>(y), *mu = mean.ptr<float>(y), *m2 = mean2.ptr<float>(y);
    const uint8_t *mask = &inside[size_t(y) * size_t(W)];
    float *o = &n[size_t(y + pad) * size_t(PW) + size_t(pad)];
    for (int x = 0; x < W; ++x) {
      const float var = std::max(0.f, m2[x] - mu[x] * mu[x]);
      if (j == 0) texture_ok[size_t(y) * size_t(W) + size_t(x)] = mask[x] && var >= min_var;
      if (j == 0 && s.cost == Cost::Sssd)
        sssd_weight[size_t(y) * size_t(W) + size_t(x)] = -0.5f * var_unit / (var + eps2);
      if (s.cost == Cost::Zncc) o[x] = mask[x] ? (d[x] - mu[x]) / std::sqrt(var + eps2) : 0.f;
    }
  }
}

void PlaneSweep::Impl::window_centroids() {
  /* weight of a reference pixel for the fronto-parallel bias: the matching sensitivity
   * sum_j (grad N0 . b_j)^2 = g^T B g, B = sum of b_j b_j^T over the views' baseline directions */
  Eigen::Matrix2d B = Eigen::Matrix2d::Zero();
  for (int j = 1; j <= views; ++j) {
    const Eigen::Vector2d b(g.centres[size_t(j)].x(), g.centres[size_t(j)].y());
    B += b.normalized() * b.normalized().transpose();
  }
  const int W = g.width, H = g.height, pad = reference_pad(), PW = W + 2 * pad;
  const float *n = normalised[0].data();
  cv::Mat w(H, W, CV_32F), wx(H, W, CV_32F), wy(H, W, CV_32F);
  for (int y = 0; y < H; ++y) {
    const float *c = n + size_t(y + pad) * size_t(PW) + size_t(pad);
    float *o = w.ptr<float>(y), *ox = wx.ptr<float>(y), *oy = wy.ptr<float>(y);
    for (int x = 0; x < W; ++x) {
      const double gx = 0.5 * (c[x + 1] - c[x - 1]), gy = 0.5 * (c[x + PW] - c[x - PW]);
      const float v = float(B(0, 0) * gx * gx + 2 * B(0, 1) * gx * gy + B(1, 1) * gy * gy);
      o[x] = v;
      ox[x] = v * float(x);
      oy[x] = v * float(y);
    }
  }
  const cv::Size window(2 * r + 1, 2 * r + 1);
  cv::Mat sw;
  cv::boxFilter(w, sw, CV_32F, window, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
  cv::boxFilter(wx, centroid_x, CV_32F, window, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
  cv::boxFilter(wy, centroid_y, CV_32F, window, cv::Point(-1, -1), false, cv::BORDER_CONSTANT);
  for (int y = 0; y < H; ++y) {
    const float *s0 = sw.ptr<float>(y);
    float *cx = centroid_x.ptr<float>(y), *cy = centroid_y.ptr<float>(y);
    for (int x = 0; x < W; ++x) {
      const bool ok = s0[x] > 1e-6f;
      cx[x] = ok ? cx[x] / s0[x] - float(x) : 0.f;
      cy[x] = ok ? cy[x] / s0[x] - float(y) : 0.f;
    }
  }
}

void PlaneSweep::Impl::correct_slant(SweepOutput *out) const {
  /* the sweep measures the inverse depth at the window's texture centroid p0 + m rather than at
   * its centre p0 (fronto-parallel window on a slanted surface; the same bias for every pair
   * of one baseline direction, so averaging pairs does not remove it): zeta(p0) = zeta(p0 + m)
   * - grad zeta . m, with grad zeta from the depth map itself (central differences over +-2 px) */
  const int W = g.width, H = g.height;
  std::vector<float> zeta_map(size_t(W) * size_t(H), NAN);
  for (size_t i = 0; i < zeta_map.size(); ++i)
    if (std::isfinite(out->depth_mm[i])) zeta_map[i] = 1.f / out->depth_mm[i];
  auto at = [&](int x, int y) { return zeta_map[size_t(y) * size_t(W) + size_t(x)]; };
  auto slope = [&](int x, int y, int dx, int dy) {
    for (int d = 2; d >= 1; --d) {
      const int x0 = x - d * dx, y0 = y - d * dy, x1 = x + d * dx, y1 = y + d * dy;
      if (x0 < 0 || y0 < 0 || x1 >= W || y1 >= H) continue;
      const float a = at(x0, y0), b = at(x1, y1);
      if (std::isfinite(a) && std::isfinite(b)) return (b - a) / float(2 * d);
    }
    return 0.f;
  };
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t i = size_t(y) * size_t(W) + size_t(x);
      const float z = zeta_map[i];
      if (!std::isfinite(z)) continue;
      const float corrected =
          z - slope(x, y, 1, 0) * centroid_x.at<float>(y, x) - slope(x, y, 0, 1) * centroid_y.at<float>(y, x);
      if (corrected > 0) out->depth_mm[i] = 1.f / corrected;
    }
}

size_t PlaneSweep::Impl::remove_speckles(SweepOutput *out) const {
  /* connected regions of depth (4-neighbours whose sub-pixel planes differ by at most
   * speckle_planes) smaller than speckle_pixels are isolated false matches: no depth */
  const int W = g.width, H = g.height;
  const size_t n = size_t(W) * size_t(H);
  std::vector<int32_t> label(n, -1);
  std::vector<int32_t> stack, members;
  size_t removed = 0;
  const float max_step = float(s.speckle_planes);
  for (size_t start = 0; start < n; ++start) {
    if (label[start] >= 0 || !std::isfinite(out->depth_mm[start])) continue;
    members.clear();
    stack.assign(1, int32_t(start));
    label[start] = int32_t(start);
    while (!stack.empty()) {
      const int32_t i = stack.back();
      stack.pop_back();
      members.push_back(i);
      const int x = i % W, y = i / W;
      const float p = out->plane[size_t(i)];
      const int32_t neighbours[4] = {x > 0 ? i - 1 : -1, x + 1 < W ? i + 1 : -1, y > 0 ? i - W : -1,
                                     y + 1 < H ? i + W : -1};
      for (int32_t q : neighbours) {
        if (q < 0 || label[size_t(q)] >= 0 || !std::isfinite(out->depth_mm[size_t(q)])) continue;
        if (!(std::abs(out->plane[size_t(q)] - p) <= max_step)) continue;
        label[size_t(q)] = int32_t(start);
        stack.push_back(q);
      }
    }
    if (int(members.size()) < s.speckle_pixels) {
      for (int32_t i : members) {
        out->depth_mm[size_t(i)] = NAN;
        out->confidence[size_t(i)] = 0.f;
      }
      removed += members.size();
    }
  }
  return removed;
}

void PlaneSweep::Impl::downsample(int j, const SweepInput &in, SweepInput *half_in) {
  const ViewWindow &f = windows[size_t(j)], &c = coarse->window(j);
  std::vector<float> &h = half[size_t(j)];
  std::vector<int32_t> &first = half_first[size_t(j)], &last = half_last[size_t(j)];
  h.assign(size_t(c.width) * size_t(c.height), 0.f);
  first.assign(size_t(c.height), 1);
  last.assign(size_t(c.height), 0);
  for (int y = 0; y < c.height; ++y) {
    /* coarse pixel (X, Y) is the mean of fine pixels 2X, 2X + 1 of rows 2Y, 2Y + 1 */
    const int fy = 2 * (c.y0 + y) - f.y0;
    if (fy < 0 || fy + 1 >= f.height) continue;
    const int lo = std::max(in.first[fy], in.first[fy + 1]), hi = std::min(in.last[fy], in.last[fy + 1]);
    const float *r0 = in.pixels + size_t(fy) * in.stride, *r1 = r0 + in.stride;
    float *out = &h[size_t(y) * size_t(c.width)];
    int32_t x_first = INT32_MAX, x_last = -1;
    for (int x = 0; x < c.width; ++x) {
      const int fx = 2 * (c.x0 + x) - f.x0;
      if (fx < lo || fx + 1 > hi) continue;
      out[x] = 0.25f * (r0[fx] + r0[fx + 1] + r1[fx] + r1[fx + 1]);
      x_first = std::min(x_first, int32_t(x));
      x_last = x;
    }
    if (x_last >= 0) {
      first[size_t(y)] = x_first;
      last[size_t(y)] = x_last;
    }
  }
  half_in->pixels = h.data();
  half_in->stride = size_t(c.width);
  half_in->first = first.data();
  half_in->last = last.data();
}

bool PlaneSweep::Impl::tile_planes(int x0, int y0, int tw, int th, int *first, int *last) const {
  if (!coarse) {
    *first = 0;
    *last = planes - 1;
    return true;
  }
  const int cw = coarse_out.width, ch = coarse_out.height;
  const int X0 = std::max(0, (x0 - r) / 2 - 1), X1 = std::min(cw - 1, (x0 + tw + r) / 2 + 1);
  const int Y0 = std::max(0, (y0 - r) / 2 - 1), Y1 = std::min(ch - 1, (y0 + th + r) / 2 + 1);
  float lo = HUGE_VALF, hi = -HUGE_VALF;
  for (int Y = Y0; Y <= Y1; ++Y)
    for (int X = X0; X <= X1; ++X) {
      const size_t i = size_t(Y) * size_t(cw) + size_t(X);
      const float p = coarse_out.plane[i];
      if (!std::isfinite(p) || !(coarse_out.score[i] >= s.coarse_min_score)) continue;
      lo = std::min(lo, p);
      hi = std::max(hi, p);
    }
  if (!(lo <= hi)) return false;
  *first = std::max(0, int(std::floor(2 * lo)) - s.coarse_margin_planes);
  *last = std::min(planes - 1, int(std::ceil(2 * hi)) + s.coarse_margin_planes);
  return *first + 2 <= *last;
}

TrackBuffers::TrackBuffers(size_t pixels)
    : storage_(13 * pixels, kNoScore), state_(std::make_unique<TrackState>()) {
  float *p = storage_.data();
  TrackState &ts = *state_;
  ts.best = p;
  ts.second = p + pixels;
  ts.last = p + 2 * pixels;
  ts.last2 = p + 3 * pixels;
  ts.last_kth = p + 4 * pixels;
  for (int b = 0; b < 2; ++b) {
    ts.best_plane[b] = p + size_t(5 + b) * pixels;
    ts.before[b] = p + size_t(7 + b) * pixels;
    ts.after[b] = p + size_t(9 + b) * pixels;
    ts.best_kth[b] = p + size_t(11 + b) * pixels;
  }
}

TrackBuffers::~TrackBuffers() = default;

void PlaneSweep::Impl::process_tile(const KernelTable &kt, int x0, int y0, int tw, int th, int plane_first,
                                    int plane_last, SweepOutput *out, SweepStats *st) const {
  /* kernel rows are padded to kPad columns; columns tw..twp - 1 are computed and dropped */
  const int twp = (tw + kPad - 1) / kPad * kPad;
  const int cols = twp + 2 * r, rows = th + 2 * r;
  const size_t terms_stride = size_t((cols + kPad - 1) / kPad * kPad + kPad);
  const size_t npix = size_t(twp) * size_t(th);
  std::vector<float> terms(size_t(rows) * terms_stride, 0.f);
  std::vector<float> scores(size_t(views) * npix);
  std::vector<float *> view_scores(static_cast<size_t>(views));
  for (int j = 0; j < views; ++j) view_scores[size_t(j)] = scores.data() + size_t(j) * npix;
  const TrackBuffers track(npix);
  const TrackState &ts = track.state();
  int from = 0; /* the set of the double-buffered arrays that holds the current values */
  std::vector<float> scratch(3 * size_t(cols + kPad), 0.f), combined(static_cast<size_t>(twp));
  std::vector<float> sort_rows(size_t(views) * size_t(twp));
  std::vector<float *> sorted(static_cast<size_t>(views));
  for (int j = 0; j < views; ++j) sorted[size_t(j)] = sort_rows.data() + size_t(j) * size_t(twp);
  std::vector<int32_t> row_index(static_cast<size_t>(rows)), col_index(static_cast<size_t>(cols));
  std::vector<float> row_frac(static_cast<size_t>(rows)), col_frac(static_cast<size_t>(cols + kPad), 0.f);
  std::vector<ColumnRun> runs;
  std::vector<int32_t> first(size_t(views) * size_t(th)), last(size_t(views) * size_t(th));
  const int pad = reference_pad();
  const size_t ref_stride = size_t(g.width + 2 * pad);
  const float *ref = normalised[0].data() + size_t(y0 - r + pad) * ref_stride + size_t(x0 - r + pad);
  const float scale = 1.f / float((2 * r + 1) * (2 * r + 1));
  const bool sssd = s.cost == Cost::Sssd;

  st->plane_evaluations += size_t(plane_last - plane_first + 1) * size_t(tw) * size_t(th);
  for (int plane = plane_first; plane <= plane_last; ++plane) {
    for (int j = 1; j <= views; ++j) {
      const ViewWindow &w = windows[size_t(j)];
      double a, bx, by;
      mapping(j, plane, &a, &bx, &by);
      for (int i = 0; i < rows; ++i) {
        const double ys = a * (y0 - r + i) + by - w.y0;
        const double fl = std::floor(ys);
        row_index[size_t(i)] = int32_t(fl);
        row_frac[size_t(i)] = float(ys - fl);
      }
      runs.clear();
      for (int c = 0; c < cols; ++c) {
        const double xs = a * (x0 - r + c) + bx - w.x0;
        const double fl = std::floor(xs);
        col_index[size_t(c)] = int32_t(fl);
        col_frac[size_t(c)] = float(xs - fl);
        const int32_t offset = int32_t(fl) - c;
        if (runs.empty() || runs.back().offset != offset)
          runs.push_back(ColumnRun{c, c + 1, offset});
        else
          runs.back().end = c + 1;
      }
      WarpJob job;
      job.rows = rows;
      job.cols = cols;
      job.source = normalised[size_t(j)].data();
      job.source_stride = size_t(w.width);
      job.row_index = row_index.data();
      job.row_frac = row_frac.data();
      job.col_frac = col_frac.data();
      job.runs = runs.data();
      job.run_count = int(runs.size());
      job.reference = ref;
      job.reference_stride = ref_stride;
      job.terms = terms.data();
      job.terms_stride = terms_stride;
      if (sssd)
        kt.warp_sqdiff(job);
      else
        kt.warp_product(job);
      kt.box_sum(terms.data(), terms_stride, th, twp, r, scale, view_scores[size_t(j - 1)], scratch.data());
      if (sssd) {
        float *v = view_scores[size_t(j - 1)];
        for (int o = 0; o < th; ++o) {
          const float *weight = sssd_weight.data() + size_t(y0 + o) * size_t(g.width) + size_t(x0);
          float *row = v + size_t(o) * size_t(twp);
          for (int c = 0; c < tw; ++c) row[c] = 1.f + row[c] * weight[c];
        }
      }
      /* columns of each output row whose sample lies inside the view's data (both rows) */
      const std::vector<Range> &ranges = valid[size_t(j)];
      for (int o = 0; o < th; ++o) {
        const int y = row_index[size_t(o + r)];
        int32_t lo = 1, hi = 0;
        if (y >= 0 && y + 1 < w.height) {
          lo = std::max(ranges[size_t(y)].first, ranges[size_t(y + 1)].first);
          hi = std::min(ranges[size_t(y)].last, ranges[size_t(y + 1)].last) - 1;
        }
        /* col_index is increasing: the first and last output columns inside [lo, hi] */
        const int32_t *begin = col_index.data() + r, *end = col_index.data() + r + tw;
        const int32_t c_lo = int32_t(std::lower_bound(begin, end, lo) - begin);
        const int32_t c_hi = int32_t(std::upper_bound(begin, end, hi) - begin) - 1;
        first[size_t(j - 1) * size_t(th) + size_t(o)] = lo <= hi ? c_lo : 1;
        last[size_t(j - 1) * size_t(th) + size_t(o)] = lo <= hi ? c_hi : 0;
      }
    }
    kt.combine_track(view_scores.data(), views, k, first.data(), last.data(), th, twp, float(plane), ts, from,
                     sorted.data(), combined.data());
    from = 1 - from;
  }
  kt.track_end(int(npix), ts, from);
  from = 1 - from;
  const float *best_plane = ts.best_plane[from], *before_of = ts.before[from], *after_of = ts.after[from],
              *kth_of = ts.best_kth[from];

  /* results */
  const Range *ref_ranges = valid[0].data();
  for (int o = 0; o < th; ++o)
    for (int c = 0; c < tw; ++c) {
      const int u = x0 + c, v = y0 + o;
      const size_t i = size_t(o) * size_t(twp) + size_t(c);
      const size_t p = size_t(v) * size_t(g.width) + size_t(u);
      const float best = ts.best[i], second = ts.second[i], before = before_of[i], after = after_of[i];
      out->score[p] = best;
      float depth = NAN, confidence = 0, plane = NAN;
      const bool inside = u >= ref_ranges[v].first && u <= ref_ranges[v].last;
      if (best > kNoneBelow && before > kNoneBelow && after > kNoneBelow) {
        const float curvature = before - 2 * best + after;
        float delta = 0;
        if (s.subpixel && curvature < 0) delta = std::clamp(0.5f * (before - after) / curvature, -0.5f, 0.5f);
        plane = best_plane[i] + delta;
      }
      out->plane[p] = plane;
      if (!inside || !texture_ok[p]) {
        ++st->low_texture;
      } else if (!(best > kNoneBelow)) {
        ++st->too_few_views;
      } else if (!(before > kNoneBelow && after > kNoneBelow)) {
        ++st->out_of_range;
      } else if (best < s.min_score) {
        ++st->low_score;
      } else if (best - std::max(second, -1.f) < s.min_margin) {
        ++st->ambiguous;
      } else if (kth_of[i] < s.min_view_score) {
        ++st->inconsistent;
      } else {
        ++st->valid;
        depth = float(1.0 / zeta(plane));
        confidence = std::clamp(best, 0.f, 1.f) * std::min(1.f, (best - std::max(second, -1.f)) / 0.2f);
      }
      out->depth_mm[p] = depth;
      out->confidence[p] = confidence;
    }
}

void PlaneSweep::compute(const std::vector<SweepInput> &inputs, SweepOutput *out, SweepStats *stats, int threads) {
  Impl &m = *impl_;
  if (int(inputs.size()) != m.views + 1)
    throw std::invalid_argument("multiviewstereo: " + std::to_string(inputs.size()) + " images given for " +
                                std::to_string(m.views + 1) + " views");
  SweepStats coarse_stats;
  if (m.coarse) {
    m.half.resize(inputs.size());
    m.half_first.resize(inputs.size());
    m.half_last.resize(inputs.size());
    std::vector<SweepInput> half_inputs(inputs.size());
    for (size_t j = 0; j < inputs.size(); ++j) m.downsample(int(j), inputs[j], &half_inputs[j]);
    m.coarse->compute(half_inputs, &m.coarse_out, &coarse_stats, threads);
  }
  m.normalised.resize(inputs.size());
  m.valid.resize(inputs.size());
  for (size_t j = 0; j < inputs.size(); ++j) m.normalise(int(j), inputs[j]);
  if (m.s.slant_correction) m.window_centroids();
  const int W = m.g.width, H = m.g.height;
  out->width = W;
  out->height = H;
  out->depth_mm.assign(size_t(W) * size_t(H), NAN);
  out->confidence.assign(size_t(W) * size_t(H), 0.f);
  out->plane.assign(size_t(W) * size_t(H), NAN);
  out->score.assign(size_t(W) * size_t(H), kNoScore);
  const KernelTable &kt = kernels();
  struct Tile {
    int x0, y0, tw, th;
  };
  std::vector<Tile> tiles;
  for (int y = 0; y < H; y += m.s.tile_height)
    for (int x = 0; x < W; x += m.s.tile_width)
      tiles.push_back(Tile{x, y, std::min(m.s.tile_width, W - x), std::min(m.s.tile_height, H - y)});
  threads = std::clamp(threads, 1, 64);
  std::vector<SweepStats> partial(static_cast<size_t>(threads));
  std::atomic<size_t> next{0};
  auto work = [&](int t) {
    for (;;) {
      const size_t i = next.fetch_add(1);
      if (i >= tiles.size()) break;
      const Tile &tile = tiles[i];
      int first = 0, last = m.planes - 1;
      if (!m.tile_planes(tile.x0, tile.y0, tile.tw, tile.th, &first, &last)) {
        partial[size_t(t)].not_found += size_t(tile.tw) * size_t(tile.th);
        continue; /* outputs stay NaN */
      }
      m.process_tile(kt, tile.x0, tile.y0, tile.tw, tile.th, first, last, out, &partial[size_t(t)]);
    }
  };
  if (threads == 1) {
    work(0);
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(work, t);
    for (std::thread &t : pool) t.join();
  }
  const size_t speckles = m.s.speckle_pixels > 1 ? m.remove_speckles(out) : 0;
  if (m.s.slant_correction) m.correct_slant(out);
  if (stats) {
    SweepStats s;
    s.planes = m.planes;
    s.views = m.views;
    s.best_views = m.k;
    s.kernel = kt.name;
    for (const SweepStats &p : partial) {
      s.valid += p.valid;
      s.low_texture += p.low_texture;
      s.low_score += p.low_score;
      s.ambiguous += p.ambiguous;
      s.out_of_range += p.out_of_range;
      s.too_few_views += p.too_few_views;
      s.not_found += p.not_found;
      s.inconsistent += p.inconsistent;
      s.plane_evaluations += p.plane_evaluations;
    }
    s.coarse_plane_evaluations = coarse_stats.plane_evaluations;
    s.speckles = speckles;
    s.valid -= std::min(s.valid, speckles);
    size_t bytes = 0;
    for (const auto &n : m.normalised) bytes += n.size() * sizeof(float);
    for (const auto &v : m.valid) bytes += v.size() * sizeof(Range);
    bytes += m.texture_ok.size() + 3 * m.data.total() * sizeof(float);
    for (const auto &h : m.half) bytes += h.size() * sizeof(float);
    bytes += coarse_stats.bytes;
    const size_t tile = size_t(m.s.tile_width) * size_t(m.s.tile_height);
    const size_t ext = size_t(m.s.tile_width + 3 * kPad + 2 * m.r) * size_t(m.s.tile_height + 2 * m.r);
    bytes += size_t(threads) * (ext + (size_t(m.views) + 13) * tile) * sizeof(float);
    s.bytes = bytes;
    *stats = s;
  }
}

}  // namespace multiviewstereo
