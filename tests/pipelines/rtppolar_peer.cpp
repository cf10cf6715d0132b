/* rtppolar-peer: one side of the robot-to-host loopback test (test_robot_host_loopback.sh).
 * It runs a gst-launch-style pipeline description and plays the part gst-launch-1.0 cannot:
 *
 *   rtppolar-peer send LOG FRAMES FPS "appsrc name=src ! rtppolarpay ! rtpbin ..."
 *     a live profile source: frame i is "captured" at base_time + i / FPS on the pipeline
 *     clock (PTS = running time then, like v4l2src), its records are a known function of i, and
 *     LOG gets "i pts_ns capture_ntp_ns" where capture_ntp_ns is the wall clock (NTP epoch) at
 *     the capture instant. The sender's RTCP interval is shortened to 200 ms (rtpbin "rtpbin").
 *
 *   rtppolar-peer receive LOG FRAMES TIMEOUT_S "... rtppolardepay ! appsink name=sink"
 *     LOG gets "sender_pts_ns ntp_ns pts_ns ok" per frame: the sender PTS meta, the
 *     timestamp/x-ntp meta (the capture time mapped through RTCP; '-' when absent), the
 *     receiver PTS and whether the records equal the known function of the frame index.
 *
 * Exit status 0 when every frame was sent / received, 1 otherwise. */
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>

#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>
#include <gst/gst.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

using namespace laser3d;

namespace {

constexpr int kSamples = 720;
constexpr guint64 kNtpUnixOffsetS = 2208988800ull; /* 1900 -> 1970 */
constexpr GstClockTime kNtpUnixOffset = kNtpUnixOffsetS * GST_SECOND;

ProfileSample expected_sample(guint64 frame, int i) {
  ProfileSample s;
  s.position = (i % 97 == 0) ? NAN : float(100.0 + 20.0 * std::sin(0.01 * i + 0.1 * double(frame)));
  s.strength = float((frame * 7 + i) % 250);
  s.width = 2.5f;
  s.flags = uint32_t(frame);
  return s;
}

GstCaps *profile_caps(int fps) {
  ProfileInfo info;
  info.samples = kSamples;
  info.geometry = ProfileGeometry::Polar;
  info.image_width = kSamples;
  info.image_height = 256;
  info.fps_n = fps;
  info.polar = PolarGrid{320, 240, 20, 0.75, 0, 0.5};
  return info.to_caps();
}

GstElement *launch(const char *description) {
  GError *error = nullptr;
  GstElement *pipeline = gst_parse_launch(description, &error);
  if (!pipeline || error) {
    std::fprintf(stderr, "rtppolar-peer: %s\n", error ? error->message : "parse error");
    g_clear_error(&error);
    std::exit(2);
  }
  return pipeline;
}

/* Stops with a message on errors, warnings are printed. */
bool bus_ok(GstElement *pipeline) {
  GstBus *bus = gst_element_get_bus(pipeline);
  bool ok = true;
  while (GstMessage *m = gst_bus_pop_filtered(
             bus, GstMessageType(GST_MESSAGE_ERROR | GST_MESSAGE_WARNING))) {
    GError *err = nullptr;
    gchar *debug = nullptr;
    if (GST_MESSAGE_TYPE(m) == GST_MESSAGE_ERROR) {
      gst_message_parse_error(m, &err, &debug);
      ok = false;
    } else {
      gst_message_parse_warning(m, &err, &debug);
    }
    std::fprintf(stderr, "rtppolar-peer: %s: %s (%s)\n", GST_OBJECT_NAME(GST_MESSAGE_SRC(m)),
                 err->message, debug ? debug : "");
    g_clear_error(&err);
    g_free(debug);
    gst_message_unref(m);
  }
  gst_object_unref(bus);
  return ok;
}

int send(FILE *log, int frames, int fps, const char *description) {
  GstElement *pipeline = launch(description);
  GstElement *src = gst_bin_get_by_name(GST_BIN(pipeline), "src");
  if (!src) {
    std::fprintf(stderr, "rtppolar-peer: the pipeline needs an appsrc name=src\n");
    return 2;
  }
  CapsPtr caps(profile_caps(fps));
  g_object_set(src, "caps", caps.get(), "format", GST_FORMAT_TIME, "is-live", TRUE, nullptr);
  if (GstElement *rtpbin = gst_bin_get_by_name(GST_BIN(pipeline), "rtpbin")) {
    /* First sender report after ~100 ms instead of ~2.5 s, then every ~200 ms. */
    GObject *session = nullptr;
    g_signal_emit_by_name(rtpbin, "get-internal-session", 0u, &session);
    if (session) {
      g_object_set(session, "rtcp-min-interval", guint64(200 * GST_MSECOND), nullptr);
      g_object_unref(session);
    }
    gst_object_unref(rtpbin);
  }
  const gint64 t0 = g_get_monotonic_time();
  gst_element_set_state(pipeline, GST_STATE_PLAYING);
  /* A live pipeline completes PLAYING only when its sinks preroll on the first buffer, like a
   * camera pipeline: wait for the source (which has the base time then), not the pipeline. */
  while (GST_STATE(src) != GST_STATE_PLAYING && g_get_monotonic_time() - t0 < 5000000)
    g_usleep(2000);
  GstClock *clock = gst_pipeline_get_clock(GST_PIPELINE(pipeline));
  const GstClockTime base = gst_element_get_base_time(src);
  const GstClockTime start = gst_clock_get_time(clock) + 200 * GST_MSECOND;
  const GstClockTime period = GST_SECOND / GstClockTime(fps);
  bool ok = true;
  for (int f = 0; f < frames && ok; ++f) {
    /* a camera: frame f exists at start + f * period */
    GstClockID id = gst_clock_new_single_shot_id(clock, start + f * period);
    gst_clock_id_wait(id, nullptr);
    gst_clock_id_unref(id);
    const GstClockTime now = gst_clock_get_time(clock);
    const gint64 wall_us = g_get_real_time();
    const GstClockTime pts = now - base;
    GstBuffer *b = gst_buffer_new_allocate(nullptr, kSamples * sizeof(ProfileSample), nullptr);
    {
      ProfileView view(b, GST_MAP_WRITE);
      for (int i = 0; i < kSamples; ++i) view[i] = expected_sample(guint64(f), i);
    }
    GST_BUFFER_PTS(b) = pts;
    GST_BUFFER_DURATION(b) = period;
    std::fprintf(log, "%d %" G_GUINT64_FORMAT " %" G_GUINT64_FORMAT "\n", f, pts,
                 guint64(wall_us) * 1000 + kNtpUnixOffset);
    ok = gst_app_src_push_buffer(GST_APP_SRC(src), b) == GST_FLOW_OK && bus_ok(pipeline);
  }
  /* let the last packets and a sender report go out */
  g_usleep(500 * 1000);
  gst_app_src_end_of_stream(GST_APP_SRC(src));
  GstBus *bus = gst_element_get_bus(pipeline);
  GstMessage *m = gst_bus_timed_pop_filtered(bus, 5 * GST_SECOND,
                                             GstMessageType(GST_MESSAGE_EOS | GST_MESSAGE_ERROR));
  if (m) gst_message_unref(m);
  gst_object_unref(bus);
  ok = bus_ok(pipeline) && ok;
  gst_element_set_state(pipeline, GST_STATE_NULL);
  gst_object_unref(clock);
  gst_object_unref(src);
  gst_object_unref(pipeline);
  return ok ? 0 : 1;
}

int receive(FILE *log, int frames, double timeout_s, const char *description) {
  GstElement *pipeline = launch(description);
  GstElement *sink = gst_bin_get_by_name(GST_BIN(pipeline), "sink");
  if (!sink) {
    std::fprintf(stderr, "rtppolar-peer: the pipeline needs an appsink name=sink\n");
    return 2;
  }
  gst_element_set_state(pipeline, GST_STATE_PLAYING);
  /* the sockets are bound once the state change returned (udpsrc opens in NULL -> READY): the
   * test starts the sender on this line, not after a guessed delay */
  std::fprintf(stderr, "rtppolar-peer: listening\n");
  CapsPtr sender_ref(gst_caps_from_string("timestamp/x-laser3d-sender-pts"));
  CapsPtr ntp_ref(gst_caps_from_string("timestamp/x-ntp"));
  const gint64 deadline = g_get_monotonic_time() + gint64(timeout_s * 1e6);
  int received = 0;
  bool ok = true;
  while (received < frames && ok && g_get_monotonic_time() < deadline) {
    GstSample *sample = gst_app_sink_try_pull_sample(GST_APP_SINK(sink), 100 * GST_MSECOND);
    ok = bus_ok(pipeline);
    if (!sample) continue;
    GstBuffer *b = gst_sample_get_buffer(sample);
    GstReferenceTimestampMeta *sender = gst_buffer_get_reference_timestamp_meta(b, sender_ref.get());
    GstReferenceTimestampMeta *ntp = gst_buffer_get_reference_timestamp_meta(b, ntp_ref.get());
    /* which frame: the sender's records carry the frame index in their flags */
    bool records_ok = false;
    {
      ProfileView view(b, GST_MAP_READ);
      if (view.valid() && view.size() == size_t(kSamples)) {
        const guint64 f = view[0].flags;
        records_ok = true;
        for (int i = 0; i < kSamples && records_ok; ++i) {
          const ProfileSample e = expected_sample(f, i);
          records_ok = std::memcmp(&e, &view[i], sizeof e) == 0;
        }
      }
    }
    char ntp_text[32] = "-";
    if (ntp) std::snprintf(ntp_text, sizeof ntp_text, "%" G_GUINT64_FORMAT, ntp->timestamp);
    std::fprintf(log, "%" G_GUINT64_FORMAT " %s %" G_GUINT64_FORMAT " %d\n",
                 sender ? sender->timestamp : G_MAXUINT64, ntp_text, GST_BUFFER_PTS(b),
                 records_ok ? 1 : 0);
    std::fflush(log);
    received++;
    gst_sample_unref(sample);
  }
  gst_element_set_state(pipeline, GST_STATE_NULL);
  gst_object_unref(sink);
  gst_object_unref(pipeline);
  std::fprintf(stderr, "rtppolar-peer: received %d of %d frames\n", received, frames);
  return received == frames && ok ? 0 : 1;
}

}  // namespace

int main(int argc, char **argv) {
  gst_init(&argc, &argv);
  if (argc != 6 || (std::strcmp(argv[1], "send") && std::strcmp(argv[1], "receive"))) {
    std::fprintf(stderr,
                 "usage: %s send LOG FRAMES FPS PIPELINE\n"
                 "       %s receive LOG FRAMES TIMEOUT_S PIPELINE\n",
                 argv[0], argv[0]);
    return 2;
  }
  FILE *log = std::fopen(argv[2], "w");
  if (!log) {
    std::perror(argv[2]);
    return 2;
  }
  const int frames = std::atoi(argv[3]);
  const int rc = !std::strcmp(argv[1], "send")
                     ? send(log, frames, std::atoi(argv[4]), argv[5])
                     : receive(log, frames, std::atof(argv[4]), argv[5]);
  std::fclose(log);
  gst_deinit();
  return rc;
}
