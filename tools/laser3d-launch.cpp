/* laser3d-launch: runs a gst-launch-1.0 pipeline description and stops it without losing what
 * the sinks recorded.
 *
 *   laser3d-launch [--duration S] [--stop-timeout S] [--name NAME] [-v] [--] PIPELINE...
 *
 * pipelines/host-view.sh and pipelines/robot-pipe-profiler.sh run through it. gst-launch-1.0 -e
 * (GStreamer 1.22, tools/gst-launch.c) cannot guarantee a stop:
 *  - its SIGINT watch is a g_unix_signal_add() source whose handler returns G_SOURCE_REMOVE; GLib
 *    then restores SIG_DFL, so a second SIGINT while the EOS drains kills the process (exit 130)
 *    before the sinks finish their files. coreutils `timeout -s INT` sends its signal twice (to
 *    the child, then to its process group): on a busy machine the second lands after the first was
 *    handled. That was the loopback test's "host-view.sh failed (exit status 130)".
 *  - the watch is installed only after the PAUSED state change returned, and SIGTERM (kill,
 *    systemd, docker stop) is not handled at all: both kill at once.
 *  - it waits for the pipeline's EOS forever: a sink that never gets one (a receive branch whose
 *    dynamic pad never appeared because no packet came; rtpsession's send_rtcp_src, which in 1.22
 *    misses its EOS when the RTCP thread sends the BYE before the send_rtp_sink pad is flagged
 *    EOS) keeps it running.
 * laser3d-launch:
 *  - handles SIGINT, SIGTERM and SIGHUP from before the pipeline starts, for as long as it runs:
 *    the first (or the end of --duration) sends EOS into the sources and starts the deadline
 *    --stop-timeout; the deadline or a further signal forces the stop: the pipeline is set to
 *    NULL, and the sinks finish their files with what had reached them (pointcloudsink and
 *    heightmap write their files when they stop without EOS);
 *  - follows the EOS of every sink (bins forward their children's messages): the run is over when
 *    every sink has it, or when every sink that carried a stream has it and the others are RTCP
 *    sinks or never carried a stream (after a grace of 1 s for late streams);
 *  - prints "<name>: PLAYING" once the pipeline plays, and one line on how it stopped, on stderr
 *    (stdout stays free for the pipeline: pointcloudsink location=- writes CSV there).
 * Exit status: 0 stopped cleanly (EOS at every sink that carried data), 1 pipeline error,
 * 2 usage or unusable pipeline description, 3 stop forced (deadline or second signal),
 * 4 the pipeline did not even reach NULL within --stop-timeout more (files hold their last
 * snapshot).
 */
#include "tool_args.h"

#include <glib-unix.h>
#include <gst/gst.h>

#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <unistd.h>
#include <mutex>
#include <vector>

namespace {

void usage(FILE *out) {
  std::fprintf(out,
               "usage: laser3d-launch [options] [--] PIPELINE-DESCRIPTION...\n"
               "  --duration S       stop (EOS) after S seconds of PLAYING (0: run until EOS or a "
               "signal; 0)\n"
               "  --stop-timeout S   after a stop request, force the stop when EOS has not reached "
               "the sinks within S seconds (10)\n"
               "  --name NAME        name in the status lines (laser3d-launch)\n"
               "  --no-preroll       sinks do not wait for preroll (async=false on every sink,\n"
               "                     also those created later): live receivers whose streams\n"
               "                     may never come\n"
               "  -v, --verbose      print every sink's EOS\n"
               "SIGINT, SIGTERM, SIGHUP: EOS, then stop; a second signal forces the stop.\n"
               "Exit: 0 clean, 1 pipeline error, 2 usage, 3 forced stop, 4 could not stop.\n");
}

constexpr guint kGraceMs = 1000; /* for a stream whose first data is still on its way */

struct Options {
  double duration_s = 0;
  double stop_timeout_s = 10;
  std::string name = "laser3d-launch";
  bool verbose = false;
  bool no_preroll = false;
  std::vector<std::string> pipeline;
};

double seconds_since(gint64 t0_us) { return double(g_get_monotonic_time() - t0_us) / 1e6; }

/* One pipeline run: the main loop's thread owns it (prepare() runs in the thread that adds an
 * element, and only reads the options). */
class Run {
 public:
  explicit Run(const Options &o) : options_(o) {}
  ~Run() {
    if (pipeline_) gst_object_unref(pipeline_);
    if (loop_) g_main_loop_unref(loop_);
  }

  int exec();

 private:
  static gboolean on_signal(gpointer self);
  static gboolean on_bus(GstBus *, GstMessage *message, gpointer self);
  static gboolean on_duration(gpointer self);
  static gboolean on_deadline(gpointer self);
  static gboolean on_grace(gpointer self);
  static void on_element_added(GstBin *, GstBin *, GstElement *element, gpointer self);
  void prepare(GstElement *element) const;

  void handle(GstMessage *message);
  void request_stop(const std::string &why);
  void sink_reached_eos(GstElement *sink);
  /* After a sink's EOS: true when only sinks that carry no data still wait for theirs. */
  bool only_dataless_sinks_wait(std::string *waiting) const;
  std::string sinks_without_eos() const;
  void finish(int status, const std::string &line);
  void print_error(GstMessage *message) const;

  Options options_;
  GstElement *pipeline_ = nullptr;
  GMainLoop *loop_ = nullptr;
  bool live_ = false;
  bool playing_ = false;
  bool stopping_ = false;
  bool grace_armed_ = false;
  gint64 stop_started_us_ = 0;
  int status_ = 0;
  std::string final_line_;
  std::vector<std::thread> eos_senders_;
};

GQuark eos_quark() {
  static const GQuark q = g_quark_from_static_string("laser3d-launch-eos");
  return q;
}

bool is_sink(GstElement *e) {
  return !GST_IS_BIN(e) && GST_OBJECT_FLAG_IS_SET(e, GST_ELEMENT_FLAG_SINK);
}
bool is_source(GstElement *e) {
  return !GST_IS_BIN(e) && GST_OBJECT_FLAG_IS_SET(e, GST_ELEMENT_FLAG_SOURCE);
}

/* Visits every element of the pipeline, nested bins included. */
template <class F>
void for_each_element(GstElement *pipeline, F &&f) {
  GstIterator *it = gst_bin_iterate_recurse(GST_BIN(pipeline));
  GValue item = G_VALUE_INIT;
  bool done = false;
  while (!done) {
    switch (gst_iterator_next(it, &item)) {
      case GST_ITERATOR_OK:
        f(GST_ELEMENT(g_value_get_object(&item)));
        g_value_reset(&item);
        break;
      case GST_ITERATOR_RESYNC: gst_iterator_resync(it); break;
      default: done = true; break;
    }
  }
  g_value_unset(&item);
  gst_iterator_free(it);
}

/* What a sink's input is: "rtcp", "none" (no caps: no stream ever reached it) or "data". */
std::string sink_input(GstElement *sink) {
  std::string kind = "none";
  GstIterator *it = gst_element_iterate_sink_pads(sink);
  GValue item = G_VALUE_INIT;
  while (gst_iterator_next(it, &item) == GST_ITERATOR_OK) {
    GstCaps *caps = gst_pad_get_current_caps(GST_PAD(g_value_get_object(&item)));
    if (caps) {
      const bool rtcp = gst_caps_get_size(caps) > 0 &&
                        gst_structure_has_name(gst_caps_get_structure(caps, 0), "application/x-rtcp");
      if (!rtcp) kind = "data";
      else if (kind == "none") kind = "rtcp";
      gst_caps_unref(caps);
    }
    g_value_reset(&item);
  }
  g_value_unset(&item);
  gst_iterator_free(it);
  return kind;
}

/* "udpsink5 (rtpbin:send_rtcp_src_2)": the sink and what feeds it. */
std::string describe(GstElement *sink) {
  std::string text = GST_OBJECT_NAME(sink);
  GstPad *pad = gst_element_get_static_pad(sink, "sink");
  if (pad) {
    if (GstPad *peer = gst_pad_get_peer(pad)) {
      GstObject *owner = gst_object_get_parent(GST_OBJECT(peer));
      text += " (" + std::string(owner ? GST_OBJECT_NAME(owner) : "?") + ":" +
              GST_OBJECT_NAME(peer) + ")";
      if (owner) gst_object_unref(owner);
      gst_object_unref(peer);
    }
    gst_object_unref(pad);
  }
  return text;
}

struct SignalWatch {
  Run *run;
  const char *name;
};

gboolean Run::on_signal(gpointer data) {
  const auto *watch = static_cast<const SignalWatch *>(data);
  watch->run->request_stop(watch->name);
  return G_SOURCE_CONTINUE; /* keep handling: never fall back to SIG_DFL */
}

gboolean Run::on_duration(gpointer self) {
  auto *run = static_cast<Run *>(self);
  char why[64];
  std::snprintf(why, sizeof why, "after --duration %g s", run->options_.duration_s);
  run->request_stop(why);
  return G_SOURCE_REMOVE;
}

gboolean Run::on_deadline(gpointer self) {
  auto *run = static_cast<Run *>(self);
  char line[160];
  std::snprintf(line, sizeof line, "forced stop after %.1f s: EOS did not reach every sink: ",
                seconds_since(run->stop_started_us_));
  run->finish(3, line + run->sinks_without_eos());
  return G_SOURCE_REMOVE;
}

gboolean Run::on_grace(gpointer self) {
  auto *run = static_cast<Run *>(self);
  run->grace_armed_ = false;
  std::string waiting;
  if (!run->only_dataless_sinks_wait(&waiting)) return G_SOURCE_REMOVE; /* a stream arrived late */
  char line[160];
  if (run->stopping_)
    std::snprintf(line, sizeof line, "stopped cleanly in %.1f s (EOS at every sink with data; ",
                  seconds_since(run->stop_started_us_));
  else
    std::snprintf(line, sizeof line, "ended: EOS at every sink with data (");
  run->finish(0, line + waiting + ")");
  return G_SOURCE_REMOVE;
}

void Run::on_element_added(GstBin *, GstBin *, GstElement *element, gpointer self) {
  /* elements added later (rtpbin's sessions, autovideosink's sink) are prepared too */
  static_cast<Run *>(self)->prepare(element);
}

void Run::prepare(GstElement *element) const {
  /* bins forward their children's messages: every sink's EOS reaches the bus */
  if (GST_IS_BIN(element)) g_object_set(element, "message-forward", TRUE, nullptr);
  /* A live receiver's sink that never gets a stream (no packet came, so rtpbin never exposed
   * its pad) would never preroll: the pipeline would stay in PAUSED and hold every other sink
   * in its preroll wait. */
  if (options_.no_preroll && is_sink(element) &&
      g_object_class_find_property(G_OBJECT_GET_CLASS(element), "async"))
    g_object_set(element, "async", FALSE, nullptr);
}

gboolean Run::on_bus(GstBus *, GstMessage *message, gpointer self) {
  static_cast<Run *>(self)->handle(message);
  return G_SOURCE_CONTINUE;
}

void Run::print_error(GstMessage *message) const {
  GError *error = nullptr;
  gchar *debug = nullptr;
  gst_message_parse_error(message, &error, &debug);
  gchar *path = gst_object_get_path_string(GST_MESSAGE_SRC(message));
  std::fprintf(stderr, "ERROR: from element %s: %s\n", path, error->message);
  if (debug) std::fprintf(stderr, "Additional debug info:\n%s\n", debug);
  g_free(path);
  g_free(debug);
  g_error_free(error);
}

void Run::handle(GstMessage *message) {
  switch (GST_MESSAGE_TYPE(message)) {
    case GST_MESSAGE_ERROR:
      print_error(message);
      finish(1, "stopped by an error");
      break;
    case GST_MESSAGE_WARNING: {
      GError *error = nullptr;
      gchar *debug = nullptr;
      gst_message_parse_warning(message, &error, &debug);
      gchar *path = gst_object_get_path_string(GST_MESSAGE_SRC(message));
      std::fprintf(stderr, "WARNING: from element %s: %s\n", path, error->message);
      if (debug) std::fprintf(stderr, "Additional debug info:\n%s\n", debug);
      g_free(path);
      g_free(debug);
      g_error_free(error);
      break;
    }
    case GST_MESSAGE_EOS:
      if (GST_MESSAGE_SRC(message) == GST_OBJECT(pipeline_)) {
        char line[96];
        if (stopping_)
          std::snprintf(line, sizeof line, "stopped cleanly in %.1f s (EOS at every sink)",
                        seconds_since(stop_started_us_));
        else
          std::snprintf(line, sizeof line, "ended: EOS at every sink");
        finish(0, line);
      }
      break;
    case GST_MESSAGE_ELEMENT: {
      /* a bin's forwarded child message: a sink's EOS, maybe wrapped by every bin around it */
      const GstStructure *s = gst_message_get_structure(message);
      GstMessage *inner = message;
      while (s && gst_structure_has_name(s, "GstBinForwarded")) {
        const GValue *v = gst_structure_get_value(s, "message");
        if (!v || G_VALUE_TYPE(v) != GST_TYPE_MESSAGE) break;
        inner = GST_MESSAGE(g_value_get_boxed(v));
        s = gst_message_get_structure(inner);
      }
      if (inner != message && GST_MESSAGE_TYPE(inner) == GST_MESSAGE_EOS &&
          GST_IS_ELEMENT(GST_MESSAGE_SRC(inner)) && is_sink(GST_ELEMENT(GST_MESSAGE_SRC(inner))))
        sink_reached_eos(GST_ELEMENT(GST_MESSAGE_SRC(inner)));
      break;
    }
    case GST_MESSAGE_STATE_CHANGED: {
      if (GST_MESSAGE_SRC(message) != GST_OBJECT(pipeline_)) break;
      GstState old_state, new_state, pending;
      gst_message_parse_state_changed(message, &old_state, &new_state, &pending);
      if (new_state == GST_STATE_PLAYING && !playing_) {
        playing_ = true;
        std::fprintf(stderr, "%s: PLAYING\n", options_.name.c_str());
        if (options_.duration_s > 0 && !stopping_)
          g_timeout_add(guint(options_.duration_s * 1000 + 0.5), on_duration, this);
      }
      break;
    }
    case GST_MESSAGE_LATENCY: gst_bin_recalculate_latency(GST_BIN(pipeline_)); break;
    case GST_MESSAGE_CLOCK_LOST:
      gst_element_set_state(pipeline_, GST_STATE_PAUSED);
      gst_element_set_state(pipeline_, GST_STATE_PLAYING);
      break;
    case GST_MESSAGE_REQUEST_STATE: {
      GstState state;
      gst_message_parse_request_state(message, &state);
      gst_element_set_state(pipeline_, state);
      break;
    }
    case GST_MESSAGE_BUFFERING: {
      if (live_) break; /* live pipelines do not pause for buffering */
      gint percent = 0;
      gst_message_parse_buffering(message, &percent);
      gst_element_set_state(pipeline_, percent < 100 ? GST_STATE_PAUSED : GST_STATE_PLAYING);
      break;
    }
    default: break;
  }
}

void Run::request_stop(const std::string &why) {
  if (stopping_) {
    char line[160];
    std::snprintf(line, sizeof line, "forced stop after %.1f s by %s during the stop: ",
                  seconds_since(stop_started_us_), why.c_str());
    finish(3, line + sinks_without_eos());
    return;
  }
  stopping_ = true;
  stop_started_us_ = g_get_monotonic_time();
  std::fprintf(stderr, "%s: stopping (%s): EOS, at most %g s\n", options_.name.c_str(),
               why.c_str(), options_.stop_timeout_s);
  /* EOS into every source (what gst_element_send_event on the pipeline does), one thread per
   * source: basesrc's send_event waits for its streaming thread, which can be stuck downstream
   * (a sink waiting for preroll). The main loop stays free for the deadline, and the pipeline's
   * state lock stays free for the forced stop that unblocks it. */
  for_each_element(pipeline_, [this](GstElement *e) {
    if (!is_source(e)) return;
    GstElement *source = GST_ELEMENT(gst_object_ref(e));
    eos_senders_.emplace_back([source] {
      gst_element_send_event(source, gst_event_new_eos());
      gst_object_unref(source);
    });
  });
  g_timeout_add(guint(options_.stop_timeout_s * 1000 + 0.5), on_deadline, this);
}

void Run::sink_reached_eos(GstElement *sink) {
  if (g_object_get_qdata(G_OBJECT(sink), eos_quark())) return; /* seen through another bin */
  g_object_set_qdata(G_OBJECT(sink), eos_quark(), GINT_TO_POINTER(1));
  if (options_.verbose)
    std::fprintf(stderr, "%s: EOS at %s\n", options_.name.c_str(), describe(sink).c_str());
  std::string waiting;
  if (!grace_armed_ && only_dataless_sinks_wait(&waiting) && !waiting.empty()) {
    grace_armed_ = true;
    g_timeout_add(kGraceMs, on_grace, this);
  }
}

bool Run::only_dataless_sinks_wait(std::string *waiting) const {
  bool data_waits = false;
  waiting->clear();
  for_each_element(pipeline_, [&](GstElement *e) {
    if (!is_sink(e) || g_object_get_qdata(G_OBJECT(e), eos_quark())) return;
    const std::string input = sink_input(e);
    if (input == "data") {
      data_waits = true;
      return;
    }
    if (!waiting->empty()) *waiting += ", ";
    *waiting += describe(e) + (input == "rtcp" ? " is RTCP and missed its EOS"
                                               : " never received a stream");
  });
  return !data_waits;
}

std::string Run::sinks_without_eos() const {
  std::string list;
  for_each_element(pipeline_, [&](GstElement *e) {
    if (!is_sink(e) || g_object_get_qdata(G_OBJECT(e), eos_quark())) return;
    if (!list.empty()) list += ", ";
    list += "no EOS at " + describe(e);
  });
  return list.empty() ? "every sink had its EOS" : list;
}

void Run::finish(int status, const std::string &line) {
  if (!final_line_.empty()) return; /* the first reason stands */
  status_ = status;
  final_line_ = line;
  g_main_loop_quit(loop_);
}

int Run::exec() {
  /* Before anything can be recorded: from here on no signal kills the process. */
  static SignalWatch watches[3];
  const int signals[3] = {SIGINT, SIGTERM, SIGHUP};
  const char *names[3] = {"SIGINT", "SIGTERM", "SIGHUP"};
  for (int i = 0; i < 3; ++i) {
    watches[i] = {this, names[i]};
    g_unix_signal_add(signals[i], on_signal, &watches[i]);
  }

  std::vector<const gchar *> words;
  for (const std::string &w : options_.pipeline) words.push_back(w.c_str());
  words.push_back(nullptr);
  GError *error = nullptr;
  GstElement *parsed =
      gst_parse_launchv_full(words.data(), nullptr, GST_PARSE_FLAG_FATAL_ERRORS, &error);
  if (!parsed) {
    std::fprintf(stderr, "%s: the pipeline could not be constructed: %s\n", options_.name.c_str(),
                 error ? error->message : "unknown error");
    g_clear_error(&error);
    return 2;
  }
  if (GST_IS_PIPELINE(parsed)) {
    pipeline_ = parsed;
  } else {
    pipeline_ = gst_pipeline_new(nullptr);
    gst_bin_add(GST_BIN(pipeline_), parsed);
  }
  prepare(pipeline_);
  for_each_element(pipeline_, [this](GstElement *e) { prepare(e); });
  g_signal_connect(pipeline_, "deep-element-added", G_CALLBACK(on_element_added), this);

  loop_ = g_main_loop_new(nullptr, FALSE);
  GstBus *bus = gst_element_get_bus(pipeline_);
  const guint watch = gst_bus_add_watch(bus, on_bus, this);

  const GstStateChangeReturn ret = gst_element_set_state(pipeline_, GST_STATE_PLAYING);
  live_ = ret == GST_STATE_CHANGE_NO_PREROLL;
  if (ret == GST_STATE_CHANGE_FAILURE) {
    /* the reason is an error message on the bus */
    while (GstMessage *m = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR)) {
      print_error(m);
      gst_message_unref(m);
    }
    status_ = 1;
    final_line_ = "the pipeline did not start";
  } else {
    g_main_loop_run(loop_);
  }
  g_source_remove(watch);
  gst_object_unref(bus);

  /* Going to NULL stops every sink: those that never got EOS finish their files now. A streaming
   * thread stuck in a blocking call could hold this forever: a watchdog ends the process. */
  std::mutex mutex;
  std::condition_variable stopped_cv;
  bool stopped = false;
  std::thread watchdog([&] {
    std::unique_lock<std::mutex> lock(mutex);
    if (!stopped_cv.wait_for(lock, std::chrono::duration<double>(options_.stop_timeout_s),
                             [&] { return stopped; })) {
      std::fprintf(stderr, "%s: %s; the pipeline did not reach NULL within %g s more: exiting "
                   "(recordings hold their last snapshot)\n",
                   options_.name.c_str(), final_line_.c_str(), options_.stop_timeout_s);
      std::fflush(stderr);
      _exit(4);
    }
  });
  gst_element_set_state(pipeline_, GST_STATE_NULL);
  for (std::thread &t : eos_senders_) t.join();
  {
    std::lock_guard<std::mutex> lock(mutex);
    stopped = true;
  }
  stopped_cv.notify_one();
  watchdog.join();
  std::fprintf(stderr, "%s: %s\n", options_.name.c_str(), final_line_.c_str());
  return status_;
}

}  // namespace

int main(int argc, char **argv) {
  gst_init(nullptr, nullptr);
  Options options;
  /* options end at "--" or at the first word that is not one (the pipeline) */
  int split = argc;
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--") {
      split = i;
      break;
    }
  laser3d::tools::ArgParser args("laser3d-launch", usage);
  args.number("--duration", [&](double v) {
        if (!(v >= 0)) throw laser3d::tools::UsageError("--duration must be >= 0");
        options.duration_s = v;
      })
      .number("--stop-timeout", [&](double v) {
        if (!(v > 0)) throw laser3d::tools::UsageError("--stop-timeout must be > 0");
        options.stop_timeout_s = v;
      })
      .text("--name", &options.name)
      .flag("--no-preroll", [&] { options.no_preroll = true; })
      .flag("-v|--verbose", [&] { options.verbose = true; });
  std::vector<std::string> words;
  if (split == argc) args.positionals(&words);
  if (const auto status = args.parse(split, argv)) return *status;
  for (int i = split + 1; i < argc; ++i) words.push_back(argv[i]);
  if (words.empty()) return args.usage_error("no pipeline description");
  options.pipeline = words;
  Run run(options);
  const int status = run.exec();
  gst_deinit();
  return status;
}
