/* Shared helpers for the gtest + GstHarness tests. main() (test_util.cpp) initialises
 * GStreamer with gst_check_init (criticals fail the test) and calls gst_deinit() at the end, so
 * GST_TRACERS=leaks reports object leaks of the whole program. */
#pragma once

#include <gst/gst.h>
#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

namespace laser3d {
struct SceneParameter;
}

namespace laser3d::test {

/* An in-range value of a scene parameter row (simulation/scene_parameters.h) other than its
 * default: 1 % of the range away from it (integers rounded); a default pipe stays valid with
 * every row at once. */
double scene_parameter_test_value(const SceneParameter &row);

/* A fresh directory under $TMPDIR, removed with its files when the object dies. */
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir &) = delete;
  TempDir &operator=(const TempDir &) = delete;
  const std::string &path() const { return path_; }
  std::string file(const std::string &name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

/* The result of running a pipeline to EOS or error. Messages are kept (owned). */
struct RunResult {
  bool eos = false;
  bool error = false;
  bool timed_out = false;
  std::string error_text;   /* first error: "<element>: <message> (<debug>)" */
  std::vector<GstMessage *> element_messages; /* GST_MESSAGE_ELEMENT, in bus order */
  std::vector<GstMessage *> warnings;
  RunResult() = default;
  RunResult(RunResult &&other) noexcept;
  RunResult &operator=(RunResult &&other) noexcept;
  RunResult(const RunResult &) = delete;
  ~RunResult();
  /* Element messages whose structure has this name. Borrowed. */
  std::vector<const GstStructure *> structures(const char *name) const;
};

/* gst_parse_launch + PLAYING until EOS, error or timeout; `on_pipeline` runs before PLAYING.
 * The timeout is multiplied by $LASER3D_TEST_TIMEOUT_MULTIPLIER when set (qemu-user runs). */
RunResult run_pipeline(const std::string &description, double timeout_s = 60,
                       const std::function<void(GstElement *)> &on_pipeline = nullptr);

/* Pushes a buffer (ownership taken) into the appsrc called `name` inside `pipeline`;
 * eos() ends its stream. */
void appsrc_push(GstElement *pipeline, const char *name, GstBuffer *buffer);
void appsrc_eos(GstElement *pipeline, const char *name);

/* The element inside a harness created with gst_harness_new_parse (borrowed). */
GstElement *harness_element(struct _GstHarness *h, const char *factory);

/* Source and build roots (from the test environment set by meson). */
std::string source_root();
std::string build_root();

/* Reads a whole file; empty string when missing. */
std::string read_file(const std::string &path);
bool file_exists(const std::string &path);

}  // namespace laser3d::test
