// SPDX-License-Identifier: LGPL-2.1-or-later
/* Benchmark of the multiviewstereo kernel against OpenCV's StereoSGBM, in one run, on the
 * synthetic 001 rig (laser3d::RigScene: face at 0.4 m, 640x480, true calibration).
 *
 *   bench-multiviewstereo [--size WxH] [--repeat N] [--cache DIR] [--save DIR]
 *                         [--cost zncc|sssd] [--window N] [--step PX] [--best-views K]
 *                         [--min-depth MM] [--max-depth MM] [--no-pairs] [--no-sgbm] [--no-ours]
 *                         [--portable] [--no-slant] [--speed-only] [--diagnostics]
 *                         [--texture-scale MM] [--read-noise DN] [--contrast C]
 *
 * --diagnostics prints the error against the true depth's position between two planes (10 bins,
 * plane units: the sub-pixel fit's bias) and the RMS by surface slope (the fronto-parallel bias).
 *
 * Accuracy: per pixel of the undistorted reference grid against RigScene::truth (the exact
 * depth of the ray through the pixel centre), DepthScore's figures; five views (best 3 of 4
 * and all 4), every single pair (reference + one neighbour, our kernel), and SGBM (3-way, 5x5
 * blocks) on the reference and the right camera, rectified with the true calibration
 * (cv::stereoRectify + remap), its disparity turned into depth along the same rays.
 * Speed: one core (cv::setNumThreads(1)), median of --repeat runs, ours (LUT resampling of the
 * five views + sweep) beside SGBM (rectification remap + compute) at the same size and
 * disparity range; memory of our working set per frame set. docs/benchmarks.md.
 */
#include "plane_sweep.h"
#include "rig_stereo.h"

#include <laser3d/simulation/rig_scene.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <sys/stat.h>
#include <time.h>
#include <vector>

using namespace laser3d;
using multiviewstereo::Cost;
using multiviewstereo::RigStereo;
using multiviewstereo::StreamLayout;
using multiviewstereo::SweepOutput;
using multiviewstereo::SweepSettings;
using multiviewstereo::SweepStats;

namespace {

/* CPU time of this thread: on a shared, loaded machine it is what one core spends (wall time
 * also counts the time the thread waits for a core). Both are printed. */
double now_us() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return double(t.tv_sec) * 1e6 + double(t.tv_nsec) * 1e-3;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

bool file_exists(const std::string &p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

/* The five GRAY8 images, rendered or read back from the cache directory. */
std::vector<cv::Mat> render_views(const RigScene &scene, const std::string &cache) {
  std::vector<cv::Mat> images;
  const RigSceneParams &p = scene.params();
  char key[256];
  std::snprintf(key, sizeof key, "rig-face-%dx%d-s%u-tex%.2f-c%.2f-n%.2f-v3", p.width, p.height, p.seed,
                p.texture_scale_mm, p.texture_contrast, p.read_noise);
  for (int c = 0; c < scene.camera_count(); ++c) {
    const std::string path = cache.empty() ? "" : cache + "/" + key + "-cam" + std::to_string(c) + ".pgm";
    if (!path.empty() && file_exists(path)) {
      images.push_back(cv::imread(path, cv::IMREAD_UNCHANGED));
      continue;
    }
    const RigView v = scene.render(c, 0);
    cv::Mat m(v.height, v.width, CV_8U);
    const std::vector<uint8_t> g = v.gray8();
    std::memcpy(m.data, g.data(), g.size());
    if (!path.empty()) cv::imwrite(path, m);
    images.push_back(m);
  }
  return images;
}

/* Error per pixel: green <= 0.5 mm, yellow <= 1, orange <= 3, red <= 10, magenta > 10, black
 * no depth, grey the face where there is none (the pictures of docs/rig.md). */
void save_error_map(const std::string &path, const std::vector<float> &depth, const RigTruth &truth, int width,
                    int height) {
  cv::Mat err(height, width, CV_8UC3, cv::Scalar(0, 0, 0));
  for (int i = 0; i < width * height; ++i) {
    const float d = depth[size_t(i)], t = truth.depth_mm[size_t(i)];
    cv::Vec3b &px = err.at<cv::Vec3b>(i / width, i % width);
    if (!std::isfinite(d)) {
      if (truth.surface[size_t(i)] == kRigFace || truth.surface[size_t(i)] == kRigPatch) px = cv::Vec3b(70, 70, 70);
      continue;
    }
    const double e = std::abs(double(d) - double(t));
    if (!(e <= 10)) px = cv::Vec3b(255, 0, 255);
    else if (e > 3) px = cv::Vec3b(0, 0, 255);
    else if (e > 1) px = cv::Vec3b(0, 140, 255);
    else if (e > 0.5) px = cv::Vec3b(0, 230, 255);
    else px = cv::Vec3b(0, 190, 0);
  }
  cv::imwrite(path, err);
}

struct Row {
  std::string name;
  DepthScore score;
  double ms = 0;
};

void print_header() {
  std::printf("%-34s %8s %8s %8s %8s %8s %8s %9s %9s %11s %9s\n", "method", "coverage", "<=0.5mm", "<=1mm", "<=3mm",
              "gross", "RMS mm", "bias mm", "patch ok", "occl ok", "all gross");
}

void print_row(const Row &r) {
  const DepthScore &s = r.score;
  std::printf("%-34s %7.1f%% %7.1f%% %7.1f%% %7.1f%% %7.2f%% %8.3f %+9.3f %8.1f%% %5zu/%-5zu %8.2f%%\n", r.name.c_str(),
              100 * s.coverage(), 100 * s.share(s.within_05), 100 * s.share(s.within_1), 100 * s.share(s.within_3),
              100 * s.share(s.gross), s.rms_rest_mm, s.mean_rest_mm,
              s.patch ? 100.0 * double(s.patch - s.patch_valid) / double(s.patch) : 100.0,
              s.occluded_valid - s.occluded_wrong, s.occluded,
              s.valid_total ? 100.0 * double(s.gross_total) / double(s.valid_total) : 0.0);
}

}  // namespace

/* The measured loops, in functions of their own so that callgrind can count their instructions
 * (--toggle-collect=multiviewstereo_frames / sgbm_frames, tests/bench/run.sh). */
extern "C" __attribute__((noinline)) void multiviewstereo_frames(RigStereo *stereo, const std::vector<const uint8_t *> &planes,
                                                      int n, SweepOutput *out, SweepStats *stats,
                                                      multiviewstereo::StereoTiming *timing, std::vector<double> *times) {
  for (int r = 0; r < n; ++r) {
    const double t0 = now_us();
    stereo->compute(planes, out, stats, 1, timing);
    times->push_back(now_us() - t0);
  }
}

extern "C" __attribute__((noinline)) void sgbm_frames(cv::StereoSGBM &matcher, const cv::Mat &a, const cv::Mat &b,
                                           const cv::Mat &m1x, const cv::Mat &m1y, const cv::Mat &m2x,
                                           const cv::Mat &m2y, int n, cv::Mat *disp, std::vector<double> *times) {
  cv::Mat left, right;
  for (int r = 0; r < n; ++r) {
    const double t0 = now_us();
    cv::remap(a, left, m1x, m1y, cv::INTER_LINEAR);
    cv::remap(b, right, m2x, m2y, cv::INTER_LINEAR);
    matcher.compute(left, right, *disp);
    times->push_back(now_us() - t0);
  }
}

namespace {

/* What the command line asks for. */
struct BenchOptions {
  int width = 640, height = 480, repeat = 5;
  std::string cache, save;
  SweepSettings settings;
  bool pairs = true, sgbm = true, all_k = true, score = true, ours = true, diagnostics = false;
  double texture_scale = -1, read_noise = -1, contrast = -1;
};

/* Parses the command line into *o; returns the exit status when the bench must stop (a bad or
 * unknown option), nothing when it can go on. --portable selects the kernels here. */
std::optional<int> parse_bench_options(int argc, char **argv, BenchOptions *o) {
  SweepSettings &settings = o->settings;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench-multiviewstereo: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--size") {
      if (std::sscanf(next().c_str(), "%dx%d", &o->width, &o->height) != 2) return 2;
    } else if (a == "--repeat") {
      o->repeat = std::max(1, std::atoi(next().c_str()));
    } else if (a == "--cache") {
      o->cache = next();
    } else if (a == "--save") {
      o->save = next();
    } else if (a == "--cost") {
      settings.cost = next() == "sssd" ? Cost::Sssd : Cost::Zncc;
    } else if (a == "--window") {
      settings.window = std::atoi(next().c_str());
    } else if (a == "--step") {
      settings.plane_step_px = std::atof(next().c_str());
    } else if (a == "--best-views") {
      settings.best_views = std::atoi(next().c_str());
      o->all_k = false;
    } else if (a == "--min-depth") {
      settings.min_depth_mm = std::atof(next().c_str());
    } else if (a == "--max-depth") {
      settings.max_depth_mm = std::atof(next().c_str());
    } else if (a == "--min-score") {
      settings.min_score = std::atof(next().c_str());
    } else if (a == "--min-view-score") {
      settings.min_view_score = std::atof(next().c_str());
    } else if (a == "--min-margin") {
      settings.min_margin = std::atof(next().c_str());
    } else if (a == "--texture-scale") {
      o->texture_scale = std::atof(next().c_str());
    } else if (a == "--read-noise") {
      o->read_noise = std::atof(next().c_str());
    } else if (a == "--contrast") {
      o->contrast = std::atof(next().c_str());
    } else if (a == "--portable") {
      multiviewstereo::select_kernels(multiviewstereo::KernelChoice::Portable);
    } else if (a == "--no-slant") {
      settings.slant_correction = false;
    } else if (a == "--diagnostics") {
      o->diagnostics = true;
    } else if (a == "--speed-only") {
      o->score = o->pairs = o->all_k = false;
    } else if (a == "--no-ours") {
      o->ours = false;
    } else if (a == "--no-pairs") {
      o->pairs = false;
    } else if (a == "--no-sgbm") {
      o->sgbm = false;
    } else {
      std::fprintf(stderr, "bench-multiviewstereo: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  return std::nullopt;
}

/* The rendered scene every method runs on, and the rows of the accuracy table so far. */
struct BenchRun {
  const BenchOptions &opts;
  const RigScene &scene;
  const std::vector<cv::Mat> &images;
  /* the truth on the first multiviewstereo run's virtual camera, which every run shares */
  RigTruth truth;
  bool have_truth = false;
  std::vector<Row> rows;
};

/* diagnostic: error against the fractional position of the true depth between planes */
void print_plane_phase_bins(const RigStereo &stereo, const SweepOutput &out, const RigTruth &truth) {
  double sum[10] = {0}, sum2[10] = {0};
  int cnt[10] = {0};
  const auto &sw = stereo.sweep();
  const double z0 = sw.inverse_depth(0), dz = sw.inverse_depth(0) - sw.inverse_depth(1);
  for (size_t i = 0; i < out.plane.size(); ++i) {
    if (!std::isfinite(out.depth_mm[i]) || (truth.surface[i] != kRigFace)) continue;
    const double kt = (z0 - 1.0 / truth.depth_mm[i]) / dz;
    const double e = out.plane[i] - kt;
    if (std::abs(e) > 2) continue;
    const int b = std::min(9, int((kt - std::floor(kt)) * 10));
    sum[b] += e; sum2[b] += e * e; cnt[b]++;
  }
  std::printf("    phase bins (plane units): ");
  for (int b = 0; b < 10; ++b) std::printf("%+.3f/%.3f ", sum[b] / cnt[b], std::sqrt(sum2[b] / cnt[b]));
  std::printf("\n");
}

/* diagnostic: RMS of the depth error by the slope of the true surface (the fronto-parallel bias) */
void print_rms_by_slope(const RigStereo &stereo, const SweepOutput &out, const RigTruth &truth, int width,
                        int height) {
  double sum2[6] = {0};
  int cnt[6] = {0};
  const double edges[6] = {0.1, 0.25, 0.5, 1, 2, 1e9};
  for (int v = 1; v + 1 < height; ++v)
    for (int u = 1; u + 1 < width; ++u) {
      const size_t i = size_t(v) * width + u;
      if (!std::isfinite(out.depth_mm[i]) || truth.surface[i] != kRigFace) continue;
      const double z = truth.depth_mm[i], px = z / stereo.virtual_camera().fx;
      const double gx = (truth.depth_mm[i + 1] - truth.depth_mm[i - 1]) / (2 * px);
      const double gy = (truth.depth_mm[i + width] - truth.depth_mm[i - width]) / (2 * px);
      const double sl = std::hypot(gx, gy), e = out.depth_mm[i] - z;
      if (!std::isfinite(sl) || std::abs(e) > 10) continue;
      int b = 0;
      while (sl > edges[b]) ++b;
      sum2[b] += e * e;
      cnt[b]++;
    }
  std::printf("    RMS by slope (<0.1 <0.25 <0.5 <1 <2 >2): ");
  for (int b = 0; b < 6; ++b) std::printf("%.3f (%d) ", std::sqrt(sum2[b] / std::max(1, cnt[b])), cnt[b]);
  std::printf("\n");
}

/* Runs our kernel on the given cameras (the first the reference) with the best k views, scores it
 * (a row of the table in b->rows) and, when timed, over --repeat frame sets with its timings and
 * pixel counts. Returns the stereo, its depth map in *out. */
std::unique_ptr<RigStereo> run_multiviewstereo(BenchRun *b, const std::string &name, const std::vector<int> &cameras,
                                               int k, bool timed, SweepOutput *out) {
  const BenchOptions &o = b->opts;
  const int width = o.width, height = o.height;
  SweepSettings s = o.settings;
  s.best_views = k;
  std::vector<StreamLayout> layouts(cameras.size(), StreamLayout{polarmap::LumaLayout::Gray8, size_t(width)});
  auto stereo = std::make_unique<RigStereo>(b->scene.rig(), cameras, s, layouts);
  std::vector<const uint8_t *> planes;
  for (int c : cameras) planes.push_back(b->images[size_t(c)].data);
  SweepStats stats;
  multiviewstereo::StereoTiming timing;
  std::vector<double> times;
  multiviewstereo_frames(stereo.get(), planes, timed ? o.repeat : 1, out, &stats, &timing, &times);
  if (!b->have_truth && o.score) {
    b->truth = b->scene.truth(0, 0, stereo->virtual_camera());
    b->have_truth = true;
  }
  Row row;
  row.name = name;
  if (o.score) row.score = score_depth_map(out->depth_mm.data(), b->truth, b->scene.camera_count());
  row.ms = median(times) * 1e-3;
  b->rows.push_back(row);
  if (o.score) print_row(row);
  if (timed)
    std::printf("    %d planes, kernel %s, %.1f ms (resample %.1f ms, sweep %.1f ms wall), working memory %.1f MB, "
                "%.1f planes/pixel searched (+ %.1f coarse)\n",
                stats.planes, stats.kernel, row.ms, timing.resample_us * 1e-3, timing.sweep_us * 1e-3,
                double(stereo->bytes()) / 1e6, double(stats.plane_evaluations) / (width * height),
                double(stats.coarse_plane_evaluations) / (width * height));
  if (timed)
    std::printf("    pixels: %zu valid, %zu low texture, %zu low score, %zu ambiguous, %zu inconsistent views, %zu out "
                "of range, %zu too few views, %zu not searched (coarse), %zu speckles\n",
                stats.valid, stats.low_texture, stats.low_score, stats.ambiguous, stats.inconsistent,
                stats.out_of_range, stats.too_few_views, stats.not_found, stats.speckles);
  if (o.diagnostics && o.score) print_plane_phase_bins(*stereo, *out, b->truth);
  if (o.diagnostics && o.score) print_rms_by_slope(*stereo, *out, b->truth, width, height);
  return stereo;
}

/* What a user would do today: rectify the reference and its right neighbour with the true
 * calibration and run StereoSGBM (3-way, 5x5 blocks), timed over --repeat frame sets; its row of
 * the table goes to b->rows, its error map to --save. */
void run_sgbm(BenchRun *b) {
  const BenchOptions &o = b->opts;
  const int width = o.width, height = o.height;
  const RigScene &scene = b->scene;
  const Rig &rig = scene.rig();
  const RigCamera &c0 = rig.cameras[0], &c2 = rig.cameras[2];
  auto K = [](const CameraModel &c) { return cv::Mat((cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1)); };
  auto D = [](const CameraModel &c) { return cv::Mat(1, 5, CV_64F, const_cast<double *>(c.dist.data())).clone(); };
  cv::Mat R(3, 3, CV_64F), T(3, 1, CV_64F);
  for (int a = 0; a < 3; ++a) {
    for (int c = 0; c < 3; ++c) R.at<double>(a, c) = c2.rotation(a, c);
    T.at<double>(a) = c2.translation_mm(a);
  }
  cv::Mat R1, R2, P1, P2, Q;
  const cv::Size size(width, height);
  cv::stereoRectify(K(c0.camera), D(c0.camera), K(c2.camera), D(c2.camera), size, R, T, R1, R2, P1, P2, Q,
                    cv::CALIB_ZERO_DISPARITY, 0, size);
  cv::Mat m1x, m1y, m2x, m2y;
  cv::initUndistortRectifyMap(K(c0.camera), D(c0.camera), R1, P1, size, CV_16SC2, m1x, m1y);
  cv::initUndistortRectifyMap(K(c2.camera), D(c2.camera), R2, P2, size, CV_16SC2, m2x, m2y);
  const double f_rect = P1.at<double>(0, 0), baseline = -P2.at<double>(0, 3) / f_rect;
  const int min_disp = int(std::floor(f_rect * baseline / o.settings.max_depth_mm));
  const int max_disp = int(std::ceil(f_rect * baseline / o.settings.min_depth_mm));
  const int num_disp = ((max_disp - min_disp + 15) / 16) * 16;
  auto matcher = cv::StereoSGBM::create(min_disp, num_disp, 5, 8 * 25, 32 * 25, 1, 63, 10, 100, 2,
                                        cv::StereoSGBM::MODE_SGBM_3WAY);
  cv::Mat disp;
  std::vector<double> times;
  sgbm_frames(*matcher, b->images[0], b->images[2], m1x, m1y, m2x, m2y, o.repeat, &disp, &times);
  /* depth along the rays of the virtual reference grid: pixel -> ray -> rectified pixel
   * (exact), disparity of the nearest rectified pixel, point = Q (x_r, y_r, d, 1) */
  CameraModel vc = CameraModel::ideal(width, height, c0.camera.fx, c0.camera.cx, c0.camera.cy);
  vc.fy = c0.camera.fy;
  std::vector<float> depth(size_t(width) * size_t(height), NAN);
  Eigen::Matrix3d r1;
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 3; ++c) r1(a, c) = R1.at<double>(a, c);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const Eigen::Vector3d ray = r1 * Eigen::Vector3d((u - vc.cx) / vc.fx, (v - vc.cy) / vc.fy, 1);
      if (ray.z() <= 0) continue;
      const double xr = P1.at<double>(0, 0) * ray.x() / ray.z() + P1.at<double>(0, 2);
      const double yr = P1.at<double>(1, 1) * ray.y() / ray.z() + P1.at<double>(1, 2);
      const int xi = int(std::lround(xr)), yi = int(std::lround(yr));
      if (xi < 0 || yi < 0 || xi >= width || yi >= height) continue;
      const short d16 = disp.at<short>(yi, xi);
      if (d16 < min_disp * 16) continue; /* invalid: (min_disp - 1) * 16 */
      const double d = d16 / 16.0;
      const cv::Mat X = Q * cv::Mat((cv::Mat_<double>(4, 1) << xr, yr, d, 1.0));
      const Eigen::Vector3d pr(X.at<double>(0) / X.at<double>(3), X.at<double>(1) / X.at<double>(3),
                               X.at<double>(2) / X.at<double>(3));
      depth[size_t(v) * size_t(width) + size_t(u)] = float((r1.transpose() * pr).z());
    }
  Row row;
  row.name = "OpenCV StereoSGBM 3-way 5x5, 0+2";
  if (o.score) row.score = score_depth_map(depth.data(), scene.truth(0, 0, vc), scene.camera_count());
  row.ms = median(times) * 1e-3;
  b->rows.push_back(row);
  if (o.score) print_row(row);
  std::printf("    disparities %d..%d (%d), %.1f ms (rectification remap + compute)\n", min_disp, min_disp + num_disp,
              num_disp, row.ms);
  if (!o.save.empty() && o.score) save_error_map(o.save + "/sgbm-error.png", depth, scene.truth(0, 0, vc), width, height);
}

/* 001's eq. 9 (five views against the best single pair) and the speed table, ours beside SGBM. */
void print_summary(const BenchOptions &o, const std::vector<Row> &rows, double best_pair_rms) {
  if (o.pairs && o.ours) {
    const DepthScore &five = rows[0].score;
    std::printf("\neq. 9: five views vs the best single pair, RMS of the non-gross errors: %.3f mm vs %.3f mm = %.2fx "
                "(sqrt(3) = 1.73 for 3 pairs, sqrt(4) = 2 for 4)\n",
                five.rms_rest_mm, best_pair_rms, best_pair_rms / five.rms_rest_mm);
    if (o.all_k && rows.size() > 1)
      std::printf("       all 4 pairs: %.3f mm, %.2fx\n", rows[1].score.rms_rest_mm,
                  best_pair_rms / rows[1].score.rms_rest_mm);
  }
  const Row *sg = nullptr;
  for (const Row &r : rows)
    if (r.name.rfind("OpenCV", 0) == 0) sg = &r;
  std::printf("\nspeed on one core, %dx%d:\n", o.width, o.height);
  if (o.ours) std::printf("  multiviewstereo 5 views:  %8.1f ms  (%.1f depth maps/s)\n", rows[0].ms, 1000.0 / rows[0].ms);
  if (sg && o.ours)
    std::printf("  StereoSGBM one pair:      %8.1f ms  (%.1f depth maps/s); SGBM / ours %.2f\n", sg->ms, 1000.0 / sg->ms,
                sg->ms / rows[0].ms);
  else if (sg)
    std::printf("  StereoSGBM one pair:      %8.1f ms  (%.1f depth maps/s)\n", sg->ms, 1000.0 / sg->ms);
  std::printf("  001 (workstation, 1920x1080, 5 views): low resolution < 2000 ms, high resolution 420000 ms\n");
}

/* --save: the five-view depth map, its error map and how many cameras see each pixel (docs/rig.md). */
void save_pictures(const BenchOptions &o, const RigScene &scene, const RigStereo &main_stereo, SweepOutput &main_out) {
  const int width = o.width, height = o.height;
  cv::Mat dm(height, width, CV_32F, main_out.depth_mm.data());
  cv::Mat d8;
  dm.convertTo(d8, CV_8U, -2, 2 * 480);
  cv::imwrite(o.save + "/mvs-depth.png", d8);
  const RigTruth truth = scene.truth(0, 0, main_stereo.virtual_camera());
  save_error_map(o.save + "/mvs-error.png", main_out.depth_mm, truth, width, height);
  cv::Mat seen(height, width, CV_8U);
  for (int i = 0; i < width * height; ++i)
    seen.at<uint8_t>(i / width, i % width) = uint8_t(50 * __builtin_popcount(truth.seen_by[size_t(i)]));
  cv::imwrite(o.save + "/seen-by.png", seen);
}

}  // namespace

int main(int argc, char **argv) {
  BenchOptions opts;
  if (const auto status = parse_bench_options(argc, argv, &opts)) return *status;
  cv::setNumThreads(1);

  RigSceneParams params = RigSceneParams::defaults();
  params.width = opts.width;
  params.height = opts.height;
  if (opts.texture_scale > 0) params.texture_scale_mm = opts.texture_scale;
  if (opts.read_noise >= 0) params.read_noise = opts.read_noise;
  if (opts.contrast >= 0) params.texture_contrast = opts.contrast;
  const double t_render = now_us();
  RigScene scene(params);
  const std::vector<cv::Mat> images = render_views(scene, opts.cache);
  const double t_truth = now_us();
  std::printf("scene: %dx%d, 5 cameras, rendered in %.1f s\n", opts.width, opts.height, (t_truth - t_render) * 1e-6);

  BenchRun run{opts, scene, images, RigTruth(), false, {}};
  std::printf("\naccuracy against the exact depth, face region of interest (undistorted reference grid):\n");
  print_header();
  std::unique_ptr<RigStereo> main_stereo;
  SweepOutput main_out;
  const std::vector<int> all = {0, 1, 2, 3, 4};
  const int best_views = opts.settings.best_views > 0 ? opts.settings.best_views : 3;
  if (opts.ours)
    main_stereo = run_multiviewstereo(&run, "multiviewstereo 5 views, best " + std::to_string(best_views) + " of 4",
                                      all, best_views, true, &main_out);
  if (opts.all_k) {
    SweepOutput out;
    run_multiviewstereo(&run, "multiviewstereo 5 views, all 4", all, 4, false, &out);
  }
  double best_pair_rms = HUGE_VAL;
  if (opts.pairs) {
    const char *names[5] = {"", "left", "right", "top", "bottom"};
    for (int j = 1; j <= 4; ++j) {
      SweepOutput out;
      run_multiviewstereo(&run, std::string("multiviewstereo pair 0+") + std::to_string(j) + " (" + names[j] + ")",
                          {0, j}, 1, false, &out);
      best_pair_rms = std::min(best_pair_rms, run.rows.back().score.rms_rest_mm);
    }
  }
  if (opts.sgbm) run_sgbm(&run);
  print_summary(opts, run.rows, best_pair_rms);
  if (!opts.save.empty() && opts.ours && opts.score) save_pictures(opts, scene, *main_stereo, main_out);
  return 0;
}
