#include "cone_tool_util.h"

#include <laser3d/geometry/cone_model.h>
#include <laser3d/gst/gst_util.h>

#include <gst/app/gstappsink.h>
#include <gst/video/video.h>

#include <atomic>
#include <cmath>
#include <csignal>
#include <stdexcept>

namespace laser3d::tools {

namespace {

std::atomic<bool> g_stop{false};

void on_sigint(int) { g_stop = true; }

bool has_suffix(const std::string &s, const char *suffix) {
  const std::string x(suffix);
  return s.size() >= x.size() && s.compare(s.size() - x.size(), x.size(), x) == 0;
}

std::string quoted(const std::string &path) {
  std::string out = "\"";
  for (char c : path) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

/* Pulls samples from the appsink named "sink" until EOS/error/stop; throws on error. */
void run(const std::string &description, int max_frames, const std::function<bool(GstSample *)> &on_sample) {
  ObjectPtr<GstElement> pipeline = launch_pipeline(description);
  ObjectPtr<GstElement> sink(gst_bin_get_by_name(GST_BIN(pipeline.get()), "sink"));
  ObjectPtr<GstBus> bus(gst_element_get_bus(pipeline.get()));
  gst_element_set_state(pipeline.get(), GST_STATE_PLAYING);
  std::string failure;
  int frames = 0;
  bool more = true;
  while (more && !g_stop) {
    /* errors first, so a broken file stops at once */
    while (GstMessage *m = gst_bus_pop_filtered(bus.get(), GstMessageType(GST_MESSAGE_ERROR | GST_MESSAGE_EOS))) {
      if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR) {
        failure = error_text(m);
        more = false;
      }
      gst_message_unref(m);
    }
    if (!more) break;
    GstSample *sample = gst_app_sink_try_pull_sample(GST_APP_SINK(sink.get()), GST_SECOND / 10);
    if (!sample) {
      if (gst_app_sink_is_eos(GST_APP_SINK(sink.get()))) break;
      continue;
    }
    more = on_sample(sample);
    gst_sample_unref(sample);
    if (max_frames > 0 && ++frames >= max_frames) more = false;
  }
  gst_element_set_state(pipeline.get(), GST_STATE_NULL);
  if (!failure.empty()) throw std::runtime_error(failure);
}

}  // namespace

ObjectPtr<GstElement> launch_pipeline(const std::string &description, const std::string &hint) {
  GError *error = nullptr;
  ObjectPtr<GstElement> pipeline(gst_parse_launch(description.c_str(), &error));
  if (error) {
    const std::string text = error->message;
    g_error_free(error);
    throw std::runtime_error("cannot build the pipeline '" + description + "': " + text + hint);
  }
  return pipeline;
}

std::string error_text(GstMessage *error_message) {
  GError *err = nullptr;
  gchar *debug = nullptr;
  gst_message_parse_error(error_message, &err, &debug);
  std::string text = std::string(GST_OBJECT_NAME(GST_MESSAGE_SRC(error_message))) + ": " + (err ? err->message : "error");
  g_clear_error(&err);
  g_free(debug);
  return text;
}

std::string source_description(const std::string &argument) {
  for (const char *ext : {".png", ".PNG", ".jpg", ".JPG", ".jpeg", ".pgm", ".bmp"})
    if (has_suffix(argument, ext)) return "filesrc location=" + quoted(argument) + " ! decodebin ! videoconvert";
  return argument;
}

void for_each_profile(const std::string &source, const std::string &polarmap_props,
                      const std::string &laserpeak_props, int max_frames,
                      const std::function<bool(const ProfileInfo &, const std::vector<ProfileSample> &,
                                               GstClockTime)> &on_profile) {
  const std::string description = source_description(source) + " ! polarmap " + polarmap_props + " ! laserpeak " +
                                  laserpeak_props + " ! appsink name=sink sync=false max-buffers=4";
  run(description, max_frames, [&](GstSample *sample) {
    std::string why;
    const auto info = ProfileInfo::from_caps(gst_sample_get_caps(sample), &why);
    if (!info) throw std::runtime_error("unexpected profile caps: " + why);
    GstBuffer *buffer = gst_sample_get_buffer(sample);
    ProfileView view(buffer, GST_MAP_READ);
    if (!view.valid() || int(view.size()) != info->samples)
      throw std::runtime_error("profile buffer disagrees with its caps");
    const std::vector<ProfileSample> samples(view.begin(), view.end());
    return on_profile(*info, samples, GST_BUFFER_PTS(buffer));
  });
}

void for_each_gray_frame(const std::string &source, int max_frames,
                         const std::function<bool(const cv::Mat &, GstClockTime)> &on_frame) {
  const std::string description = source_description(source) +
                                  " ! videoconvert ! video/x-raw,format=GRAY8 ! appsink name=sink sync=false "
                                  "max-buffers=4";
  run(description, max_frames, [&](GstSample *sample) {
    GstVideoInfo vinfo;
    if (!gst_video_info_from_caps(&vinfo, gst_sample_get_caps(sample)))
      throw std::runtime_error("unexpected video caps");
    GstBuffer *buffer = gst_sample_get_buffer(sample);
    GstVideoFrame frame;
    if (!gst_video_frame_map(&frame, &vinfo, buffer, GST_MAP_READ))
      throw std::runtime_error("cannot map a video frame (size disagrees with the caps?)");
    const cv::Mat gray = cv::Mat(GST_VIDEO_FRAME_HEIGHT(&frame), GST_VIDEO_FRAME_WIDTH(&frame), CV_8UC1,
                                 GST_VIDEO_FRAME_PLANE_DATA(&frame, 0), size_t(GST_VIDEO_FRAME_PLANE_STRIDE(&frame, 0)))
                             .clone();
    gst_video_frame_unmap(&frame);
    return on_frame(gray, GST_BUFFER_PTS(buffer));
  });
}

std::vector<Eigen::Vector2d> ideal_pixels(const ProfileInfo &info, const std::vector<ProfileSample> &samples) {
  if (info.geometry != ProfileGeometry::Polar || !info.polar)
    throw std::runtime_error("expected polar profiles (polarmap ! laserpeak)");
  if (!info.undistorted || !info.intrinsics)
    throw std::runtime_error("the profiles are not undistorted: give polarmap a camera-file");
  if (info.rectify_phi_deg != 0 || info.rectify_omega_deg != 0)
    throw std::runtime_error("calibrate without polarmap rectification (rectify-phi/omega = 0)");
  const PolarRays rays = PolarRays::build(*info.polar, info.samples, *info.intrinsics, 0, 0);
  std::vector<Eigen::Vector2d> pixels;
  for (int j = 0; j < info.samples; ++j)
    if (std::isfinite(samples[size_t(j)].position)) pixels.push_back(rays.ideal_pixel(j, samples[size_t(j)].position));
  return pixels;
}

void stop_on_sigint() { std::signal(SIGINT, on_sigint); }
bool stop_requested() { return g_stop; }

}  // namespace laser3d::tools
