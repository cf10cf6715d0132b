// SPDX-License-Identifier: LGPL-2.1-or-later
/* laser3d-rig-scene: renders the synthetic five-camera rig of 001 (laser3d::RigScene) to image
 * files, the way the rig's boards write their captures (PGM, 001 section 3.3), plus the true rig
 * file and the exact depth of the reference.
 *
 *   laser3d-rig-scene --output DIR                      five views of the face at t = 0:
 *                                                       DIR/cam0.pgm .. cam4.pgm
 *   laser3d-rig-scene --output DIR --captures 3 --interval-ms 100 --velocity 0,0,50
 *                                                       DIR/cam0-00000.pgm ... (multifilesrc)
 *   laser3d-rig-scene --output DIR --mode checkerboard --views 12
 *                                                       DIR/cam0-00.pgm ... board views
 *   --rig-file rig.yaml   also write the true calibration (the rig the images were rendered with)
 *   --truth depth.tiff    the reference's exact depth per pixel of the undistorted reference grid
 *                         (32-bit float TIFF, mm, NaN where nothing; what the tests score against)
 *                         and beside it depth-surface.png, what each pixel sees (RigSurface: 1 wall,
 *                         2 head, 3 face, 4 untextured patch)
 *   --size 640x480, --bits 8|16, --seed N, --skew-ms a,b,c,d,e (per camera time offsets),
 *   --texture-scale MM, --read-noise DN
 *
 * Every file is written atomically (temporary name + rename).
 */
#include <laser3d/calibration/calib_file.h>
#include <laser3d/calibration/rig_file.h>
#include <laser3d/simulation/rig_scene.h>

#include "tool_args.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

using namespace laser3d;

namespace {

void usage(FILE *out) {
  std::fprintf(out,
               "usage: laser3d-rig-scene --output DIR [options]\n"
               "  --output DIR         folder for the images (must exist)\n"
               "  --mode MODE          face (default) or checkerboard (rig calibration views)\n"
               "  --size WxH           image size (640x480)\n"
               "  --bits N             8 (default) or 16 bit PGM\n"
               "  --captures N         face: N captures (files cam<c>-<index>.pgm); 0 = one, named cam<c>.pgm\n"
               "  --interval-ms MS     face: time between captures (100)\n"
               "  --velocity X,Y,Z     face: subject velocity, mm/s (0,0,0)\n"
               "  --skew-ms A,B,...    per camera capture time offset, ms (0)\n"
               "  --views N            checkerboard: board views, spread over the 001 protocol (default: all of its\n"
               "                       27 positions that every camera sees)\n"
               "  --seed N             noise and texture seed (1)\n"
               "  --texture-scale MM   face texture wavelength (3)\n"
               "  --read-noise DN      sensor read noise (1)\n"
               "  --rig-file FILE      write the true rig file too\n"
               "  --truth FILE         write the reference's exact depth (float TIFF, mm) for capture 0\n"
               "  -h, --help\n");
}

std::vector<double> numbers(const std::string &text, size_t count, const char *option) {
  const auto v = tools::parse_numbers(text, count);
  if (!v) throw tools::UsageError(std::string(option) + ": expected " + (count ? std::to_string(count) + " " : "") +
                                      "comma-separated numbers, got '" + text + "'", true);
  return *v;
}

void write_image(const std::string &path, const cv::Mat &image) {
  std::vector<uchar> bytes;
  if (!cv::imencode(path.substr(path.rfind('.')), image, bytes))
    throw std::runtime_error(path + ": cannot encode");
  std::string error;
  if (!write_file_atomically(
          path, [&](FILE *f) { return std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size(); }, &error))
    throw std::runtime_error(path + ": " + error);
}

cv::Mat to_mat(const RigView &v, int bits) {
  if (bits == 16) {
    const std::vector<uint16_t> g = v.gray16();
    return cv::Mat(v.height, v.width, CV_16U, const_cast<uint16_t *>(g.data())).clone();
  }
  const std::vector<uint8_t> g = v.gray8();
  return cv::Mat(v.height, v.width, CV_8U, const_cast<uint8_t *>(g.data())).clone();
}

}  // namespace

int main(int argc, char **argv) {
  std::string output, mode = "face", rig_file, truth_file;
  int width = 640, height = 480, bits = 8, captures = 0, views = 0;
  double interval_ms = 100, texture_scale = 3, read_noise = 1;
  int seed = 1;
  std::vector<double> velocity{0, 0, 0}, skew;
  tools::ArgParser args("laser3d-rig-scene", usage);
  args.text("--output", &output)
      .text("--mode", &mode)
      .text("--size",
            [&](const std::string &v) {
              const auto size = tools::parse_size(v);
              if (!size || size->first < 16 || size->second < 16 || size->first > 4096 || size->second > 4096)
                throw tools::UsageError("--size: expected WxH between 16x16 and 4096x4096, got '" + v + "'", true);
              width = size->first;
              height = size->second;
            })
      .integer("--bits",
               [&](int v) {
                 if (v != 8 && v != 16) throw tools::UsageError("--bits: 8 or 16", true);
                 bits = v;
               })
      .integer("--captures",
               [&](int v) {
                 if (v < 0 || v > 100000) throw tools::UsageError("--captures: 0..100000", true);
                 captures = v;
               })
      .number("--interval-ms", &interval_ms)
      .text("--velocity", [&](const std::string &v) { velocity = numbers(v, 3, "--velocity"); })
      .text("--skew-ms", [&](const std::string &v) { skew = numbers(v, 0, "--skew-ms"); })
      .integer("--views",
               [&](int v) {
                 if (v < 1) throw tools::UsageError("--views: at least 1", true);
                 views = v;
               })
      .integer("--seed", &seed)
      .number("--texture-scale", &texture_scale)
      .number("--read-noise", &read_noise)
      .text("--rig-file", &rig_file)
      .text("--truth", &truth_file);
  if (const auto status = args.parse(argc, argv)) return *status;
  if (output.empty()) return args.usage_error("--output DIR is required");
  if (mode != "face" && mode != "checkerboard") return args.usage_error("--mode: face or checkerboard");

  try {
    RigSceneParams p = RigSceneParams::defaults(mode == "face" ? RigSceneMode::Face : RigSceneMode::Checkerboard);
    p.width = width;
    p.height = height;
    p.seed = uint32_t(seed);
    p.texture_scale_mm = texture_scale;
    p.read_noise = read_noise;
    p.velocity_mm_s = Eigen::Vector3d(velocity[0], velocity[1], velocity[2]);
    if (mode == "checkerboard") {
      p.board_poses = default_board_poses(p.rig, width, height, p.board_cols, p.board_rows, p.board_square_mm,
                                          p.board_margin_mm);
      if (views > 0 && views < int(p.board_poses.size())) {
        /* spread over the protocol (all depths and positions), not its first few */
        std::vector<RigBoardPose> picked;
        for (int k = 0; k < views; ++k)
          picked.push_back(p.board_poses[size_t(k * int(p.board_poses.size()) / views)]);
        p.board_poses = picked;
      }
    }
    RigScene scene(p);
    const int cameras = scene.camera_count();
    if (!skew.empty() && int(skew.size()) != cameras)
      throw tools::UsageError("--skew-ms: one value per camera (" + std::to_string(cameras) + ")", true);
    const char *ext = ".pgm";
    if (mode == "face") {
      const int n = std::max(1, captures);
      for (int k = 0; k < n; ++k)
        for (int c = 0; c < cameras; ++c) {
          const double t_ms = k * interval_ms + (skew.empty() ? 0 : skew[size_t(c)]);
          const RigView v = scene.render(c, int64_t(std::llround(t_ms * 1e6)));
          char name[64];
          if (captures == 0)
            std::snprintf(name, sizeof name, "/cam%d%s", c, ext);
          else
            std::snprintf(name, sizeof name, "/cam%d-%05d%s", c, k, ext);
          write_image(output + name, to_mat(v, bits));
        }
      std::printf("wrote %d x %d views (%dx%d, %d bit) to %s\n", n, cameras, width, height, bits, output.c_str());
    } else {
      const int n = int(p.board_poses.size());
      for (int k = 0; k < n; ++k)
        for (int c = 0; c < cameras; ++c) {
          const RigView v = scene.render(c, int64_t(k) * p.view_interval_ns);
          char name[64];
          std::snprintf(name, sizeof name, "/cam%d-%02d%s", c, k, ext);
          write_image(output + name, to_mat(v, bits));
        }
      std::printf("wrote %d board views x %d cameras (%dx%d) to %s\n", n, cameras, width, height, output.c_str());
    }
    if (!rig_file.empty()) {
      save_model_file(scene.rig(), rig_file, "The true calibration of laser3d-rig-scene's synthetic rig (" + std::to_string(width) +
                                     "x" + std::to_string(height) + ").");
      std::printf("wrote the true rig to %s\n", rig_file.c_str());
    }
    if (!truth_file.empty()) {
      const CameraModel &ref = scene.rig().cameras[0].camera;
      CameraModel grid = CameraModel::ideal(ref.width, ref.height, ref.fx, ref.cx, ref.cy);
      grid.fy = ref.fy;
      const RigTruth t = scene.truth(0, int64_t(std::llround((skew.empty() ? 0 : skew[0]) * 1e6)), grid);
      cv::Mat depth(t.height, t.width, CV_32F, const_cast<float *>(t.depth_mm.data()));
      write_image(truth_file, depth.clone());
      cv::Mat surface(t.height, t.width, CV_8U, const_cast<uint8_t *>(t.surface.data()));
      write_image(truth_file.substr(0, truth_file.rfind('.')) + "-surface.png", surface.clone());
      std::printf("wrote the reference's exact depth to %s\n", truth_file.c_str());
    }
  } catch (const tools::UsageError &e) {
    std::fprintf(stderr, "laser3d-rig-scene: %s\n", e.what());
    return 2;
  } catch (const std::exception &e) {
    std::fprintf(stderr, "laser3d-rig-scene: %s\n", e.what());
    return 1;
  }
  return 0;
}
