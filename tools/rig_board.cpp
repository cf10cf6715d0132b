// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laser3d-rig board: one camera of the rig on the host's network clock (docs/rig.md "Capture").
 *
 * 1. HELLO to the host every second until (and after) BASE arrives; a GstNetClientClock slaved
 *    to the host's GstNetTimeProvider; the pipeline runs on it with the host's base time and
 *    start time NONE, so a buffer's running time is one instant on every board.
 * 2. Capture stream (full resolution) into an appsink; a capture thread keeps the frames of the
 *    last 2 s and serves each CAPTURE command with the frame whose interval [PTS, PTS + duration)
 *    contains T, or the first after it (free-running cameras); a triggered synthetic camera
 *    renders exactly T (its frame's PTS is T).
 * 3. The frame is written locally (optional) as PGM + JSON sidecar atomically and streamed to the
 *    host over TCP (FILE header + bytes); then DONE.
 * 4. A preview (preview size, rate-limited) goes to the host as RTP raw video. */
#include "rig_net.h"
#include "rig_roles.h"

#include <laser3d/core/atomic_file.h>
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/meta.h>

#include <glib-unix.h>
#include <gst/app/gstappsink.h>
#include <gst/gst.h>
#include <gst/net/gstnet.h>
#include <gst/rtp/gstrtcpbuffer.h>
#include <gst/video/video.h>

#include <sys/stat.h>

#include <atomic>
#include <cinttypes>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <mutex>
#include <set>
#include <thread>

namespace laser3d::rig {

namespace {

struct Frame {
  GstClockTime pts = 0, duration = 0; /* running time */
  int width = 0, height = 0;
  std::vector<uint8_t> pixels;        /* GRAY8, tightly packed */
  double subject[3] = {NAN, NAN, NAN};
};

struct Pending {
  uint64_t id = 0, t = 0;   /* t: clock time */
  GstClockTime t_run = 0;   /* running time served */
  bool late = false;
  int64_t lead_at_arrival = 0; /* T - the net clock when the command arrived (ns) */
};

struct Board {
  BoardOptions o;
  GMainLoop *loop = nullptr;
  GPtr<GSocket> socket;
  GPtr<GSocketAddress> host_control;
  GstClock *clock = nullptr;
  GstElement *pipeline = nullptr, *capture_src = nullptr;
  GstAppSink *capsink = nullptr;
  GstClockTime base = GST_CLOCK_TIME_NONE;
  int exit_status = 0;

  std::mutex m;
  std::condition_variable cv;
  std::deque<Pending> pending;
  std::deque<std::pair<Frame, Pending>> outgoing; /* matched, for the sender thread */
  std::set<uint64_t> seen;
  bool stopping = false;
  uint64_t malformed = 0, repeated = 0, late = 0, served = 0, send_failures = 0;

  std::atomic<int64_t> clock_offset_ns{0}, rtt_ns{0};
  /* the net clock's error at its last observation: the host's time (the midpoint of the poll's
   * send and receive times on the host) minus what the clock said then, before the update */
  std::atomic<int64_t> clock_error_ns{0};
  std::atomic<int> settled_run{0}; /* consecutive observations within the tolerance */
  std::atomic<bool> clock_synced{false};
  bool ready = false; /* main thread: the pipeline is PLAYING on the shared clock */
  std::atomic<bool> have_frame{false}; /* a free-running camera has delivered a frame */
  std::atomic<uint64_t> receiver_reports{0}; /* RTCP RRs from the host about the preview */
  std::atomic<int64_t> rtcp_rtt_ns{-1};      /* the round trip the last one carried */
};

GstBusSyncReply on_clock_statistics(GstBus *, GstMessage *message, gpointer data) {
  Board &b = *static_cast<Board *>(data);
  const GstStructure *s = gst_message_get_structure(message);
  if (s && gst_structure_has_name(s, "gst-netclock-statistics")) {
    guint64 rtt = 0, local = 0, remote = 0;
    gboolean synced = FALSE;
    if (gst_structure_get_uint64(s, "rtt-average", &rtt)) b.rtt_ns = int64_t(rtt);
    if (gst_structure_get_uint64(s, "local", &local) &&
        gst_structure_get_uint64(s, "remote", &remote))
      b.clock_offset_ns = int64_t(remote) - int64_t(local);
    if (gst_structure_get_boolean(s, "synchronised", &synced)) b.clock_synced = synced != FALSE;
    guint64 lo = 0, hi = 0;
    if (gst_structure_get_uint64(s, "remote", &remote) &&
        gst_structure_get_uint64(s, "remote-min-estimate", &lo) &&
        gst_structure_get_uint64(s, "remote-max-estimate", &hi)) {
      const int64_t error = int64_t(remote) - (int64_t(lo) + (int64_t(hi) - int64_t(lo)) / 2);
      b.clock_error_ns = error;
      const bool within = std::llabs(error) <= int64_t(b.o.clock_tolerance_us * 1000);
      b.settled_run = within ? b.settled_run + 1 : 0;
    }
  }
  gst_message_unref(message);
  return GST_BUS_DROP;
}

std::string rate_fraction(double rate) {
  return std::to_string(int(std::lround(rate * 1000))) + "/1000";
}

std::string pipeline_description(const BoardOptions &o) {
  char velocity[160];
  std::snprintf(velocity, sizeof velocity, "velocity-x=%.17g velocity-y=%.17g velocity-z=%.17g",
                o.velocity[0], o.velocity[1], o.velocity[2]);
  const int preview_port = o.preview_port ? o.preview_port : 5100 + o.camera;
  const std::string full = "video/x-raw,format=GRAY8,width=" + std::to_string(o.width) +
                           ",height=" + std::to_string(o.height) +
                           ",framerate=" + std::to_string(o.fps) + "/1";
  const std::string preview_caps = "video/x-raw,width=" + std::to_string(o.preview_width) +
                                   ",height=" + std::to_string(o.preview_height);
  /* the preview: one rtpbin, RTP to the host's port P, RTCP sender reports to P + 10 (their
   * NTP field is the pipeline clock, the shared net clock, at the frame's capture time: the host
   * reads each frame's capture time from them), the host's receiver reports back on P + 20 */
  const std::string rb = "rtpbin name=rb ntp-time-source=clock-time rtcp-sync-send-time=false ";
  const std::string to_host = " sync=false async=false host=" + o.host + " port=";
  const std::string rtp = "videoconvert ! video/x-raw,format=I420 ! rtpvrawpay ! rb.send_rtp_sink_0 "
                          "rb.send_rtp_src_0 ! udpsink" + to_host + std::to_string(preview_port) +
                          " rb.send_rtcp_src_0 ! udpsink" + to_host +
                          std::to_string(preview_port + 10) + " udpsrc name=rr reuse=false port=" +
                          std::to_string(preview_port + 20) +
                          " caps=application/x-rtcp ! rb.recv_rtcp_sink_0 " + rb;
  /* async=false: a triggered camera produces nothing until commanded, and a sink waiting to
   * preroll would hold every other branch (the preview) in PAUSED */
  const std::string capsink = "appsink name=capsink sync=false async=false max-buffers=32 drop=true";
  if (o.device.empty()) {
    const std::string cam = "rig-camera=" + std::to_string(o.camera) + " " + velocity +
                            " truth-messages=false is-live=true ";
    return "rigscenesrc name=cap " + cam + "trigger-mode=" + (o.trigger ? "true" : "false") +
           " samples=" + std::to_string(o.samples) + " edge-samples=" +
           std::to_string(o.samples) + " ! " + full + " ! " + capsink + "  rigscenesrc " + cam +
           "samples=1 edge-samples=1 ! " + preview_caps + ",format=GRAY8,framerate=" +
           rate_fraction(o.preview_rate) + " ! " + rtp;
  }
  const std::string controls =
      o.controls.empty() ? "" : " extra-controls=\"c," + o.controls + "\"";
  return "v4l2src name=cap device=" + o.device + controls + " ! videoconvert ! " + full +
         " ! tee name=t t. ! queue ! " + capsink +
         " t. ! queue leaky=downstream max-size-buffers=2 ! videorate drop-only=true max-rate=" +
         std::to_string(int(std::ceil(o.preview_rate))) + " ! videoscale ! " + preview_caps +
         " ! " + rtp;
}

/* The frame that serves `p`: triggered, the one rendered for exactly T; free-running, the one
 * whose interval [PTS, PTS + duration) contains T or the first after it, or (--nearest-frame) the
 * one whose PTS is nearest T, which needs the first frame at or after T to have arrived (the
 * phase is then at most half an interval: docs/rig.md "Capture times"). */
const Frame *frame_for(const std::deque<Frame> &frames, const Pending &p, bool triggered,
                       bool nearest) {
  const Frame *before = nullptr;
  for (const Frame &f : frames) {
    if (triggered) {
      if (f.pts == p.t_run) return &f;
      continue;
    }
    if (nearest) {
      if (f.pts < p.t_run) {
        before = &f;
        continue;
      }
      return before && p.t_run - before->pts < f.pts - p.t_run ? before : &f;
    }
    if (f.pts + f.duration > p.t_run) return &f;
  }
  return nullptr;
}

std::string exposure_of(const std::string &controls) {
  for (const char *key : {"exposure_time_absolute=", "exposure_absolute="}) {
    const size_t at = controls.find(key);
    if (at != std::string::npos) {
      const size_t start = at + std::strlen(key);
      return controls.substr(start, controls.find(',', start) - start);
    }
  }
  return "null";
}

std::vector<OutgoingFile> capture_files(Board &b, const Frame &f, const Pending &p) {
  const std::string stem = "cam" + std::to_string(b.o.camera);
  OutgoingFile pgm{stem + ".pgm", {}};
  const std::string header =
      "P5\n" + std::to_string(f.width) + " " + std::to_string(f.height) + "\n255\n";
  pgm.bytes.assign(header.begin(), header.end());
  pgm.bytes.insert(pgm.bytes.end(), f.pixels.begin(), f.pixels.end());

  GstClock *system = gst_system_clock_obtain();
  const int64_t clock_error =
      int64_t(gst_clock_get_time(b.clock)) - int64_t(gst_clock_get_time(system));
  gst_object_unref(system);
  char json[1024];
  std::snprintf(
      json, sizeof json,
      "{\n  \"capture\": %" PRIu64 ",\n  \"board\": \"%s\",\n  \"camera\": %d,\n"
      "  \"t_ns\": %" PRIu64 ",\n  \"pts_ns\": %" PRIu64 ",\n  \"duration_ns\": %" PRIu64 ",\n"
      "  \"capture_minus_t_ns\": %" PRId64 ",\n  \"selection\": \"%s\",\n"
      "  \"late\": %s,\n  \"exposure\": %s,\n"
      "  \"width\": %d,\n  \"height\": %d,\n  \"base_ns\": %" PRIu64 ",\n"
      "  \"clock_offset_ns\": %" PRId64 ",\n  \"clock_rtt_ns\": %" PRId64 ",\n"
      "  \"clock_error_ns\": %" PRId64 ",\n"
      "  \"clock_minus_local_ns\": %" PRId64 ",\n  \"lead_at_arrival_ns\": %" PRId64 ",\n"
      "  \"subject_mm\": [%.17g, %.17g, %.17g]\n}\n",
      p.id, b.o.name.c_str(), b.o.camera, p.t, uint64_t(b.base + f.pts), uint64_t(f.duration),
      int64_t(b.base + f.pts) - int64_t(p.t),
      b.o.device.empty() && b.o.trigger ? "triggered" : b.o.nearest_frame ? "nearest" : "containing",
      p.late ? "true" : "false",
      b.o.device.empty() ? "null" : exposure_of(b.o.controls).c_str(), f.width, f.height,
      uint64_t(b.base), int64_t(b.clock_offset_ns), int64_t(b.rtt_ns), int64_t(b.clock_error_ns),
      clock_error, p.lead_at_arrival,
      f.subject[0], f.subject[1], f.subject[2]);
  OutgoingFile sidecar{stem + ".json", std::vector<uint8_t>(json, json + std::strlen(json))};
  return {pgm, sidecar};
}

void write_local_copy(const Board &b, uint64_t id, const std::vector<OutgoingFile> &files) {
  char dir[64];
  std::snprintf(dir, sizeof dir, "/%06" PRIu64, id);
  const std::string folder = b.o.output + dir;
  g_mkdir_with_parents(folder.c_str(), 0755);
  for (const OutgoingFile &f : files) {
    std::string error;
    if (!write_file_atomically(
            folder + "/" + f.name,
            [&f](FILE *out) { return std::fwrite(f.bytes.data(), 1, f.bytes.size(), out) == f.bytes.size(); },
            &error))
      std::fprintf(stderr, "laser3d-rig board %s: %s\n", b.o.name.c_str(), error.c_str());
  }
}

/* DONE to the host (files = 0: not delivered), counted. */
void report_done(Board &b, const Pending &p, uint64_t pts, int files) {
  RigMessage done;
  done.type = RigMessageType::Done;
  done.id = p.id;
  done.board = b.o.name;
  done.camera = b.o.camera;
  done.pts = pts;
  done.late = p.late;
  done.files = files;
  send_message(b.socket.get(), b.host_control.get(), done);
  std::lock_guard<std::mutex> lock(b.m);
  b.served += files > 0;
  b.send_failures += files == 0;
}

void serve(Board &b, const Frame &f, const Pending &p) {
  const std::vector<OutgoingFile> files = capture_files(b, f, p);
  if (!b.o.output.empty()) write_local_copy(b, p.id, files);
  std::string error;
  const bool sent = send_files(b.o.host, b.o.file_port, p.id, files, &error);
  if (!sent) {
    std::fprintf(stderr, "laser3d-rig board %s: capture %" PRIu64 ": %s\n", b.o.name.c_str(),
                 p.id, error.c_str());
  }
  report_done(b, p, b.base + f.pts, sent ? int(files.size()) : 0);
}

/* The host's receiver reports on the preview's RTCP port: counted, and the round trip they
 * carry (RFC 3550 6.4.1: now - LSR - DLSR, in 1/65536 s; the SR's NTP field is the net clock). */
GstPadProbeReturn on_receiver_report(GstPad *, GstPadProbeInfo *info, gpointer data) {
  Board &b = *static_cast<Board *>(data);
  for_each_rtcp_packet(info, [&b](GstRTCPPacket *packet) {
    const GstRTCPType type = gst_rtcp_packet_get_type(packet);
    if ((type != GST_RTCP_TYPE_RR && type != GST_RTCP_TYPE_SR) ||
        gst_rtcp_packet_get_rb_count(packet) == 0)
      return;
    guint32 ssrc, exthighestseq, jitter, lsr, dlsr;
    guint8 fraction;
    gint32 lost;
    gst_rtcp_packet_get_rb(packet, 0, &ssrc, &fraction, &lost, &exthighestseq, &jitter, &lsr, &dlsr);
    b.receiver_reports++;
    if (lsr == 0) return; /* no sender report received yet */
    const guint32 now = guint32(ntp_format_of_clock(gst_clock_get_time(b.clock)) >> 16);
    const guint32 rtt = now - lsr - dlsr;
    b.rtcp_rtt_ns = int64_t(gst_util_uint64_scale(rtt, GST_SECOND, 65536));
  });
  return GST_PAD_PROBE_OK;
}

bool pull_frame(Board &b, Frame *out) {
  GstSample *sample = gst_app_sink_try_pull_sample(b.capsink, 100 * GST_MSECOND);
  if (!sample) return false;
  GstBuffer *buffer = gst_sample_get_buffer(sample);
  GstVideoInfo info;
  GstVideoFrame frame;
  if (!gst_video_info_from_caps(&info, gst_sample_get_caps(sample)) ||
      !gst_video_frame_map(&frame, &info, buffer, GST_MAP_READ)) {
    gst_sample_unref(sample);
    return false;
  }
  out->pts = GST_BUFFER_PTS(buffer);
  out->duration = GST_BUFFER_DURATION_IS_VALID(buffer) ? GST_BUFFER_DURATION(buffer)
                                                       : GST_SECOND / guint64(b.o.fps);
  out->width = GST_VIDEO_INFO_WIDTH(&info);
  out->height = GST_VIDEO_INFO_HEIGHT(&info);
  const size_t w = size_t(out->width), stride = size_t(GST_VIDEO_FRAME_PLANE_STRIDE(&frame, 0));
  const auto *plane = static_cast<const uint8_t *>(GST_VIDEO_FRAME_PLANE_DATA(&frame, 0));
  out->pixels.resize(w * size_t(out->height));
  for (int y = 0; y < out->height; ++y)
    std::memcpy(out->pixels.data() + size_t(y) * w, plane + size_t(y) * stride, w);
  gst_video_frame_unmap(&frame);
  if (const GstStructure *truth = find_structure_meta(buffer, kSceneTruthMeta)) {
    gst_structure_get_double(truth, "subject-x", &out->subject[0]);
    gst_structure_get_double(truth, "subject-y", &out->subject[1]);
    gst_structure_get_double(truth, "subject-z", &out->subject[2]);
  }
  gst_sample_unref(sample);
  return true;
}

constexpr GstClockTime kFrameWait = 5 * GST_SECOND;

/* Pulls the camera's frames without ever blocking on the network (a frame is only ever dropped
 * by the appsink when nobody pulls), keeps the last 2 s of them, and hands each pending capture
 * with its frame to the sender thread. A capture whose frame has not come kFrameWait after T is
 * reported (DONE with no files), never silently forgotten. */
void capture_thread(Board &b) {
  std::deque<Frame> frames;
  const bool triggered = b.o.device.empty() && b.o.trigger;
  for (;;) {
    Frame f;
    const bool got = pull_frame(b, &f);
    const GstClockTime now_run = gst_clock_get_time(b.clock) - b.base;
    std::vector<Pending> expired;
    {
      std::lock_guard<std::mutex> lock(b.m);
      if (b.stopping) return;
      if (got) {
        b.have_frame = true;
        frames.push_back(std::move(f));
        while (frames.size() > 2 && frames.back().pts - frames.front().pts > 2 * GST_SECOND)
          frames.pop_front();
      }
      for (auto it = b.pending.begin(); it != b.pending.end();) {
        if (const Frame *match = frame_for(frames, *it, triggered, b.o.nearest_frame)) {
          b.outgoing.emplace_back(*match, *it);
          it = b.pending.erase(it);
        } else if (now_run > it->t_run + kFrameWait) {
          expired.push_back(*it);
          it = b.pending.erase(it);
        } else {
          ++it;
        }
      }
    }
    b.cv.notify_all();
    for (const Pending &p : expired) {
      std::fprintf(stderr, "laser3d-rig board %s: capture %" PRIu64 ": no frame for T within %d s\n",
                   b.o.name.c_str(), p.id, int(kFrameWait / GST_SECOND));
      report_done(b, p, 0, 0);
    }
  }
}

/* Writes and sends the captures the capture thread matched, in order. */
void sender_thread(Board &b) {
  for (;;) {
    std::pair<Frame, Pending> item;
    {
      std::unique_lock<std::mutex> lock(b.m);
      b.cv.wait(lock, [&b] { return b.stopping || !b.outgoing.empty(); });
      if (b.stopping) return;
      item = std::move(b.outgoing.front());
      b.outgoing.pop_front();
    }
    serve(b, item.first, item.second);
  }
}

/* How far ahead of the board's clock a CAPTURE may be (docs/rig.md "Protocol"). */
constexpr GstClockTime kMaxCaptureLead = 10 * GST_SECOND;

void handle_capture(Board &b, const RigMessage &m) {
  if (!GST_CLOCK_TIME_IS_VALID(b.base)) return;
  std::lock_guard<std::mutex> lock(b.m);
  const GstClockTime now = gst_clock_get_time(b.clock);
  /* the trigger serves captures in order: one T far ahead would hold every later capture back
   * until it came (each then failed after 5 s). No rig commands that far ahead. */
  if (m.t > now + kMaxCaptureLead) {
    b.malformed++;
    std::fprintf(stderr, "laser3d-rig board %s: capture %" PRIu64 " commanded %.1f s ahead (at most %d s), "
                 "ignored\n", b.o.name.c_str(), m.id, double(m.t - now) / 1e9,
                 int(kMaxCaptureLead / GST_SECOND));
    return;
  }
  if (!b.seen.insert(m.id).second) {
    b.repeated++;
    std::fprintf(stderr, "laser3d-rig board %s: capture id %" PRIu64 " repeated, ignored (%" PRIu64 " so far)\n",
                 b.o.name.c_str(), m.id, b.repeated);
    return;
  }
  Pending p;
  p.id = m.id;
  p.t = m.t;
  p.late = m.t < now;
  p.lead_at_arrival = int64_t(m.t) - int64_t(now);
  if (m.t < b.base) {
    b.malformed++;
    std::fprintf(stderr, "laser3d-rig board %s: capture %" PRIu64 " before the base time, ignored\n",
                 b.o.name.c_str(), m.id);
    return;
  }
  p.t_run = m.t - b.base;
  if (p.late) {
    b.late++;
    std::fprintf(stderr, "laser3d-rig board %s: capture %" PRIu64 " commanded %.3f ms in the past: captured late\n",
                 b.o.name.c_str(), m.id, double(now - m.t) / 1e6);
  }
  const bool triggered = b.o.device.empty() && b.o.trigger;
  if (triggered) {
    /* a trigger cannot go back in time: a late capture is rendered now */
    if (p.late) p.t_run = now - b.base;
    gboolean accepted = FALSE;
    g_signal_emit_by_name(b.capture_src, "trigger", guint64(p.t_run), &accepted);
    if (!accepted) {
      b.send_failures++;
      std::fprintf(stderr, "laser3d-rig board %s: capture %" PRIu64 ": the camera refused the trigger "
                   "(too many waiting)\n", b.o.name.c_str(), m.id);
      return;
    }
  }
  b.pending.push_back(p);
}

gboolean on_command(GSocket *socket, GIOCondition, gpointer data) {
  Board &b = *static_cast<Board *>(data);
  char buffer[2048];
  for (;;) {
    const gssize n = g_socket_receive(socket, buffer, sizeof buffer, nullptr, nullptr);
    if (n < 0) break;
    std::string error;
    const auto m = parse_rig_message(buffer, size_t(n), &error);
    if (!m || (m->type != RigMessageType::Base && m->type != RigMessageType::Capture)) {
      std::lock_guard<std::mutex> lock(b.m);
      b.malformed++;
      std::fprintf(stderr, "laser3d-rig board %s: command ignored: %s (%" PRIu64 " so far)\n",
                   b.o.name.c_str(), m ? "not a board command" : error.c_str(), b.malformed);
      continue;
    }
    if (m->type == RigMessageType::Base) {
      if (!GST_CLOCK_TIME_IS_VALID(b.base)) {
        b.base = m->base;
        g_main_loop_quit(b.loop); /* the set-up goes on */
      }
    } else {
      handle_capture(b, *m);
    }
  }
  return G_SOURCE_CONTINUE;
}

gboolean send_hello(gpointer data) {
  Board &b = *static_cast<Board *>(data);
  RigMessage hello;
  hello.type = RigMessageType::Hello;
  hello.board = b.o.name;
  hello.camera = b.o.camera;
  hello.port = local_port(b.socket.get());
  /* a free-running camera is ready once its frames flow (a T just past must find its frame); a
   * triggered one renders on command */
  hello.ready = b.ready && (b.o.trigger && b.o.device.empty() ? true : bool(b.have_frame));
  send_message(b.socket.get(), b.host_control.get(), hello);
  return G_SOURCE_CONTINUE;
}

gboolean on_bus(GstBus *, GstMessage *message, gpointer data) {
  Board &b = *static_cast<Board *>(data);
  if (GST_MESSAGE_TYPE(message) == GST_MESSAGE_ERROR) {
    std::fprintf(stderr, "laser3d-rig board %s: %s\n", b.o.name.c_str(), error_line(message).c_str());
    b.exit_status = 1;
    g_main_loop_quit(b.loop);
  }
  return G_SOURCE_CONTINUE;
}

gboolean on_stop(gpointer data) {
  g_main_loop_quit(static_cast<Board *>(data)->loop);
  return G_SOURCE_CONTINUE;
}

/* "Synchronised" is the net clock's first calibration: its rate then comes from a regression
 * over a few polls 20 ms apart, and on a loaded machine it drifts 10-30 ms off within the next
 * second (measured: docs/rig.md "Clocks"). A board therefore says ready only once
 * kSettledObservations polls in a row found the clock within --clock-tolerance-us of the
 * host's; false after a one-line error when that does not happen within kSettleTimeout. */
constexpr int kSettledObservations = 8;
constexpr gint64 kSettleTimeout = 30 * G_USEC_PER_SEC;

bool wait_until_settled(Board &b) {
  const gint64 start = g_get_monotonic_time();
  while (b.settled_run < kSettledObservations) {
    if (g_get_monotonic_time() - start > kSettleTimeout) {
      std::fprintf(stderr,
                   "laser3d-rig board %s: clock of %s:%d does not settle within %.0f us of the "
                   "host's in %d s (last error %" PRId64 " ns, round trip %" PRId64 " ns)\n",
                   b.o.name.c_str(), b.o.host.c_str(), b.o.clock_port, b.o.clock_tolerance_us,
                   int(kSettleTimeout / G_USEC_PER_SEC), int64_t(b.clock_error_ns),
                   int64_t(b.rtt_ns));
      return false;
    }
    g_usleep(10000);
  }
  std::fprintf(stderr, "laser3d-rig board %s: clock settled in %.2f s (error %" PRId64
                       " ns, round trip %" PRId64 " ns)\n",
               b.o.name.c_str(), double(g_get_monotonic_time() - start) / 1e6,
               int64_t(b.clock_error_ns), int64_t(b.rtt_ns));
  return true;
}

/* Socket, HELLO until BASE, the network clock synchronised; false after a one-line error. */
bool join_host(Board &b) {
  std::string error;
  b.host_control = resolve_address(b.o.host, b.o.control_port, &error);
  if (b.host_control) b.socket = bind_udp(0, &error);
  if (!b.host_control || !b.socket) {
    std::fprintf(stderr, "laser3d-rig board %s: %s\n", b.o.name.c_str(), error.c_str());
    return false;
  }
  /* the port the host's commands come back to (the HELLO's source): a firewall rule needs it */
  if (GSocketAddress *local = g_socket_get_local_address(b.socket.get(), nullptr)) {
    std::fprintf(stderr, "laser3d-rig board %s: commands on UDP port %u\n", b.o.name.c_str(),
                 unsigned(g_inet_socket_address_get_port(G_INET_SOCKET_ADDRESS(local))));
    g_object_unref(local);
  }
  GSource *source = g_socket_create_source(b.socket.get(), G_IO_IN, nullptr);
  g_source_set_callback(source, G_SOURCE_FUNC(on_command), &b, nullptr);
  g_source_attach(source, nullptr);
  g_source_unref(source);
  send_hello(&b);
  g_timeout_add(1000, send_hello, &b);
  const guint give_up = g_timeout_add_seconds(15, on_stop, &b);
  g_main_loop_run(b.loop);
  g_source_remove(give_up);
  if (!GST_CLOCK_TIME_IS_VALID(b.base)) {
    std::fprintf(stderr, "laser3d-rig board %s: host %s:%d does not answer\n", b.o.name.c_str(),
                 b.o.host.c_str(), b.o.control_port);
    return false;
  }
  GstClock *system = gst_system_clock_obtain();
  b.clock = gst_net_client_clock_new("rig-clock", b.o.host.c_str(), b.o.clock_port,
                                     gst_clock_get_time(system));
  gst_object_unref(system);
  /* poll often and drop samples with a long round trip: the filter settles in a few seconds */
  g_object_set(b.clock, "minimum-update-interval", guint64(20 * GST_MSECOND), "round-trip-limit",
               guint64(20 * GST_MSECOND), nullptr);
  /* and keep polling at 10 Hz: once its regression fits well the net clock stretches its polls
   * to the clock's `timeout` (1 s by default, measured), and then needs 8 s for the 8 polls
   * wait_until_settled() asks for and tracks a drift only once a second */
  GstClock *internal = nullptr;
  g_object_get(b.clock, "internal-clock", &internal, nullptr);
  if (internal) {
    g_object_set(internal, "timeout", guint64(100 * GST_MSECOND), nullptr);
    gst_object_unref(internal);
  }
  GstBus *stats = gst_bus_new();
  gst_bus_set_sync_handler(stats, on_clock_statistics, &b, nullptr);
  g_object_set(b.clock, "bus", stats, nullptr);
  gst_object_unref(stats);
  if (!gst_clock_wait_for_sync(b.clock, 10 * GST_SECOND)) {
    std::fprintf(stderr, "laser3d-rig board %s: clock of %s:%d does not synchronise\n",
                 b.o.name.c_str(), b.o.host.c_str(), b.o.clock_port);
    return false;
  }
  return wait_until_settled(b);
}

bool start_pipeline(Board &b) {
  if (!b.o.device.empty()) {
    struct stat st;
    if (stat(b.o.device.c_str(), &st) != 0 || !S_ISCHR(st.st_mode)) {
      std::fprintf(stderr, "laser3d-rig board %s: camera device %s does not exist\n",
                   b.o.name.c_str(), b.o.device.c_str());
      return false;
    }
  }
  GError *e = nullptr;
  const std::string description = pipeline_description(b.o);
  b.pipeline = gst_parse_launch(description.c_str(), &e);
  if (!b.pipeline || e) {
    std::fprintf(stderr, "laser3d-rig board %s: %s\n", b.o.name.c_str(), e ? e->message : "no pipeline");
    if (e) g_error_free(e);
    return false;
  }
  b.capture_src = gst_bin_get_by_name(GST_BIN(b.pipeline), "cap");
  b.capsink = GST_APP_SINK(gst_bin_get_by_name(GST_BIN(b.pipeline), "capsink"));
  gst_pipeline_use_clock(GST_PIPELINE(b.pipeline), b.clock);
  GstElement *rtpbin = gst_bin_get_by_name(GST_BIN(b.pipeline), "rb");
  set_rtcp_interval(rtpbin, kPreviewRtcpInterval);
  gst_object_unref(rtpbin);
  GstElement *rr = gst_bin_get_by_name(GST_BIN(b.pipeline), "rr");
  GstPad *rr_pad = gst_element_get_static_pad(rr, "src");
  gst_pad_add_probe(rr_pad, GST_PAD_PROBE_TYPE_BUFFER, on_receiver_report, &b, nullptr);
  gst_object_unref(rr_pad);
  gst_object_unref(rr);
  gst_element_set_start_time(b.pipeline, GST_CLOCK_TIME_NONE);
  gst_element_set_base_time(b.pipeline, b.base);
  GstBus *bus = gst_element_get_bus(b.pipeline);
  gst_bus_add_watch(bus, on_bus, &b);
  gst_object_unref(bus);
  if (gst_element_set_state(b.pipeline, GST_STATE_PLAYING) == GST_STATE_CHANGE_FAILURE) {
    /* the bus says why (a busy or missing camera); main loop reports it */
    b.exit_status = 1;
  }
  return true;
}

}  // namespace

int run_board(const BoardOptions &options) {
  Board b;
  b.o = options;
  b.loop = g_main_loop_new(nullptr, FALSE);
  g_unix_signal_add(SIGINT, on_stop, &b);
  g_unix_signal_add(SIGTERM, on_stop, &b);
  int status = 1;
  if (join_host(b) && start_pipeline(b)) {
    std::thread worker(capture_thread, std::ref(b));
    std::thread sender(sender_thread, std::ref(b));
    b.ready = true;
    send_hello(&b);
    if (options.duration_s > 0) g_timeout_add(guint(options.duration_s * 1000), on_stop, &b);
    g_main_loop_run(b.loop);
    {
      std::lock_guard<std::mutex> lock(b.m);
      b.stopping = true;
    }
    b.cv.notify_all();
    worker.join();
    sender.join();
    gst_element_set_state(b.pipeline, GST_STATE_NULL);
    std::fprintf(stderr,
                 "laser3d-rig board %s: %" PRIu64 " captures served, %" PRIu64 " late, %" PRIu64
                 " repeated ids, %" PRIu64 " malformed commands, %" PRIu64 " not delivered; clock offset %" PRId64
                 " ns, round trip %" PRId64 " ns; preview RTCP: %" PRIu64
                 " receiver reports from the host, round trip %.3f ms\n",
                 b.o.name.c_str(), b.served, b.late, b.repeated, b.malformed, b.send_failures,
                 int64_t(b.clock_offset_ns), int64_t(b.rtt_ns), uint64_t(b.receiver_reports),
                 double(b.rtcp_rtt_ns) / 1e6);
    status = b.exit_status;
  }
  if (b.capture_src) gst_object_unref(b.capture_src);
  if (b.capsink) gst_object_unref(b.capsink);
  if (b.pipeline) gst_object_unref(b.pipeline);
  if (b.clock) gst_object_unref(b.clock);
  g_main_loop_unref(b.loop);
  return status;
}

}  // namespace laser3d::rig
