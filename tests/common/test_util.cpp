// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "test_util.h"

#include <laser3d/simulation/scene_parameters.h>

#include <cmath>

#include <algorithm>

#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <gst/app/gstappsink.h>

#include <cstdio>

#include <cstdlib>
#include <fstream>
#include <malloc.h>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

#if defined(__SANITIZE_ADDRESS__)
#define LASER3D_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define LASER3D_TEST_ASAN 1
#endif
#endif
#ifdef LASER3D_TEST_ASAN
/* the sanitizer runtime's (GCC does not ship clang's sanitizer/allocator_interface.h) */
extern "C" size_t __sanitizer_get_current_allocated_bytes(void);
#endif

namespace laser3d::test {

size_t heap_bytes_in_use() {
#ifdef LASER3D_TEST_ASAN
  return __sanitizer_get_current_allocated_bytes();
#else
  const struct mallinfo2 info = mallinfo2();
  return info.uordblks + info.hblkhd; /* small blocks in the arenas + mmapped large ones */
#endif
}

double scene_parameter_test_value(const SceneParameter &row) {
  const double step = std::max(0.01 * (row.maximum - row.minimum), 1e-3);
  double v = row.fallback + step <= row.maximum ? row.fallback + step : row.fallback - step;
  if (row.type != SceneParameterType::Real) v = std::round(v) == row.fallback ? v + 1 : std::round(v);
  return v;
}


TempDir::TempDir() {
  const char *base = g_get_tmp_dir();
  std::string pattern = std::string(base) + "/laser3d-test-XXXXXX";
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  if (!mkdtemp(buf.data())) ADD_FAILURE() << "mkdtemp failed";
  path_ = buf.data();
}

TempDir::~TempDir() {
  if (g_getenv("LASER3D_KEEP_TEMP")) return;
  GDir *dir = g_dir_open(path_.c_str(), 0, nullptr);
  if (dir) {
    while (const gchar *name = g_dir_read_name(dir)) ::unlink((path_ + "/" + name).c_str());
    g_dir_close(dir);
  }
  ::rmdir(path_.c_str());
}

RunResult::RunResult(RunResult &&other) noexcept { *this = std::move(other); }

RunResult &RunResult::operator=(RunResult &&other) noexcept {
  if (this != &other) {
    for (GstMessage *m : element_messages) gst_message_unref(m);
    for (GstMessage *m : warnings) gst_message_unref(m);
    eos = other.eos;
    error = other.error;
    timed_out = other.timed_out;
    error_text = std::move(other.error_text);
    element_messages = std::move(other.element_messages);
    warnings = std::move(other.warnings);
    other.element_messages.clear();
    other.warnings.clear();
  }
  return *this;
}

RunResult::~RunResult() {
  for (GstMessage *m : element_messages) gst_message_unref(m);
  for (GstMessage *m : warnings) gst_message_unref(m);
}

std::vector<const GstStructure *> RunResult::structures(const char *name) const {
  std::vector<const GstStructure *> out;
  for (GstMessage *m : element_messages) {
    const GstStructure *s = gst_message_get_structure(m);
    if (s && gst_structure_has_name(s, name)) out.push_back(s);
  }
  return out;
}

RunResult run_pipeline(const std::string &description, double timeout_s,
                       const std::function<void(GstElement *)> &on_pipeline) {
  RunResult result;
  GError *error = nullptr;
  GstElement *pipeline = gst_parse_launch(description.c_str(), &error);
  if (!pipeline || error) {
    result.error = true;
    result.error_text = std::string("parse error: ") + (error ? error->message : "unknown");
    if (error) g_error_free(error);
    if (pipeline) gst_object_unref(pipeline);
    return result;
  }
  if (on_pipeline) on_pipeline(pipeline);
  GstBus *bus = gst_element_get_bus(pipeline);
  if (gst_element_set_state(pipeline, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) {
    /* The error message on the bus says why. */
  }
  /* Under emulation (cross/qemu-run sets it) a pipeline runs several times slower. */
  if (const char *m = g_getenv("LASER3D_TEST_TIMEOUT_MULTIPLIER")) timeout_s *= std::max(1.0, g_ascii_strtod(m, nullptr));
  const gint64 deadline = g_get_monotonic_time() + gint64(timeout_s * 1e6);
  while (true) {
    const gint64 now = g_get_monotonic_time();
    if (now >= deadline) {
      result.timed_out = true;
      break;
    }
    GstMessage *msg = gst_bus_timed_pop(bus, GstClockTime(deadline - now) * 1000);
    if (!msg) continue;
    bool done = false;
    switch (GST_MESSAGE_TYPE(msg)) {
      case GST_MESSAGE_EOS:
        result.eos = true;
        done = true;
        break;
      case GST_MESSAGE_ERROR: {
        GError *err = nullptr;
        gchar *debug = nullptr;
        gst_message_parse_error(msg, &err, &debug);
        if (!result.error) {
          result.error_text = std::string(GST_OBJECT_NAME(GST_MESSAGE_SRC(msg))) + ": " +
                              (err ? err->message : "") + " (" + (debug ? debug : "") + ")";
        }
        result.error = true;
        g_clear_error(&err);
        g_free(debug);
        done = true;
        break;
      }
      case GST_MESSAGE_WARNING:
        result.warnings.push_back(gst_message_ref(msg));
        break;
      case GST_MESSAGE_ELEMENT:
        result.element_messages.push_back(gst_message_ref(msg));
        break;
      default:
        break;
    }
    gst_message_unref(msg);
    if (done) break;
  }
  gst_element_set_state(pipeline, GST_STATE_NULL);
  /* Messages posted while shutting down (e.g. final statistics) are collected too. */
  while (GstMessage *msg = gst_bus_pop(bus)) {
    if (GST_MESSAGE_TYPE(msg) == GST_MESSAGE_ELEMENT)
      result.element_messages.push_back(gst_message_ref(msg));
    gst_message_unref(msg);
  }
  gst_object_unref(bus);
  gst_object_unref(pipeline);
  return result;
}

void appsrc_push(GstElement *pipeline, const char *name, GstBuffer *buffer) {
  GstElement *src = gst_bin_get_by_name(GST_BIN(pipeline), name);
  ASSERT_TRUE(src) << "no element named " << name;
  GstFlowReturn ret = GST_FLOW_OK;
  g_signal_emit_by_name(src, "push-buffer", buffer, &ret);
  gst_buffer_unref(buffer);
  gst_object_unref(src);
}

void appsrc_eos(GstElement *pipeline, const char *name) {
  GstElement *src = gst_bin_get_by_name(GST_BIN(pipeline), name);
  ASSERT_TRUE(src) << "no element named " << name;
  GstFlowReturn ret = GST_FLOW_OK;
  g_signal_emit_by_name(src, "end-of-stream", &ret);
  gst_object_unref(src);
}

GstHarness *harness_new_element(const std::string &description) {
  GError *err = nullptr;
  GstElement *e = gst_parse_launch_full(description.c_str(), nullptr, GST_PARSE_FLAG_FATAL_ERRORS, &err);
  if (!e || GST_IS_BIN(e)) {
    ADD_FAILURE() << "'" << description << "' is not one element: " << (err ? err->message : "");
    g_clear_error(&err);
    if (e) gst_object_unref(e);
    return nullptr;
  }
  GstHarness *h = gst_harness_new_with_element(e, "sink", "src");
  gst_object_unref(e);
  return h;
}

GstElement *harness_element(GstHarness *h, const char *factory) {
  GstElement *e = gst_harness_find_element(h, factory);
  if (e) gst_object_unref(e); /* the harness keeps it alive */
  return e;
}

FactoryList::~FactoryList() {
  for (GstElementFactory *f : factories) gst_object_unref(f);
}

FactoryList project_factories() {
  FactoryList out;
  const std::string root = build_root();
  GList *plugins = gst_registry_get_plugin_list(gst_registry_get());
  for (GList *p = plugins; p; p = p->next) {
    GstPlugin *plugin = GST_PLUGIN(p->data);
    const gchar *file = gst_plugin_get_filename(plugin);
    const gchar *package = gst_plugin_get_package(plugin);
    if (!file || std::string(file).rfind(root, 0) != 0 || !package ||
        std::string(package) != "gst-laser3d")
      continue;
    GList *features = gst_registry_get_feature_list_by_plugin(gst_registry_get(),
                                                              gst_plugin_get_name(plugin));
    for (GList *f = features; f; f = f->next)
      if (GST_IS_ELEMENT_FACTORY(f->data))
        out.factories.push_back(GST_ELEMENT_FACTORY(gst_object_ref(f->data)));
    gst_plugin_feature_list_free(features);
  }
  gst_plugin_list_free(plugins);
  return out;
}

std::string source_root() {
  const char *s = g_getenv("LASER3D_SOURCE_ROOT");
  return s ? s : ".";
}

std::string build_root() {
  const char *s = g_getenv("LASER3D_BUILD_ROOT");
  return s ? s : ".";
}

std::string read_file(const std::string &path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool file_exists(const std::string &path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0;
}

CollectedSamples::~CollectedSamples() {
  for (GstBuffer *b : buffers) gst_buffer_unref(b);
}

namespace {
GstFlowReturn on_new_sample(GstAppSink *sink, gpointer data) {
  auto *c = static_cast<CollectedSamples *>(data);
  GstSample *sample = gst_app_sink_pull_sample(sink);
  if (!sample) return GST_FLOW_EOS;
  gchar *caps = gst_caps_to_string(gst_sample_get_caps(sample));
  {
    std::lock_guard<std::mutex> guard(c->lock);
    c->buffers.push_back(gst_buffer_ref(gst_sample_get_buffer(sample)));
    c->caps = caps ? caps : "";
  }
  g_free(caps);
  gst_sample_unref(sample);
  return GST_FLOW_OK;
}
}  // namespace

void collect_samples(GstElement *pipeline, const char *name, CollectedSamples *out) {
  GstElement *sink = gst_bin_get_by_name(GST_BIN(pipeline), name);
  ASSERT_NE(sink, nullptr) << "no appsink called " << name;
  g_signal_connect(sink, "new-sample", G_CALLBACK(on_new_sample), out);
  gst_object_unref(sink);
}

}  // namespace laser3d::test

namespace {

/* Criticals and warnings (g_return_if_fail, GObject property misuse, the leaks tracer's
 * "Leaks detected" at gst_deinit) fail the program: they are bugs, never noise. */
bool g_warned_outside_test = false;

void fail_on_warning(const gchar *domain, GLogLevelFlags level, const gchar *message, gpointer) {
  g_log_default_handler(domain, level, message, nullptr);
  if (level & (G_LOG_LEVEL_CRITICAL | G_LOG_LEVEL_WARNING | G_LOG_LEVEL_ERROR)) {
    if (::testing::UnitTest::GetInstance()->current_test_info())
      ADD_FAILURE() << (domain ? domain : "") << ": " << message;
    else
      g_warned_outside_test = true;
  }
}

}  // namespace

int main(int argc, char **argv) {
  g_log_set_default_handler(fail_on_warning, nullptr);
  for (const char *domain : {"GStreamer", "GLib", "GLib-GObject", "GStreamer-Check"})
    g_log_set_handler(domain, GLogLevelFlags(G_LOG_LEVEL_MASK | G_LOG_FLAG_FATAL),
                      fail_on_warning, nullptr);
  gst_init(&argc, &argv);
  ::testing::InitGoogleTest(&argc, argv);
  int result = RUN_ALL_TESTS();
  gst_deinit();
  if (g_warned_outside_test) {
    fprintf(stderr, "FAILED: GLib warnings or criticals outside a test (see above)\n");
    result = result ? result : 1;
  }
  return result;
}
