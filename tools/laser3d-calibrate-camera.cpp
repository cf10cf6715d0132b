// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laser3d-calibrate-camera: camera calibration from checkerboard views (002 G.0.1, III.C.1).
 *
 *   laser3d-calibrate-camera --board 9x6 --square 25 -o camera.yaml view-*.png
 *   laser3d-calibrate-camera --board 9x6 --square 20 --fisheye -o camera.yaml \
 *       --source "v4l2src device=/dev/video0 ! video/x-raw,format=YUY2,width=1280,height=960" --frames 40
 *
 * Images are files (any format OpenCV reads) or the frames of a gst-launch source. The board is
 * found with cv::findChessboardCorners + cornerSubPix, the camera calibrated with
 * cv::calibrateCamera (5 coefficients) or cv::fisheye::calibrate; views whose reprojection RMS
 * is above both --reject-above px and --reject-factor x the median are dropped (worst first) and
 * the camera recalibrated. The report lists every view; the camera file (OpenCV
 * calibration-sample format) is written atomically. 002 calibrates at 1280x960 and runs at
 * 640x480: the elements scale the file to the stream themselves (CameraModel::scaled_to).
 * Exit status 1 when the calibration fails or its RMS exceeds --max-rms.
 */
#include <laser3d/calibration/calib_file.h>
#include <laser3d/calibration/calibration.h>
#include <laser3d/calibration/model_files.h>

#include "cone_tool_util.h"
#include "tool_args.h"

#include <gst/gst.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

using namespace laser3d;

namespace {

void usage(FILE *out) {
  std::fprintf(out,
               "usage: laser3d-calibrate-camera --board COLSxROWS --square MM -o FILE [options] [IMAGE ...]\n"
               "  --board COLSxROWS     inner corners of the checkerboard (9x6)\n"
               "  --square MM           square size, mm (25)\n"
               "  --fisheye             OpenCV's fisheye (equidistant) model instead of pinhole + 5 coefficients\n"
               "  --source DESC         take views from a gst-launch source instead of / besides image files\n"
               "  --frames N            frames from --source at most (default: until its end)\n"
               "  --every N             use every N-th frame of --source (1)\n"
               "  --reject-above PX     a view is bad only above this reprojection RMS (0.5)\n"
               "  --reject-factor K     ... and above K x the median view RMS (3)\n"
               "  --min-views N         never go below N views (4)\n"
               "  --max-rms PX          fail (exit 1) if the final RMS is larger (1.0)\n"
               "  -o, --output FILE     camera file to write (atomically)\n");
}

}  // namespace

int main(int argc, char **argv) {
  gst_init(&argc, &argv);
  BoardSpec board;
  CameraCalibrationOptions options;
  std::string output, source;
  std::vector<std::string> images;
  int frames = 0, every = 1;
  double max_rms = 1.0;
  tools::ArgParser args("laser3d-calibrate-camera", usage);
  args.flag("--fisheye", [&] { options.lens = LensModel::Fisheye; })
      .text("--board",
            [&](const std::string &value) {
              const auto corners = tools::parse_size(value);
              if (!corners || corners->first < 2 || corners->second < 2)
                throw tools::UsageError("--board wants COLSxROWS inner corners, got '" + value + "'");
              board.cols = corners->first;
              board.rows = corners->second;
            })
      .number("--square", &board.square_mm)
      .text("--source", &source)
      .integer("--frames", &frames)
      .integer("--every", [&](int n) { every = std::max(1, n); })
      .number("--reject-above", &options.reject_above_px)
      .number("--reject-factor", &options.reject_factor)
      .integer("--min-views", &options.min_views)
      .number("--max-rms", &max_rms)
      .text("-o|--output", &output)
      .positionals(&images);
  if (const auto status = args.parse(argc, argv)) return *status;
  if (output.empty() || (images.empty() && source.empty()) || !(board.square_mm > 0))
    return args.usage_error("need -o FILE, a positive --square and images or --source");
  try {
    std::vector<CalibrationView> views;
    cv::Size size;
    auto add_view = [&](const std::string &name, const cv::Mat &gray) {
      if (size.width == 0) size = gray.size();
      if (gray.size() != size)
        throw std::runtime_error(name + " is " + std::to_string(gray.cols) + "x" + std::to_string(gray.rows) +
                                 ", the first view " + std::to_string(size.width) + "x" + std::to_string(size.height));
      CalibrationView v;
      v.name = name;
      if (auto corners = find_checkerboard(gray, board)) v.corners = *corners;
      views.push_back(v);
    };
    for (const std::string &path : images) {
      std::string error;
      const cv::Mat gray = read_image_file(path, cv::IMREAD_GRAYSCALE, &error);
      if (gray.empty()) throw std::runtime_error(error);
      add_view(path, gray);
    }
    if (!source.empty()) {
      int index = 0;
      tools::for_each_gray_frame(source, frames, [&](const cv::Mat &gray, GstClockTime) {
        if (index % every == 0) add_view("frame " + std::to_string(index), gray);
        ++index;
        return true;
      });
    }
    const CameraCalibration c = calibrate_camera(views, board, size, options);
    std::fputs(format_calibration_report(c).c_str(), stdout);
    if (c.rms_px > max_rms) {
      std::fprintf(stderr, "laser3d-calibrate-camera: reprojection RMS %.3f px exceeds --max-rms %.3f px; not written\n",
                   c.rms_px, max_rms);
      return 1;
    }
    save_model_file(c.camera, output, "gst-laser3d camera from laser3d-calibrate-camera: " + std::to_string(c.used_views) + " of " +
                              std::to_string(views.size()) + " views, reprojection RMS " + std::to_string(c.rms_px) +
                              " px, board " + std::to_string(board.cols) + "x" + std::to_string(board.rows) + " x " +
                              std::to_string(board.square_mm) + " mm");
    std::printf("wrote %s\n", output.c_str());
  } catch (const std::exception &e) {
    std::fprintf(stderr, "laser3d-calibrate-camera: %s\n", e.what());
    return 1;
  }
  return 0;
}
