/* Helpers shared by the line-laser scanner tools (laser3d-calibrate-line-poly,
 * laser3d-calibrate-laser-plane): frames from image files or gst-launch sources (through
 * cone_tool_util's source handling), and the project's own laserpeak run on each frame, so
 * the calibration sees the stripe exactly as the scanner will. */
#pragma once

#include <laser3d/calibration/calibration.h>
#include <laser3d/calibration/line_calibration.h>
#include <laser3d/gst/media.h>

#include <gst/gst.h>

#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

namespace laser3d::tools {

struct Frame {
  std::string name; /* file name, or source + frame number */
  cv::Mat gray;     /* 8-bit */
  GstClockTime pts = GST_CLOCK_TIME_NONE;
};

/* Every frame of every input: image files (any pattern matching several files is expanded
 * with glob(3), sorted) or gst-launch source descriptions. Throws std::runtime_error. */
std::vector<Frame> read_frames(const std::vector<std::string> &inputs, int max_frames_per_source = 0);

/* A profile of one frame, as laserpeak delivered it. */
struct LineProfile {
  ProfileInfo info;
  std::vector<float> position, strength;
};

/* "appsrc ! laserpeak <props> ! appsink", one frame in, one profile out. */
class PeakRunner {
 public:
  explicit PeakRunner(const std::string &laserpeak_props); /* throws std::runtime_error */
  ~PeakRunner();
  PeakRunner(const PeakRunner &) = delete;
  PeakRunner &operator=(const PeakRunner &) = delete;
  /* Throws std::runtime_error with laserpeak's error. */
  LineProfile run(const cv::Mat &gray, GstClockTime pts = GST_CLOCK_TIME_NONE);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/* Profiles of the CSV text of `pointcloudsink format=csv` (one row per detected sample):
 * frames in order, `samples` samples each. Throws std::runtime_error. */
std::vector<LineProfile> read_profile_csv(const std::string &path, const ProfileInfo &info);

/* The value of --camera-side: "upstream" or "downstream"; throws UsageError otherwise. */
CameraSide camera_side_option(const std::string &value);

}  // namespace laser3d::tools
