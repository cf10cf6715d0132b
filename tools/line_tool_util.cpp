#include "line_tool_util.h"

#include "cone_tool_util.h"
#include "tool_args.h"

#include <laser3d/gst/gst_util.h>

#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>

#include <glob.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>

namespace laser3d::tools {

namespace {

bool looks_like_pattern(const std::string &s) {
  return s.find_first_of("*?[") != std::string::npos && s.find('!') == std::string::npos;
}

std::string bus_error(GstBus *bus) {
  std::string failure;
  while (GstMessage *m = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR)) {
    if (failure.empty()) failure = error_text(m); /* the first error is the cause */
    gst_message_unref(m);
  }
  return failure;
}

}  // namespace

std::vector<Frame> read_frames(const std::vector<std::string> &inputs, int max_frames_per_source) {
  std::vector<std::string> expanded;
  for (const std::string &in : inputs) {
    if (!looks_like_pattern(in)) {
      expanded.push_back(in);
      continue;
    }
    glob_t g{};
    if (glob(in.c_str(), 0, nullptr, &g) != 0 || g.gl_pathc == 0) {
      globfree(&g);
      throw std::runtime_error("no file matches '" + in + "'");
    }
    for (size_t i = 0; i < g.gl_pathc; ++i) expanded.push_back(g.gl_pathv[i]); /* glob sorts */
    globfree(&g);
  }
  std::vector<Frame> frames;
  for (const std::string &in : expanded) {
    int n = 0;
    for_each_gray_frame(in, max_frames_per_source, [&](const cv::Mat &gray, GstClockTime pts) {
      Frame f;
      f.name = in.find('!') == std::string::npos ? in : in + " #" + std::to_string(n);
      f.gray = gray;
      f.pts = pts;
      frames.push_back(std::move(f));
      ++n;
      return true;
    });
    if (n == 0) throw std::runtime_error("no frame from '" + in + "'");
  }
  return frames;
}

struct PeakRunner::Impl {
  ObjectPtr<GstElement> pipeline, src, sink;
  ObjectPtr<GstBus> bus;
  int width = 0, height = 0;
};

PeakRunner::PeakRunner(const std::string &laserpeak_props) : impl_(std::make_unique<Impl>()) {
  const std::string description = "appsrc name=src format=time ! laserpeak " + laserpeak_props +
                                  " ! appsink name=sink sync=false";
  impl_->pipeline = launch_pipeline(description, " (is the laserpeak plugin on GST_PLUGIN_PATH?)");
  impl_->src.reset(gst_bin_get_by_name(GST_BIN(impl_->pipeline.get()), "src"));
  impl_->sink.reset(gst_bin_get_by_name(GST_BIN(impl_->pipeline.get()), "sink"));
  impl_->bus.reset(gst_element_get_bus(impl_->pipeline.get()));
  if (gst_element_set_state(impl_->pipeline.get(), GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) {
    const std::string failure = bus_error(impl_->bus.get());
    throw std::runtime_error("laserpeak does not start: " + failure);
  }
}

PeakRunner::~PeakRunner() {
  if (impl_ && impl_->pipeline) gst_element_set_state(impl_->pipeline.get(), GST_STATE_NULL);
}

LineProfile PeakRunner::run(const cv::Mat &gray, GstClockTime pts) {
  if (gray.type() != CV_8UC1) throw std::runtime_error("PeakRunner: 8-bit gray frames only");
  if (gray.cols != impl_->width || gray.rows != impl_->height) {
    CapsPtr caps(gst_caps_new_simple("video/x-raw", "format", G_TYPE_STRING, "GRAY8", "width",
                                     G_TYPE_INT, gray.cols, "height", G_TYPE_INT, gray.rows,
                                     "framerate", GST_TYPE_FRACTION, 0, 1, nullptr));
    gst_app_src_set_caps(GST_APP_SRC(impl_->src.get()), caps.get());
    impl_->width = gray.cols;
    impl_->height = gray.rows;
  }
  const size_t row = size_t(gray.cols);
  const size_t stride = (row + 3) & ~size_t(3); /* GStreamer's default GRAY8 stride */
  GstBuffer *buffer = gst_buffer_new_allocate(nullptr, stride * size_t(gray.rows), nullptr);
  GstMapInfo map;
  gst_buffer_map(buffer, &map, GST_MAP_WRITE);
  for (int r = 0; r < gray.rows; ++r) {
    std::memcpy(map.data + size_t(r) * stride, gray.ptr(r), row);
    std::memset(map.data + size_t(r) * stride + row, 0, stride - row);
  }
  gst_buffer_unmap(buffer, &map);
  GST_BUFFER_PTS(buffer) = pts;
  if (gst_app_src_push_buffer(GST_APP_SRC(impl_->src.get()), buffer) != GST_FLOW_OK)
    throw std::runtime_error("laserpeak: " + bus_error(impl_->bus.get()));
  GstSample *sample = gst_app_sink_try_pull_sample(GST_APP_SINK(impl_->sink.get()), 10 * GST_SECOND);
  if (!sample) {
    const std::string failure = bus_error(impl_->bus.get());
    throw std::runtime_error("laserpeak gave no profile" + (failure.empty() ? std::string() : ": " + failure));
  }
  LineProfile out;
  std::string why;
  const auto info = ProfileInfo::from_caps(gst_sample_get_caps(sample), &why);
  if (!info || info->geometry == ProfileGeometry::Polar) {
    gst_sample_unref(sample);
    throw std::runtime_error("unexpected profile caps from laserpeak: " + (info ? "polar" : why));
  }
  out.info = *info;
  {
    ProfileView view(gst_sample_get_buffer(sample), GST_MAP_READ);
    for (const ProfileSample &s : view) {
      out.position.push_back(s.position);
      out.strength.push_back(std::isfinite(s.position) ? s.strength : 0.0f);
    }
  }
  gst_sample_unref(sample);
  return out;
}

std::vector<LineProfile> read_profile_csv(const std::string &path, const ProfileInfo &info) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::string line;
  if (!std::getline(in, line) || line.rfind("frame,", 0) != 0)
    throw std::runtime_error(path + ": not a profile CSV of pointcloudsink format=csv");
  std::vector<LineProfile> out;
  long current = -1;
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    unsigned long frame = 0, index = 0, flags = 0;
    double t = 0, position = 0, strength = 0, width = 0;
    if (std::sscanf(line.c_str(), "%lu,%lf,%lu,%lf,%lf,%lf,%lu", &frame, &t, &index, &position,
                    &strength, &width, &flags) != 7)
      throw std::runtime_error(path + ":" + std::to_string(line_number) + ": malformed row");
    if (long(frame) != current) {
      while (current < long(frame)) {
        LineProfile p;
        p.info = info;
        p.position.assign(size_t(info.samples), std::numeric_limits<float>::quiet_NaN());
        p.strength.assign(size_t(info.samples), 0.0f);
        out.push_back(std::move(p));
        ++current;
      }
    }
    if (index >= size_t(info.samples))
      throw std::runtime_error(path + ":" + std::to_string(line_number) + ": sample index " +
                               std::to_string(index) + " beyond " + std::to_string(info.samples));
    out.back().position[index] = float(position);
    out.back().strength[index] = float(strength);
  }
  if (out.empty()) throw std::runtime_error(path + ": no profile");
  return out;
}

CameraSide camera_side_option(const std::string &value) {
  if (value == "upstream") return CameraSide::Upstream;
  if (value == "downstream") return CameraSide::Downstream;
  throw UsageError("--camera-side is upstream or downstream");
}

}  // namespace laser3d::tools
