// SPDX-License-Identifier: LGPL-2.1-or-later
/* laser3d-depth-view: a colour picture of a multiviewstereo depth map, with a scale bar in mm.
 *
 *   laser3d-depth-view --input depth.png --output depth-colour.png [--scale 0.02] [--offset 0]
 *                      [--min MM] [--max MM] [--title TEXT]
 *
 * The input is the element's GRAY16_LE output saved as a 16-bit PNG (pngenc after videoconvert
 * to GRAY16_BE): depth = offset + scale * value mm, 0 = no depth (multiviewstereo's depth-scale
 * and depth-offset; the caps carry them). Depths are mapped with OpenCV's TURBO colour map
 * between --min and --max (default: the 1st and 99th percentiles of the valid depths), no depth
 * is black; the bar on the right is labelled in mm. Written atomically.
 *
 * --truth depth.tiff scores the map against laser3d-rig-scene's exact depth of the same grid
 * (and its depth-surface.png) and prints the share within 0.5 / 1 / 3 mm, the gross errors and
 * the coverage of the face (rig_scene.h score_depth_map), one line. With --rig (the rig file the
 * depth map was made with) and --truth-rig (the true one) the comparison is in 3D: every depth
 * is back-projected with the depth map's camera (camera 0 of --rig, undistorted) and compared
 * with the exact depth where that point projects in the truth's grid (camera 0 of
 * --truth-rig), so a calibrated rig is scored against the true surface, not the true pixels.
 */
#include <laser3d/calibration/calib_file.h>
#include <laser3d/calibration/false_colour.h>
#include <laser3d/calibration/rig_file.h>
#include <laser3d/simulation/rig_scene.h>

#include "tool_args.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <optional>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace laser3d;

namespace {

void usage(FILE *out) {
  std::fprintf(out,
               "usage: laser3d-depth-view --input DEPTH.png --output PICTURE.png [options]\n"
               "  --input FILE     16-bit PNG of a multiviewstereo depth map (0 = no depth)\n"
               "  --output FILE    colour picture (PNG)\n"
               "  --scale MM       mm per level (multiviewstereo depth-scale, 0.02)\n"
               "  --offset MM      depth of level 0 (multiviewstereo depth-offset, 0)\n"
               "  --min MM         depth of the first colour (default: 1st percentile)\n"
               "  --max MM         depth of the last colour (default: 99th percentile)\n"
               "  --title TEXT     caption above the bar\n"
               "  --truth FILE     score against laser3d-rig-scene's exact depth (float TIFF + -surface.png)\n"
               "  --rig FILE       the rig file the depth map was made with (3D comparison, see above)\n"
               "  --truth-rig FILE the true rig file of the truth's grid\n"
               "  -h, --help\n");
}

/* The image as stored, or empty after one line saying why it cannot be read. */
cv::Mat read_image(const std::string &path) {
  std::string error;
  const cv::Mat image = laser3d::read_image_file(path, cv::IMREAD_UNCHANGED, &error);
  if (image.empty()) std::fprintf(stderr, "laser3d-depth-view: %s\n", error.c_str());
  return image;
}

}  // namespace

int main(int argc, char **argv) {
  std::string input, output, title = "depth, mm", truth_file, rig_file, truth_rig_file;
  double scale = 0.02, offset = 0, lo = NAN, hi = NAN;
  tools::ArgParser args("laser3d-depth-view", usage);
  args.text("--input", &input)
      .text("--output", &output)
      .number("--scale",
              [&](double v) {
                if (!(v > 0)) throw tools::UsageError("--scale must be positive", true);
                scale = v;
              })
      .number("--offset", &offset)
      .number("--min", &lo)
      .number("--max", &hi)
      .text("--title", &title)
      .text("--truth", &truth_file)
      .text("--rig", &rig_file)
      .text("--truth-rig", &truth_rig_file);
  if (const auto status = args.parse(argc, argv)) return *status;
  if (input.empty() || output.empty()) return args.usage_error("--input and --output are required");

  const cv::Mat raw = read_image(input);
  if (raw.empty()) return 1;
  if (raw.type() != CV_16UC1) {
    std::fprintf(stderr, "laser3d-depth-view: %s: expected a 16-bit single-channel PNG, got %d channel(s) of %d bytes\n",
                 input.c_str(), raw.channels(), int(raw.elemSize1()));
    return 1;
  }
  const FalseColourPicture picture = false_colour_picture(raw, offset, scale, lo, hi, title);
  if (picture.valid == 0) {
    std::fprintf(stderr, "laser3d-depth-view: %s: no pixel has a depth\n", input.c_str());
    return 1;
  }
  try {
    save_false_colour_png(picture, output);
  } catch (const std::exception &e) {
    std::fprintf(stderr, "laser3d-depth-view: %s\n", e.what());
    return 1;
  }
  double lowest = INFINITY, highest = -INFINITY;
  for (int y = 0; y < raw.rows; ++y)
    for (int x = 0; x < raw.cols; ++x)
      if (const uint16_t v = raw.at<uint16_t>(y, x)) {
        lowest = std::min(lowest, offset + scale * v);
        highest = std::max(highest, offset + scale * v);
      }
  std::printf("%s: %zu pixels with depth, %.1f .. %.1f mm (colours %.1f .. %.1f mm)\n", output.c_str(),
              picture.valid, lowest, highest, picture.lo_mm, picture.hi_mm);
  if (!truth_file.empty()) {
    const std::string surface_file = truth_file.substr(0, truth_file.rfind('.')) + "-surface.png";
    const cv::Mat truth = read_image(truth_file), surface = truth.empty() ? cv::Mat() : read_image(surface_file);
    if (surface.empty()) return 1;
    if (truth.type() != CV_32FC1 || truth.size() != raw.size() || surface.type() != CV_8UC1 ||
        surface.size() != raw.size()) {
      std::fprintf(stderr, "laser3d-depth-view: %s / %s: expected a %dx%d float depth TIFF and 8-bit labels\n",
                   truth_file.c_str(), surface_file.c_str(), raw.cols, raw.rows);
      return 1;
    }
    /* the cameras of the two grids (undistorted camera 0 of each rig), the same by default */
    std::optional<CameraModel> map_camera, truth_camera;
    try {
      if (!rig_file.empty()) map_camera = load_rig(rig_file).cameras[0].camera.scaled_to(raw.cols, raw.rows);
      if (!truth_rig_file.empty())
        truth_camera = load_rig(truth_rig_file).cameras[0].camera.scaled_to(raw.cols, raw.rows);
    } catch (const std::exception &e) {
      std::fprintf(stderr, "laser3d-depth-view: %s\n", e.what());
      return 1;
    }
    if (bool(map_camera) != bool(truth_camera)) return args.usage_error("--rig and --truth-rig go together");
    RigTruth t;
    t.width = raw.cols;
    t.height = raw.rows;
    std::vector<float> depth(size_t(raw.total()));
    for (int y = 0; y < raw.rows; ++y)
      for (int x = 0; x < raw.cols; ++x) {
        const size_t i = size_t(y) * size_t(raw.cols) + size_t(x);
        const uint16_t v = raw.at<uint16_t>(y, x);
        depth[i] = v ? float(offset + scale * v) : NAN;
        float truth_depth = truth.at<float>(y, x);
        uint8_t label = surface.at<uint8_t>(y, x);
        if (map_camera && v) {
          /* the point, then where the truth's camera sees it: its exact depth there */
          const double z = depth[i];
          const Eigen::Vector3d p(z * (x - map_camera->cx) / map_camera->fx, z * (y - map_camera->cy) / map_camera->fy, z);
          const double u = truth_camera->fx * p.x() / p.z() + truth_camera->cx;
          const double vt = truth_camera->fy * p.y() / p.z() + truth_camera->cy;
          const int u0 = int(std::floor(u)), w0 = int(std::floor(vt));
          truth_depth = NAN;
          if (u0 >= 0 && w0 >= 0 && u0 + 1 < raw.cols && w0 + 1 < raw.rows) {
            const double fu = u - u0, fw = vt - w0;
            const double d = (1 - fw) * ((1 - fu) * truth.at<float>(w0, u0) + fu * truth.at<float>(w0, u0 + 1)) +
                             fw * ((1 - fu) * truth.at<float>(w0 + 1, u0) + fu * truth.at<float>(w0 + 1, u0 + 1));
            truth_depth = float(d); /* NaN next to pixels without a surface */
            label = surface.at<uint8_t>(int(std::lround(vt)), int(std::lround(u)));
          }
        }
        t.depth_mm.push_back(truth_depth);
        t.surface.push_back(label);
        t.seen_by.push_back(0xffff);
      }
    const DepthScore s = score_depth_map(depth.data(), t);
    std::printf("against %s: face coverage %.2f %%, within 0.5 mm %.2f %%, within 1 mm %.2f %%, within 3 mm %.2f %%, "
                "gross (> 10 mm) %.3f %%, RMS of the rest %.3f mm, patch with depth %zu of %zu\n",
                truth_file.c_str(), 100 * s.coverage(), 100 * s.share(s.within_05), 100 * s.share(s.within_1),
                100 * s.share(s.within_3), 100 * s.share(s.gross), s.rms_rest_mm, s.patch_valid, s.patch);
  }
  return 0;
}
