/* Helpers shared by the cone-sensor calibration tools (laser3d-mirror-align,
 * laser3d-characterize-cone, laser3d-calibrate-camera): run a GStreamer source through the
 * project's own detection chain and hand back what arrives at an appsink. The pipeline
 * plumbing (launch, error text) is also what line_tool_util builds on. */
#pragma once

#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>

#include <opencv2/core.hpp>

#include <Eigen/Core>

#include <functional>
#include <string>
#include <vector>

namespace laser3d::tools {

/* "ring.png" / "ring.jpg" / "ring.pgm" -> "filesrc location=ring.png ! decodebin ! videoconvert";
 * anything else is taken as a gst-launch source description and returned unchanged. */
std::string source_description(const std::string &argument);

/* Runs "<source> ! polarmap <polarmap_props> ! laserpeak <laserpeak_props> ! appsink" until EOS,
 * an error, max_frames profiles (0 = no limit) or on_profile returning false. Throws
 * std::runtime_error with the pipeline's first error message. */
void for_each_profile(const std::string &source, const std::string &polarmap_props,
                      const std::string &laserpeak_props, int max_frames,
                      const std::function<bool(const ProfileInfo &, const std::vector<ProfileSample> &,
                                               GstClockTime pts)> &on_profile);

/* Runs "<source> ! videoconvert ! video/x-raw,format=GRAY8 ! appsink" and hands every frame over as
 * an 8-bit gray cv::Mat (a copy). Same stopping rules and errors as above. */
void for_each_gray_frame(const std::string &source, int max_frames,
                         const std::function<bool(const cv::Mat &gray, GstClockTime pts)> &on_frame);

/* gst_parse_launch, throwing std::runtime_error "cannot build the pipeline '<description>': <why>"
 * followed by `hint` (e.g. which plugin may be missing). */
ObjectPtr<GstElement> launch_pipeline(const std::string &description, const std::string &hint = "");

/* "<element>: <message>" of a GST_MESSAGE_ERROR. */
std::string error_text(GstMessage *error_message);

/* Ideal (undistorted) pixels of the profile's finite samples (polar geometry with intrinsics,
 * i.e. polarmap with a camera file); throws std::runtime_error otherwise. */
std::vector<Eigen::Vector2d> ideal_pixels(const ProfileInfo &info, const std::vector<ProfileSample> &samples);

/* Installs a SIGINT handler that makes stop_requested() true (live tools end cleanly). */
void stop_on_sigint();
bool stop_requested();

}  // namespace laser3d::tools
