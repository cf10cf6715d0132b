// SPDX-License-Identifier: LGPL-2.1-or-later
/* laser3d-calibrate-rig: the rig calibration of 001 (sections 3.5-3.6, 4.1.2) from checkerboard
 * views that every camera took at the same instants.
 *
 *   laser3d-calibrate-rig --board 8x6 --square 20 --baseline 75 -o rig.yaml \
 *       --camera 'views/cam0-*.pgm' --camera 'views/cam1-*.pgm' ... --camera 'views/cam4-*.pgm'
 *
 * Each --camera is a file pattern (glob, sorted by name) of one camera's views, the first camera
 * the reference; the n-th file of every camera is the same instant. Per camera: intrinsics
 * (cv::calibrateCamera with 5 coefficients, or --fisheye), then its pose relative to the
 * reference (cv::stereoCalibrate, intrinsics fixed), then a joint Levenberg-Marquardt refinement
 * of every camera pose and every board pose over all the corners (rig_calibration.h). The report
 * lists every camera (RMS of the three steps, pose, its 1-sigma uncertainty, 001's checks:
 * translation near --baseline along one axis, rotation diagonal > 0.98) and every view (RMS per
 * camera, rejected views and why). The rig file (docs/formats.md) is written atomically.
 *
 * Exit status: 0 done; 1 the calibration failed or its joint RMS exceeds --max-rms; 2 usage;
 * 3 (with --strict) one of 001's checks failed.
 */
#include <laser3d/calibration/calib_file.h>
#include <laser3d/calibration/calibration.h>
#include <laser3d/calibration/rig_calibration.h>
#include <laser3d/calibration/rig_file.h>

#include "tool_args.h"

#include <opencv2/imgcodecs.hpp>

#include <glob.h>

#include <algorithm>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

using namespace laser3d;

namespace {

void usage(FILE *out) {
  std::fprintf(out,
               "usage: laser3d-calibrate-rig --camera PATTERN --camera PATTERN [...] -o RIG.yaml [options]\n"
               "  --camera PATTERN      one camera's views (glob, sorted); repeat per camera, the reference first\n"
               "  --board COLSxROWS     inner corners of the checkerboard (8x6 = 001's 9 x 7 squares)\n"
               "  --square MM           square size, mm (20)\n"
               "  --fisheye             OpenCV's fisheye model for every camera\n"
               "  --baseline MM         nominal distance of every camera from the reference, for 001's check\n"
               "  --names A,B,...       camera names for the rig file (centre,left,right,top,bottom)\n"
               "  --reject-above PX     a view is bad only above this RMS (intrinsics 0.5, joint 1.0)\n"
               "  --reject-factor K     ... and above K x the median view RMS (3)\n"
               "  --min-views N         views every camera must share with the reference (4)\n"
               "  --max-rms PX          fail (exit 1) if the joint RMS is larger (1.0)\n"
               "  --strict              exit 3 when one of 001's checks fails\n"
               "  --report FILE         also write the report to FILE\n"
               "  -o, --output FILE     rig file to write (atomically)\n");
}

std::vector<std::string> expand(const std::string &pattern) {
  glob_t g{};
  std::vector<std::string> out;
  if (::glob(pattern.c_str(), 0, nullptr, &g) == 0)
    for (size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  globfree(&g);
  std::sort(out.begin(), out.end());
  return out;
}

std::string base_name(const std::string &path) {
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

/* What the command line asks for. */
struct RigToolOptions {
  RigCalibrationOptions calibration;
  std::vector<std::string> patterns;
  std::string output, report_file;
  double baseline = 0, max_rms = 1.0;
  bool strict = false;
};

/* Parses the command line into *opts; returns an exit status when the tool must stop (--help, a
 * usage error), nothing when it can go on. */
std::optional<int> parse_options(int argc, char **argv, RigToolOptions *opts) {
  RigCalibrationOptions &options = opts->calibration;
  std::string names;
  bool reject_given = false;
  double reject_above = 0;
  tools::ArgParser args("laser3d-calibrate-rig", usage);
  args.texts("--camera", &opts->patterns)
      .text("--board",
            [&](const std::string &v) {
              const auto size = tools::parse_size(v);
              if (!size || size->first < 2 || size->second < 2)
                throw tools::UsageError("--board: expected COLSxROWS inner corners (at least 2x2), got '" + v + "'", true);
              options.board.cols = size->first;
              options.board.rows = size->second;
            })
      .number("--square",
              [&](double v) {
                if (!(v > 0)) throw tools::UsageError("--square must be positive", true);
                options.board.square_mm = v;
              })
      .flag("--fisheye", [&] { options.camera.lens = LensModel::Fisheye; })
      .number("--baseline",
              [&](double v) {
                if (!(v > 0)) throw tools::UsageError("--baseline must be positive", true);
                opts->baseline = v;
              })
      .text("--names", &names)
      .number("--reject-above",
              [&](double v) {
                if (!(v > 0)) throw tools::UsageError("--reject-above must be positive", true);
                reject_above = v;
                reject_given = true;
              })
      .number("--reject-factor",
              [&](double v) {
                if (!(v >= 1)) throw tools::UsageError("--reject-factor must be at least 1", true);
                options.reject_factor = options.camera.reject_factor = v;
              })
      .integer("--min-views",
               [&](int v) {
                 if (v < 3) throw tools::UsageError("--min-views must be at least 3", true);
                 options.min_views = options.camera.min_views = v;
               })
      .number("--max-rms", &opts->max_rms)
      .flag("--strict", [&] { opts->strict = true; })
      .text("--report", &opts->report_file)
      .text("-o|--output", &opts->output);
  if (const auto status = args.parse(argc, argv)) return *status;
  if (opts->patterns.size() < 2)
    return args.usage_error("at least two --camera patterns are needed (the reference first)");
  if (opts->output.empty()) return args.usage_error("-o FILE is required");
  if (reject_given) options.reject_above_px = options.camera.reject_above_px = reject_above;
  if (!names.empty()) {
    size_t start = 0;
    for (;;) {
      const size_t comma = names.find(',', start);
      options.names.push_back(names.substr(start, comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  }
  return std::nullopt;
}

/* Every camera's images and the checkerboard corners found in them. */
struct RigViews {
  std::vector<std::vector<CalibrationView>> views;
  std::vector<cv::Size> sizes;
};

/* Reads every camera's views (the n-th file of every pattern is the same instant) and finds the
 * board in each; prints one line per camera. False, after a one-line error, when a pattern matches
 * nothing, the cameras disagree on the number of views, or an image is unreadable or of another size. */
bool load_views(const std::vector<std::string> &patterns, const BoardSpec &board, RigViews *out) {
  std::vector<std::vector<CalibrationView>> &views = out->views;
  std::vector<cv::Size> &sizes = out->sizes;
  size_t count = 0;
  for (size_t c = 0; c < patterns.size(); ++c) {
    const std::vector<std::string> files = expand(patterns[c]);
    if (files.empty()) {
      std::fprintf(stderr, "laser3d-calibrate-rig: camera %zu: no file matches '%s'\n", c, patterns[c].c_str());
      return false;
    }
    if (c == 0) count = files.size();
    if (files.size() != count) {
      std::fprintf(stderr,
                   "laser3d-calibrate-rig: camera %zu has %zu views ('%s'), the reference has %zu: every camera needs "
                   "one image per instant\n",
                   c, files.size(), patterns[c].c_str(), count);
      return false;
    }
    std::vector<CalibrationView> camera_views;
    cv::Size size;
    int found = 0;
    for (const std::string &f : files) {
      std::string error;
      const cv::Mat gray = read_image_file(f, cv::IMREAD_GRAYSCALE, &error);
      if (gray.empty()) {
        std::fprintf(stderr, "laser3d-calibrate-rig: %s\n", error.c_str());
        return false;
      }
      if (size.area() == 0) size = gray.size();
      if (gray.size() != size) {
        std::fprintf(stderr, "laser3d-calibrate-rig: %s is %dx%d, the camera's other views are %dx%d\n", f.c_str(),
                     gray.cols, gray.rows, size.width, size.height);
        return false;
      }
      CalibrationView v;
      v.name = base_name(f);
      if (const auto corners = find_checkerboard(gray, board)) {
        v.corners = *corners;
        ++found;
      }
      camera_views.push_back(std::move(v));
    }
    std::printf("camera %zu: %zu images (%dx%d), board found in %d\n", c, files.size(), size.width, size.height, found);
    views.push_back(std::move(camera_views));
    sizes.push_back(size);
  }
  /* the report names a view by all its files */
  for (size_t v = 0; v < count; ++v)
    for (size_t c = 1; c < views.size(); ++c) views[0][v].name += (c == 1 ? " + " : ", ") + views[c][v].name;
  return true;
}

/* Prints the report (and writes it to --report), writes the rig file atomically; returns the exit
 * status: 1 when a file cannot be written or the joint RMS exceeds --max-rms, 3 when --strict and
 * one of 001's checks fails, 0 otherwise. */
int write_results(RigCalibration &cal, const RigToolOptions &opts) {
  const RigCalibrationOptions &options = opts.calibration;
  const std::string report = format_rig_report(cal, opts.baseline);
  std::fputs(report.c_str(), stdout);
  if (!opts.report_file.empty()) {
    std::string error;
    if (!write_file_atomically(opts.report_file, [&](FILE *f) { return std::fputs(report.c_str(), f) >= 0; }, &error)) {
      std::fprintf(stderr, "laser3d-calibrate-rig: %s: %s\n", opts.report_file.c_str(), error.c_str());
      return 1;
    }
  }
  try {
    cal.rig.comment = "laser3d-calibrate-rig: " + std::to_string(cal.used_views) + " views, board " +
                      std::to_string(options.board.cols) + "x" + std::to_string(options.board.rows) + " of " +
                      std::to_string(options.board.square_mm) + " mm";
    save_model_file(cal.rig, opts.output, "Rig calibration by laser3d-calibrate-rig (docs/calibration.md).");
  } catch (const std::exception &e) {
    std::fprintf(stderr, "laser3d-calibrate-rig: %s\n", e.what());
    return 1;
  }
  std::printf("wrote %s\n", opts.output.c_str());
  if (cal.rms_px > opts.max_rms) {
    std::fprintf(stderr, "laser3d-calibrate-rig: joint RMS %.3f px exceeds --max-rms %.3f px\n", cal.rms_px,
                 opts.max_rms);
    return 1;
  }
  if (opts.strict) {
    for (const RigCheck &k : check_rig(cal.rig, opts.baseline))
      if (!k.rotation_ok || !k.baseline_ok) {
        std::fprintf(stderr, "laser3d-calibrate-rig: camera %d fails 001's sanity checks (see the report)\n", k.camera);
        return 3;
      }
  }
  return 0;
}

}  // namespace

int main(int argc, char **argv) {
  RigToolOptions opts;
  if (const auto status = parse_options(argc, argv, &opts)) return *status;
  RigViews loaded;
  if (!load_views(opts.patterns, opts.calibration.board, &loaded)) return 1;
  RigCalibration cal;
  try {
    cal = calibrate_rig(loaded.views, loaded.sizes, opts.calibration);
  } catch (const std::exception &e) {
    std::fprintf(stderr, "laser3d-calibrate-rig: %s\n", e.what());
    return 1;
  }
  return write_results(cal, opts);
}
