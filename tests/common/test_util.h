// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* Shared helpers for the gtest + GstHarness tests. main() (test_util.cpp) initialises
 * GStreamer with gst_check_init (criticals fail the test) and calls gst_deinit() at the end, so
 * GST_TRACERS=leaks reports object leaks of the whole program. */
#pragma once

#include <gst/check/gstharness.h>
#include <gst/gst.h>
#include <gtest/gtest.h>

#include <functional>
#include <mutex>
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

/* Bytes the program's allocator holds for live blocks now (glibc's mallinfo2, or the
 * sanitizer's allocator under AddressSanitizer, where mallinfo2 knows nothing): for tests that
 * bound an element's memory growth. */
size_t heap_bytes_in_use();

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

/* Owns a GstHarness* like a unique_ptr (gst_harness_teardown when it dies, so a failing ASSERT
 * never leaks the harness, its element or its buffers), and converts to GstHarness* so the
 * gst_harness_* calls read as before. reset() tears down now (where a test needs the element
 * stopped, e.g. before it reads the file a sink finished). Move-only. */
class HarnessPtr {
 public:
  HarnessPtr() = default;
  HarnessPtr(GstHarness *h) : h_(h) {}  // NOLINT: implicit, from gst_harness_new*()
  HarnessPtr(HarnessPtr &&other) noexcept : h_(other.release()) {}
  HarnessPtr &operator=(HarnessPtr &&other) noexcept {
    reset(other.release());
    return *this;
  }
  HarnessPtr(const HarnessPtr &) = delete;
  HarnessPtr &operator=(const HarnessPtr &) = delete;
  ~HarnessPtr() { reset(); }
  void reset(GstHarness *h = nullptr) {
    if (h_) gst_harness_teardown(h_);
    h_ = h;
  }
  GstHarness *release() {
    GstHarness *h = h_;
    h_ = nullptr;
    return h;
  }
  GstHarness *get() const { return h_; }
  GstHarness *operator->() const { return h_; }
  operator GstHarness *() const { return h_; }  // NOLINT: pass to gst_harness_*()
  explicit operator bool() const { return h_ != nullptr; }

 private:
  GstHarness *h_ = nullptr;
};

/* A harness on one element parsed from "factory prop=value ..." with its own pads facing the
 * harness (gst_harness_new_parse puts it in a bin behind ghost pads, whose own accept-caps
 * check refuses caps before the element's pad sees the event). */
GstHarness *harness_new_element(const std::string &description);

/* Every buffer an appsink (emit-signals=true) delivers, with the caps of the latest. */
struct CollectedSamples {
  std::mutex lock;
  std::vector<GstBuffer *> buffers; /* owned */
  std::string caps;
  CollectedSamples() = default;
  CollectedSamples(const CollectedSamples &) = delete;
  CollectedSamples &operator=(const CollectedSamples &) = delete;
  ~CollectedSamples();
};
/* Connects the appsink called `name` inside `pipeline` to `out` (which must outlive it). */
void collect_samples(GstElement *pipeline, const char *name, CollectedSamples *out);

/* The element inside a harness created with gst_harness_new_parse (borrowed). */
GstElement *harness_element(GstHarness *h, const char *factory);

/* Every element factory of this build's plugins (loaded from under the build root, package
 * gst-laser3d), owned references released with the vector. */
struct FactoryList {
  std::vector<GstElementFactory *> factories;
  FactoryList() = default;
  FactoryList(FactoryList &&other) noexcept : factories(std::move(other.factories)) {}
  FactoryList(const FactoryList &) = delete;
  ~FactoryList();
  auto begin() const { return factories.begin(); }
  auto end() const { return factories.end(); }
  bool empty() const { return factories.empty(); }
  size_t size() const { return factories.size(); }
};
FactoryList project_factories();

/* Source and build roots (from the test environment set by meson). */
std::string source_root();
std::string build_root();

/* Reads a whole file; empty string when missing. */
std::string read_file(const std::string &path);
bool file_exists(const std::string &path);

}  // namespace laser3d::test
