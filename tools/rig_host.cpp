// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laser3d-rig host (docs/rig.md "Capture"): GstNetTimeProvider on the system clock, one base
 * time for every board (BASE, the answer to each HELLO), CAPTURE commands for an instant T on that
 * clock, the boards' files collected over TCP into one folder per capture (atomically), the
 * previews received as RTP raw video and composed in the '+' (labels, rate, missing cameras), and
 * a report: per board the clock offset and round trip, per capture the cameras delivered and the
 * spread of their frames' capture times. */
#include "rig_net.h"
#include "rig_roles.h"

#include <laser3d/core/atomic_file.h>

#include <glib-unix.h>
#include <unistd.h>
#include <gst/app/gstappsink.h>
#include <gst/gst.h>
#include <gst/net/gstnet.h>
#include <gst/rtp/gstrtcpbuffer.h>
#include <gst/rtp/gstrtpbuffer.h>
#include <gst/video/video.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cerrno>
#include <cinttypes>
#include <cstring>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <mutex>
#include <atomic>
#include <list>
#include <memory>
#include <optional>
#include <set>
#include <thread>

namespace laser3d::rig {

namespace {

constexpr GstClockTime kBoardTimeout = 2500 * GST_MSECOND;

struct BoardSeen {
  int camera = 0;
  GPtr<GSocketAddress> address;
  GstClockTime last_seen = 0;
  bool present = false;
};

struct CaptureRecord {
  GstClockTime t = 0;
  std::set<int> expected;                 /* cameras commanded */
  std::map<int, uint64_t> pts;            /* DONE: camera -> frame PTS on the shared clock */
  std::set<int> late;
  std::set<int> failed;                   /* DONE files=0, or its board went missing */
  std::map<int, std::set<std::string>> files; /* camera -> file names received whole */
  GstClockTime last_file = 0;             /* host clock when the last file was written */
  /* camera -> its board's net-clock offset and round trip at the capture (the sidecar's
   * clock_offset_ns / clock_rtt_ns, from the GstNetClientClock statistics) */
  std::map<int, std::pair<int64_t, int64_t>> clock;
};

constexpr GstClockTime kRateWindow = 4 * GST_SECOND;

struct Preview {
  cv::Mat last;                /* GRAY8 */
  GstClockTime last_arrival = GST_CLOCK_TIME_NONE;
  std::deque<GstClockTime> arrivals; /* within kRateWindow of the newest */
  uint64_t frames = 0;
  /* RTCP: the last sender report maps an RTP time to the shared clock (the board's rtpbin
   * stamps it with the pipeline clock at the frame's capture time) */
  bool have_sr = false;
  GstClockTime sr_clock = 0;
  guint32 sr_rtp = 0;
  uint64_t sender_reports = 0;
  guint32 frame_rtp = 0;       /* RTP time of the frame being depayloaded (its streaming thread) */
  guint32 frame_ssrc = 0, sr_ssrc = 0; /* a restarted board is a new source: its own SRs */
  std::deque<std::pair<GstClockTime, double>> latencies; /* (arrival, ms) within kRateWindow */
};

struct Host;
struct ProbeTarget {
  Host *host = nullptr;
  int camera = 0;
};

struct Host {
  HostOptions o;
  GMainLoop *loop = nullptr;
  GstClock *clock = nullptr;
  GstNetTimeProvider *provider = nullptr;
  GstClockTime base = 0;
  GPtr<GSocket> control;
  GSocketListener *files_listener = nullptr;
  GCancellable *files_cancel = nullptr;
  std::thread files_thread;
  GstElement *previews = nullptr, *display = nullptr, *display_pipeline = nullptr;
  int exit_status = 0;
  uint64_t next_id = 1, commanded = 0;
  GstClockTime first_t = GST_CLOCK_TIME_NONE; /* T of the first capture: the schedule's origin */
  guint join_timer = 0;
  GstClockTime linger_until = 0;
  bool captures_scheduled = false;

  std::mutex m; /* everything below */
  std::map<std::string, BoardSeen> boards;
  std::map<uint64_t, CaptureRecord> captures;
  Preview preview[kRigCameras];
  ProbeTarget probe_targets[kRigCameras];
  uint64_t malformed = 0, repeated_done = 0, bad_files = 0;
  cv::Mat composite;
};

GstClockTime now(const Host &h) { return gst_clock_get_time(h.clock); }

std::string capture_folder(const Host &h, uint64_t id) {
  char dir[32];
  std::snprintf(dir, sizeof dir, "/%06" PRIu64, id);
  return h.o.output + dir;
}

void schedule_captures(Host &h, const char *why);
int boards_present(const Host &h);

void handle_hello(Host &h, const RigMessage &m, GSocketAddress *from) {
  GInetAddress *ip = g_inet_socket_address_get_address(G_INET_SOCKET_ADDRESS(from));
  BoardSeen &b = h.boards[m.board];
  RigMessage base;
  base.type = RigMessageType::Base;
  base.base = h.base;
  GPtr<GSocketAddress> reply(g_inet_socket_address_new(ip, guint16(m.port)));
  send_message(h.control.get(), reply.get(), base);
  if (!m.ready) return; /* not capturing yet: sent no commands */
  if (!b.present)
    std::fprintf(stderr, "laser3d-rig host: board %s (camera %d) %s\n", m.board.c_str(), m.camera,
                 b.address ? "rejoined" : "joined");
  if (!b.present && h.previews) {
    /* the preview's receiver reports go to where this board is */
    gchar *text = g_inet_address_to_string(ip);
    GstElement *rr = gst_bin_get_by_name(GST_BIN(h.previews), ("rr" + std::to_string(m.camera)).c_str());
    if (rr) {
      g_object_set(rr, "host", text, nullptr);
      gst_object_unref(rr);
    }
    g_free(text);
  }
  b.camera = m.camera;
  b.address.reset(g_inet_socket_address_new(ip, guint16(m.port)));
  b.last_seen = now(h);
  b.present = true;
  if (h.o.captures > 0 && boards_present(h) >= h.o.expect_boards)
    schedule_captures(h, (std::to_string(h.o.expect_boards) + " boards ready").c_str());
}

void handle_done(Host &h, const RigMessage &m) {
  auto it = h.captures.find(m.id);
  if (it == h.captures.end() || it->second.pts.count(m.camera)) {
    h.repeated_done++;
    return;
  }
  if (m.files == 0) {
    /* the board could not deliver (no frame, the file stream failed): nothing to wait for */
    it->second.failed.insert(m.camera);
    return;
  }
  it->second.pts[m.camera] = m.pts;
  if (m.late) it->second.late.insert(m.camera);
}

gboolean on_control(GSocket *socket, GIOCondition, gpointer data) {
  Host &h = *static_cast<Host *>(data);
  char buffer[2048];
  for (;;) {
    GSocketAddress *from = nullptr;
    const gssize n = g_socket_receive_from(socket, &from, buffer, sizeof buffer, nullptr, nullptr);
    if (n < 0) break;
    GPtr<GSocketAddress> sender(from);
    std::string error;
    const auto m = parse_rig_message(buffer, size_t(n), &error);
    std::lock_guard<std::mutex> lock(h.m);
    if (m && m->type == RigMessageType::Hello && sender) {
      handle_hello(h, *m, sender.get());
    } else if (m && m->type == RigMessageType::Done) {
      handle_done(h, *m);
    } else {
      h.malformed++;
      std::fprintf(stderr, "laser3d-rig host: message ignored: %s (%" PRIu64 " so far)\n",
                   m ? "not a host message" : error.c_str(), h.malformed);
    }
  }
  return G_SOURCE_CONTINUE;
}

/* One line up to '\n' of at most kRigMaxMessage bytes. */
bool read_line(GInputStream *in, std::string *line) {
  line->clear();
  char c = 0;
  while (line->size() <= kRigMaxMessage) {
    gsize got = 0;
    if (!g_input_stream_read_all(in, &c, 1, &got, nullptr, nullptr) || got != 1) return false;
    line->push_back(c);
    if (c == '\n') return true;
  }
  return false;
}

/* Exactly `size` bytes of `in` into `path`, atomically, 64 KiB at a time (the header's size is
 * bounded by the protocol but never allocated). False and *error when the stream ends early or
 * the file cannot be written: the temporary file is removed, any previous `path` stays. */
bool stream_into_file(GInputStream *in, const std::string &path, uint64_t size, uint64_t *got,
                      std::string *error) {
  TemporaryFile file(path);
  if (!file.open(error)) return false;
  std::vector<uint8_t> chunk(std::min<uint64_t>(size, 64 << 10));
  *got = 0;
  while (*got < size) {
    const size_t want = size_t(std::min<uint64_t>(chunk.size(), size - *got));
    gsize n = 0;
    GError *e = nullptr;
    const gboolean ok = g_input_stream_read_all(in, chunk.data(), want, &n, nullptr, &e);
    if (e) g_error_free(e);
    if (!ok || n != want) {
      *error = "truncated (" + std::to_string(*got + n) + " of " + std::to_string(size) + " bytes)";
      return false;
    }
    for (size_t done = 0; done < n;) {
      const ssize_t w = ::write(file.fd(), chunk.data() + done, n - done);
      if (w < 0 && errno == EINTR) continue;
      if (w <= 0) {
        *error = path + ": " + std::strerror(errno);
        return false;
      }
      done += size_t(w);
    }
    *got += n;
  }
  return file.commit(error);
}

/* --png: camN.png (lossless, the same pixels) beside a camN.pgm just written, atomically. On the
 * host, not the board: 001 found compression too slow on a Raspberry Pi. False (and *error)
 * for a file that is not a PGM or cannot be written; nothing for other names. */
bool write_png_beside(const std::string &pgm, std::string *error) {
  const size_t n = pgm.size();
  if (n < 4 || pgm.compare(n - 4, 4, ".pgm") != 0) return true;
  const cv::Mat image = cv::imread(pgm, cv::IMREAD_UNCHANGED);
  std::vector<uchar> png;
  if (image.empty() || !cv::imencode(".png", image, png)) {
    *error = pgm + ": not a PGM the PNG encoder takes";
    return false;
  }
  return write_file_atomically(
      pgm.substr(0, n - 4) + ".png",
      [&png](FILE *f) { return std::fwrite(png.data(), 1, png.size(), f) == png.size(); }, error);
}


/* A board's sidecar (its own JSON, at most 64 KiB, written by rig_board.cpp): the net clock's
 * offset and round trip it recorded, for the host's report. Only those two integer members are
 * read (OpenCV's JSON reader refuses the sidecar's nulls); anything else, or a file that does not
 * hold both, gives nothing: the file itself is kept, it is the board's. */
std::optional<int64_t> sidecar_integer(const std::string &text, const char *key) {
  const std::string quoted = std::string("\"") + key + "\"";
  size_t at = text.find(quoted);
  if (at == std::string::npos) return std::nullopt;
  at += quoted.size();
  while (at < text.size() && (text[at] == ' ' || text[at] == '\t')) at++;
  if (at >= text.size() || text[at] != ':') return std::nullopt;
  const char *begin = text.c_str() + at + 1;
  char *end = nullptr;
  errno = 0;
  const long long v = std::strtoll(begin, &end, 10);
  if (end == begin || errno == ERANGE || (*end != ',' && *end != '\n' && *end != '}' && *end != ' '))
    return std::nullopt;
  return int64_t(v);
}

std::optional<std::pair<int64_t, int64_t>> sidecar_clock(const std::string &path) {
  gchar *contents = nullptr;
  gsize length = 0;
  if (!g_file_get_contents(path.c_str(), &contents, &length, nullptr)) return std::nullopt;
  const std::string text(contents, length);
  g_free(contents);
  const auto offset = sidecar_integer(text, "clock_offset_ns"), rtt = sidecar_integer(text, "clock_rtt_ns");
  if (!offset || !rtt) return std::nullopt;
  return std::make_pair(*offset, *rtt);
}

/* A board's file stream: FILE headers and their bytes, each file written atomically into its
 * capture's folder. Anything malformed ends the stream (what was whole stays). */
void read_file_stream(Host &h, GSocketConnection *connection) {
  GInputStream *in = g_io_stream_get_input_stream(G_IO_STREAM(connection));
  std::string line, error;
  while (read_line(in, &line)) {
    error.clear();
    const auto m = parse_rig_message(line.data(), line.size(), &error);
    int camera = -1;
    bool known = false;
    if (m && m->type == RigMessageType::File && m->name.size() >= 4 &&
        m->name.compare(0, 3, "cam") == 0 && m->name[3] >= '0' && m->name[3] < '0' + kRigCameras) {
      camera = m->name[3] - '0';
      std::lock_guard<std::mutex> lock(h.m);
      const auto it = h.captures.find(m->id);
      known = it != h.captures.end();
      /* a file received whole is never replaced (a repeated or hostile stream) */
      if (known && it->second.files.count(camera) && it->second.files.at(camera).count(m->name))
        error = "capture " + std::to_string(m->id) + " " + m->name + " already received";
      else if (!known)
        error = "not a file of a commanded capture";
    }
    if (!known && error.empty()) error = "not a camN file of a commanded capture";
    if (!known || !error.empty()) {
      std::lock_guard<std::mutex> lock(h.m);
      h.bad_files++;
      std::fprintf(stderr, "laser3d-rig host: file stream refused: %s\n", error.c_str());
      return;
    }
    const std::string folder = capture_folder(h, m->id);
    g_mkdir_with_parents(folder.c_str(), 0755);
    uint64_t got = 0;
    if (!stream_into_file(in, folder + "/" + m->name, m->size, &got, &error)) {
      std::lock_guard<std::mutex> lock(h.m);
      h.bad_files++;
      std::fprintf(stderr, "laser3d-rig host: capture %" PRIu64 " %s: %s\n", m->id,
                   m->name.c_str(), error.c_str());
      return;
    }
    const bool png = h.o.png && write_png_beside(folder + "/" + m->name, &error);
    if (h.o.png && !png)
      std::fprintf(stderr, "laser3d-rig host: capture %" PRIu64 " %s: %s\n", m->id,
                   m->name.c_str(), error.c_str());
    const auto clock = m->name.size() > 5 && m->name.compare(m->name.size() - 5, 5, ".json") == 0
                           ? sidecar_clock(folder + "/" + m->name)
                           : std::nullopt;
    std::lock_guard<std::mutex> lock(h.m);
    CaptureRecord &r = h.captures[m->id];
    if (clock) r.clock[camera] = *clock;
    r.files[camera].insert(m->name);
    if (png) r.files[camera].insert(m->name.substr(0, m->name.size() - 4) + ".png");
    r.last_file = std::max(r.last_file, now(h));
  }
}

/* The file streams: one thread per connection (each file is fsync()ed: on a busy disk one stream
 * must not hold up the others), joined as they finish and at the end. A stream that stalls times
 * out after 5 s. Runs until files_cancel is cancelled. */
void accept_file_streams(Host &h) {
  struct Stream {
    std::thread thread;
    std::shared_ptr<std::atomic<bool>> done;
  };
  std::list<Stream> streams;
  auto join_finished = [&streams](bool all) {
    for (auto it = streams.begin(); it != streams.end();) {
      if (all || *it->done) {
        it->thread.join();
        it = streams.erase(it);
      } else {
        ++it;
      }
    }
  };
  for (;;) {
    GSocketConnection *connection =
        g_socket_listener_accept(h.files_listener, nullptr, h.files_cancel, nullptr);
    join_finished(false);
    if (!connection) {
      if (g_cancellable_is_cancelled(h.files_cancel)) break;
      continue;
    }
    g_socket_set_timeout(g_socket_connection_get_socket(connection), 5);
    auto done = std::make_shared<std::atomic<bool>>(false);
    streams.push_back({std::thread([&h, connection, done] {
                         read_file_stream(h, connection);
                         g_io_stream_close(G_IO_STREAM(connection), nullptr, nullptr);
                         g_object_unref(connection);
                         *done = true;
                       }),
                       done});
  }
  join_finished(true);
}

gboolean on_stop(gpointer data) {
  g_main_loop_quit(static_cast<Host *>(data)->loop);
  return G_SOURCE_REMOVE;
}

/* Every camera commanded has delivered its files or failed them (DONE files=0, or its board went
 * missing since). h.m held. */
bool all_delivered(const Host &h) {
  for (const auto &entry : h.captures) {
    const CaptureRecord &r = entry.second;
    for (int c : r.expected) {
      const bool whole = r.files.count(c) && r.files.at(c).size() >= 2;
      if (!whole && !r.failed.count(c)) return false;
    }
  }
  return true;
}

gboolean check_finished(gpointer data) {
  Host &h = *static_cast<Host *>(data);
  std::lock_guard<std::mutex> lock(h.m);
  if (!all_delivered(h) && now(h) < h.linger_until) return G_SOURCE_CONTINUE;
  g_main_loop_quit(h.loop);
  return G_SOURCE_REMOVE;
}

gboolean command_capture(gpointer data) {
  Host &h = *static_cast<Host *>(data);
  std::lock_guard<std::mutex> lock(h.m);
  if (h.commanded >= uint64_t(h.o.captures)) return G_SOURCE_REMOVE;
  RigMessage c;
  c.type = RigMessageType::Capture;
  c.id = h.next_id++;
  /* T on a fixed schedule, first T + n x interval: a timer that fires late on a busy host shortens
   * the lead, never the rate (GLib's timeouts do not catch up). A negative lead commands an
   * instant already past (the boards flag it late). */
  if (!GST_CLOCK_TIME_IS_VALID(h.first_t))
    h.first_t = GstClockTime(int64_t(now(h)) + int64_t(h.o.lead_ms * 1e6));
  c.t = h.first_t + GstClockTime(double(h.commanded) * h.o.interval_ms * 1e6);
  CaptureRecord &record = h.captures[c.id];
  record.t = c.t;
  for (auto &entry : h.boards) {
    if (!entry.second.present) continue;
    record.expected.insert(entry.second.camera);
    send_message(h.control.get(), entry.second.address.get(), c);
  }
  h.commanded++;
  if (h.commanded < uint64_t(h.o.captures)) return G_SOURCE_CONTINUE;
  /* the last one: stop once every file commanded is in (or its board failed it or went
   * missing), at the latest `linger` later */
  h.linger_until = now(h) + GstClockTime(h.o.linger_s * GST_SECOND);
  g_timeout_add(50, check_finished, &h);
  return G_SOURCE_REMOVE;
}

gboolean start_captures(gpointer data) {
  Host &h = *static_cast<Host *>(data);
  command_capture(data);
  if (h.o.captures > 1) g_timeout_add(guint(h.o.interval_ms), command_capture, data);
  return G_SOURCE_REMOVE;
}

/* The first capture `start_after` after the expected boards are ready (an event: their HELLO
 * ready=1), or after --join-timeout with those that are (said so). Called with h.m held. */
void schedule_captures(Host &h, const char *why) {
  if (h.captures_scheduled) return;
  h.captures_scheduled = true;
  if (h.join_timer) g_source_remove(h.join_timer);
  h.join_timer = 0;
  std::printf("laser3d-rig host: %s; first capture in %.1f s\n", why, h.o.start_after_s);
  std::fflush(stdout);
  g_timeout_add(guint(h.o.start_after_s * 1000), start_captures, &h);
}

int boards_present(const Host &h) {
  int n = 0;
  for (const auto &entry : h.boards) n += entry.second.present;
  return n;
}

gboolean on_join_timeout(gpointer data) {
  Host &h = *static_cast<Host *>(data);
  std::lock_guard<std::mutex> lock(h.m);
  h.join_timer = 0;
  const std::string why = "only " + std::to_string(boards_present(h)) + " of " +
                          std::to_string(h.o.expect_boards) + " boards joined within " +
                          std::to_string(int(h.o.join_timeout_s)) + " s";
  std::fprintf(stderr, "laser3d-rig host: %s: capturing without the others\n", why.c_str());
  schedule_captures(h, why.c_str());
  return G_SOURCE_REMOVE;
}

gboolean check_boards(gpointer data) {
  Host &h = *static_cast<Host *>(data);
  std::lock_guard<std::mutex> lock(h.m);
  const GstClockTime t = now(h);
  for (auto &entry : h.boards) {
    if (entry.second.present && t > entry.second.last_seen + kBoardTimeout) {
      entry.second.present = false;
      std::fprintf(stderr, "laser3d-rig host: board %s (camera %d) missing\n",
                   entry.first.c_str(), entry.second.camera);
      /* what it had not delivered is not coming */
      const int c = entry.second.camera;
      for (auto &capture : h.captures) {
        CaptureRecord &r = capture.second;
        if (r.expected.count(c) && !(r.files.count(c) && r.files.at(c).size() >= 2)) r.failed.insert(c);
      }
    }
  }
  return G_SOURCE_CONTINUE;
}

/* A new RTP source of a camera's rtpbin (its board started, or restarted): into the funnel. */
void on_rtp_source(GstElement *, GstPad *pad, gpointer data) {
  const ProbeTarget &t = *static_cast<const ProbeTarget *>(data);
  if (!g_str_has_prefix(GST_PAD_NAME(pad), "recv_rtp_src_")) return;
  GstElement *funnel =
      gst_bin_get_by_name(GST_BIN(t.host->previews), ("f" + std::to_string(t.camera)).c_str());
  GstPad *sink = gst_element_request_pad_simple(funnel, "sink_%u");
  if (gst_pad_link(pad, sink) != GST_PAD_LINK_OK)
    std::fprintf(stderr, "laser3d-rig host: camera %d: cannot link a new preview source\n", t.camera);
  gst_object_unref(sink);
  gst_object_unref(funnel);
}

/* A camera's RTCP from its board: the sender reports' (NTP, RTP) pairs. */
GstPadProbeReturn on_sender_report(GstPad *, GstPadProbeInfo *info, gpointer data) {
  const ProbeTarget &t = *static_cast<const ProbeTarget *>(data);
  for_each_rtcp_packet(info, [&t](GstRTCPPacket *packet) {
    if (gst_rtcp_packet_get_type(packet) != GST_RTCP_TYPE_SR) return;
    guint32 ssrc = 0, rtp = 0, packets = 0, octets = 0;
    guint64 ntp = 0;
    gst_rtcp_packet_sr_get_sender_info(packet, &ssrc, &ntp, &rtp, &packets, &octets);
    std::lock_guard<std::mutex> lock(t.host->m);
    Preview &p = t.host->preview[t.camera];
    p.have_sr = true;
    p.sr_clock = clock_from_ntp_format(ntp);
    p.sr_rtp = rtp;
    p.sr_ssrc = ssrc;
    p.sender_reports++;
  });
  return GST_PAD_PROBE_OK;
}

/* The RTP time of each frame, read off its packets before the depayloader (the frame then goes
 * to on_preview in this same streaming thread). */
GstPadProbeReturn on_preview_packet(GstPad *, GstPadProbeInfo *info, gpointer data) {
  const ProbeTarget &t = *static_cast<const ProbeTarget *>(data);
  GstBuffer *buffer = GST_PAD_PROBE_INFO_BUFFER(info);
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  if (buffer && gst_rtp_buffer_map(buffer, GST_MAP_READ, &rtp)) {
    const guint32 ts = gst_rtp_buffer_get_timestamp(&rtp);
    const guint32 ssrc = gst_rtp_buffer_get_ssrc(&rtp);
    gst_rtp_buffer_unmap(&rtp);
    std::lock_guard<std::mutex> lock(t.host->m);
    Preview &p = t.host->preview[t.camera];
    if (ssrc != p.frame_ssrc) {
      /* a new stream (the board restarted): rate and latency start again */
      p.arrivals.clear();
      p.latencies.clear();
      p.frame_ssrc = ssrc;
    }
    p.frame_rtp = ts;
  }
  return GST_PAD_PROBE_OK;
}

GstFlowReturn on_preview(GstAppSink *sink, gpointer data) {
  Host &h = *static_cast<Host *>(data);
  GstSample *sample = gst_app_sink_pull_sample(sink);
  if (!sample) return GST_FLOW_EOS;
  const int camera = GST_OBJECT_NAME(sink)[1] - '0';
  GstVideoInfo info;
  GstVideoFrame frame;
  if (camera >= 0 && camera < kRigCameras &&
      gst_video_info_from_caps(&info, gst_sample_get_caps(sample)) &&
      gst_video_frame_map(&frame, &info, gst_sample_get_buffer(sample), GST_MAP_READ)) {
    cv::Mat view(GST_VIDEO_INFO_HEIGHT(&info), GST_VIDEO_INFO_WIDTH(&info), CV_8UC1,
                 GST_VIDEO_FRAME_PLANE_DATA(&frame, 0), size_t(GST_VIDEO_FRAME_PLANE_STRIDE(&frame, 0)));
    std::lock_guard<std::mutex> lock(h.m);
    Preview &p = h.preview[camera];
    view.copyTo(p.last);
    p.last_arrival = now(h);
    p.arrivals.push_back(p.last_arrival);
    while (p.arrivals.front() + kRateWindow < p.last_arrival) p.arrivals.pop_front();
    if (p.have_sr && p.sr_ssrc == p.frame_ssrc) {
      /* end-to-end latency: the host's clock now minus the frame's capture time on the shared
       * clock (the SR's mapping, 90 kHz RTP clock; a signed difference survives the wrap) */
      const double capture_ns =
          double(p.sr_clock) + double(gint32(p.frame_rtp - p.sr_rtp)) * 1e9 / 90000.0;
      p.latencies.emplace_back(p.last_arrival, (double(p.last_arrival) - capture_ns) / 1e6);
      while (p.latencies.front().first + kRateWindow < p.last_arrival) p.latencies.pop_front();
    }
    p.frames++;
    gst_video_frame_unmap(&frame);
  }
  gst_sample_unref(sample);
  return GST_FLOW_OK;
}

/* Frames per second over the last kRateWindow (once a camera has sent that long); 0 when the
 * camera has sent nothing for a second. */
double preview_rate(const Preview &p, GstClockTime t) {
  if (p.arrivals.size() < 2 || t > p.last_arrival + GST_SECOND) return 0;
  const GstClockTime span = std::max<GstClockTime>(p.arrivals.back() - p.arrivals.front(),
                                                   kRateWindow - GST_SECOND / 2);
  return double(p.arrivals.size() - 1) / (double(span) / 1e9);
}

/* The '+': camera 3 top, 1 left, 0 centre, 2 right, 4 bottom (docs/rig.md). */
void compose(Host &h) {
  const int w = h.o.preview_width, hh = h.o.preview_height;
  cv::Mat canvas(3 * hh, 3 * w, CV_8UC1, cv::Scalar(32));
  const int col[kRigCameras] = {1, 0, 2, 1, 1}, row[kRigCameras] = {1, 1, 1, 0, 2};
  const GstClockTime t = now(h);
  for (int c = 0; c < kRigCameras; ++c) {
    cv::Mat tile = canvas(cv::Rect(col[c] * w, row[c] * hh, w, hh));
    const Preview &p = h.preview[c];
    const bool live = !p.last.empty() && t < p.last_arrival + GST_SECOND;
    char label[64];
    if (live) {
      if (p.last.size() == tile.size())
        p.last.copyTo(tile);
      else
        cv::resize(p.last, tile, tile.size(), 0, 0, cv::INTER_AREA);
      std::snprintf(label, sizeof label, "cam %d %.1f Hz", c, preview_rate(p, t));
    } else {
      tile.setTo(cv::Scalar(0));
      cv::line(tile, {0, 0}, {w - 1, hh - 1}, cv::Scalar(90), 1);
      cv::line(tile, {w - 1, 0}, {0, hh - 1}, cv::Scalar(90), 1);
      std::snprintf(label, sizeof label, "cam %d missing", c);
    }
    cv::rectangle(tile, cv::Rect(0, 0, w, 16), cv::Scalar(0), cv::FILLED);
    cv::putText(tile, label, {4, 12}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(255), 1, cv::LINE_AA);
  }
  h.composite = canvas;
}

gboolean refresh_composite(gpointer data) {
  Host &h = *static_cast<Host *>(data);
  std::lock_guard<std::mutex> lock(h.m);
  compose(h);
  if (h.display) {
    GstBuffer *buffer = gst_buffer_new_memdup(h.composite.data, h.composite.total());
    GstFlowReturn ret;
    g_signal_emit_by_name(h.display, "push-buffer", buffer, &ret);
    gst_buffer_unref(buffer);
  }
  return G_SOURCE_CONTINUE;
}

/* One rtpbin per board (docs/rig.md "Previews"): RTP on P + c, the board's RTCP sender reports
 * on P + 10 + c, the receiver reports back to the board's P + 20 + c (its address set when it
 * joins). reuse=false: a port another program holds is an error, not a shared stream. A board
 * that restarts sends a new RTP source (SSRC), which rtpbin gives a pad of its own: each goes
 * into the camera's funnel (on_rtp_source), none is left unlinked. */
std::string preview_pipeline(const HostOptions &o) {
  std::string d;
  for (int c = 0; c < kRigCameras; ++c) {
    const std::string n = std::to_string(c);
    d += "rtpbin name=rb" + n + " latency=" + std::to_string(o.preview_latency_ms) +
         "  udpsrc name=rtp" + n + " reuse=false port=" + std::to_string(o.preview_port + c) +
         " caps=\"application/x-rtp,media=video,clock-rate=90000,encoding-name=RAW,"
         "sampling=YCbCr-4:2:0,depth=(string)8,width=(string)" + std::to_string(o.preview_width) +
         ",height=(string)" + std::to_string(o.preview_height) +
         ",colorimetry=(string)BT601-5,payload=96\" ! rb" + n + ".recv_rtp_sink_0"
         "  udpsrc name=sr" + n + " reuse=false port=" + std::to_string(o.preview_port + 10 + c) +
         " caps=application/x-rtcp ! rb" + n + ".recv_rtcp_sink_0"
         "  rb" + n + ".send_rtcp_src_0 ! udpsink name=rr" + n + " host=127.0.0.1 port=" +
         std::to_string(o.preview_port + 20 + c) + " sync=false async=false"
         "  funnel name=f" + n + " ! rtpvrawdepay name=d" + n + " ! videoconvert ! video/x-raw,format=GRAY8 ! "
         "appsink name=p" + n + " sync=false async=false max-buffers=2 drop=true emit-signals=true  ";
  }
  return d;
}

gboolean on_bus(GstBus *, GstMessage *message, gpointer data) {
  Host &h = *static_cast<Host *>(data);
  if (GST_MESSAGE_TYPE(message) == GST_MESSAGE_ERROR) {
    std::fprintf(stderr, "laser3d-rig host: %s\n", error_line(message).c_str());
    h.exit_status = 1;
    g_main_loop_quit(h.loop);
  }
  return G_SOURCE_CONTINUE;
}

bool start_network(Host &h) {
  std::string error;
  h.clock = gst_system_clock_obtain();
  h.control = bind_udp(h.o.control_port, &error);
  if (!h.control) {
    std::fprintf(stderr, "laser3d-rig host: control %s\n", error.c_str());
    return false;
  }
  h.provider = gst_net_time_provider_new(h.clock, nullptr, h.o.clock_port);
  if (!h.provider) {
    std::fprintf(stderr, "laser3d-rig host: clock port %d: cannot serve the network clock (in use?)\n",
                 h.o.clock_port);
    return false;
  }
  h.files_listener = g_socket_listener_new();
  /* five boards open a connection per capture, ten captures a second: GIO's backlog of 10 fills
   * when the accepting thread is held up for a moment on a loaded machine, and a connection
   * whose SYN is dropped retries only after 1 s (then 3 s): the board's sending stalls */
  g_socket_listener_set_backlog(h.files_listener, 128);
  h.files_cancel = g_cancellable_new();
  GError *e = nullptr;
  /* IPv4, like the UDP sockets (add_inet_port may listen on IPv6 alone where the system's
   * dual-stack sockets are off, and the boards connect over IPv4) */
  GInetAddress *any = g_inet_address_new_any(G_SOCKET_FAMILY_IPV4);
  GSocketAddress *address = g_inet_socket_address_new(any, guint16(h.o.file_port));
  g_object_unref(any);
  const gboolean listening = g_socket_listener_add_address(
      h.files_listener, address, G_SOCKET_TYPE_STREAM, G_SOCKET_PROTOCOL_TCP, nullptr, nullptr, &e);
  g_object_unref(address);
  if (!listening) {
    std::fprintf(stderr, "laser3d-rig host: file port %d: %s\n", h.o.file_port, e->message);
    g_error_free(e);
    return false;
  }
  h.files_thread = std::thread(accept_file_streams, std::ref(h));
  GSource *source = g_socket_create_source(h.control.get(), G_IO_IN, nullptr);
  g_source_set_callback(source, G_SOURCE_FUNC(on_control), &h, nullptr);
  g_source_attach(source, nullptr);
  g_source_unref(source);
  h.base = now(h);
  return true;
}

bool start_previews(Host &h) {
  GError *e = nullptr;
  h.previews = gst_parse_launch(preview_pipeline(h.o).c_str(), &e);
  if (!h.previews || e) {
    std::fprintf(stderr, "laser3d-rig host: preview pipeline: %s\n", e ? e->message : "?");
    if (e) g_error_free(e);
    return false;
  }
  for (int c = 0; c < kRigCameras; ++c) {
    const std::string n = std::to_string(c);
    GstElement *sink = gst_bin_get_by_name(GST_BIN(h.previews), ("p" + n).c_str());
    g_signal_connect(sink, "new-sample", G_CALLBACK(on_preview), &h);
    gst_object_unref(sink);
    h.probe_targets[c] = {&h, c};
    auto probe = [&h, c](const std::string &element, const char *pad, GstPadProbeCallback callback) {
      GstElement *element_ptr = gst_bin_get_by_name(GST_BIN(h.previews), element.c_str());
      GstPad *p = gst_element_get_static_pad(element_ptr, pad);
      gst_pad_add_probe(p, GST_PAD_PROBE_TYPE_BUFFER, callback, &h.probe_targets[c], nullptr);
      gst_object_unref(p);
      gst_object_unref(element_ptr);
    };
    probe("sr" + n, "src", on_sender_report);
    probe("d" + n, "sink", on_preview_packet);
    GstElement *rtpbin = gst_bin_get_by_name(GST_BIN(h.previews), ("rb" + n).c_str());
    set_rtcp_interval(rtpbin, kPreviewRtcpInterval);
    g_signal_connect(rtpbin, "pad-added", G_CALLBACK(on_rtp_source), &h.probe_targets[c]);
    gst_object_unref(rtpbin);
  }
  GstBus *bus = gst_element_get_bus(h.previews);
  gst_bus_add_watch(bus, on_bus, &h);
  gst_object_unref(bus);
  if (!start_playing(h.previews, "laser3d-rig host: preview pipeline")) return false;
  if (h.o.display) {
    const std::string d = "appsrc name=plus is-live=true format=time do-timestamp=true "
                          "caps=video/x-raw,format=GRAY8,width=" + std::to_string(3 * h.o.preview_width) +
                          ",height=" + std::to_string(3 * h.o.preview_height) +
                          ",framerate=10/1 ! videoconvert ! autovideosink sync=false";
    GstElement *p = gst_parse_launch(d.c_str(), &e);
    if (!p || e) {
      std::fprintf(stderr, "laser3d-rig host: display: %s\n", e ? e->message : "?");
      if (e) g_error_free(e);
      return false;
    }
    h.display_pipeline = p;
    h.display = gst_bin_get_by_name(GST_BIN(p), "plus");
    gst_element_set_state(p, GST_STATE_PLAYING);
  }
  g_timeout_add(100, refresh_composite, &h);
  return true;
}

/* The report: stdout lines and (--report) a JSON file the tests read. */
void report(Host &h) {
  std::lock_guard<std::mutex> lock(h.m);
  std::string json = "{\n  \"base_ns\": " + std::to_string(h.base) + ",\n  \"captures\": [";
  uint64_t complete = 0;
  bool first = true;
  std::map<int, std::vector<int64_t>> board_offsets, board_rtts;
  for (const auto &entry : h.captures) {
    const CaptureRecord &r = entry.second;
    uint64_t lo = UINT64_MAX, hi = 0;
    std::string cams, whole;
    for (const auto &p : r.pts) {
      lo = std::min(lo, p.second);
      hi = std::max(hi, p.second);
      cams += (cams.empty() ? "" : ",") + std::to_string(p.first);
    }
    for (const auto &f : r.files)
      if (f.second.size() >= 2) whole += (whole.empty() ? "" : ",") + std::to_string(f.first);
    const double spread_ms = r.pts.empty() ? NAN : double(hi - lo) / 1e6;
    std::string missing, expected;
    for (int c : r.expected) expected += (expected.empty() ? "" : ",") + std::to_string(c);
    for (int c : r.expected)
      if (!r.files.count(c) || r.files.at(c).size() < 2) missing += " " + std::to_string(c);
    if (missing.empty() && !r.expected.empty()) complete++;
    std::printf("capture %06" PRIu64 ": cameras [%s] of %zu commanded, spread %.3f ms%s%s\n",
                entry.first, whole.c_str(), r.expected.size(), spread_ms,
                missing.empty() ? "" : ", missing:", missing.c_str());
    /* each board's clock at this capture (its sidecar): camera -> [offset, round trip] ns */
    std::string clock_json;
    for (const auto &c : r.clock) {
      clock_json += (clock_json.empty() ? "\"" : ", \"") + std::to_string(c.first) + "\": [" +
                    std::to_string(c.second.first) + ", " + std::to_string(c.second.second) + "]";
      board_offsets[c.first].push_back(c.second.first);
      board_rtts[c.first].push_back(c.second.second);
    }
    char row[512];
    std::snprintf(row, sizeof row,
                  "%s\n    {\"id\": %" PRIu64 ", \"t_ns\": %" PRIu64 ", \"expected\": [%s], "
                  "\"done\": [%s], \"files\": [%s], \"late\": %zu, \"spread_ns\": %" PRIu64 ", "
                  "\"last_file_after_t_ns\": %" PRId64 ", \"clock\": {",
                  first ? "" : ",", entry.first, uint64_t(r.t), expected.c_str(), cams.c_str(),
                  whole.c_str(), r.late.size(), r.pts.empty() ? 0 : hi - lo,
                  r.last_file ? int64_t(r.last_file) - int64_t(r.t) : int64_t(0));
    json += row + clock_json + "}}";
    first = false;
  }
  json += "\n  ],\n  \"boards_clock\": [";
  /* per board over the run: the median net-clock offset and round trip its captures recorded */
  for (int c = 0; c < kRigCameras; ++c) {
    auto median = [](std::vector<int64_t> v) {
      std::sort(v.begin(), v.end());
      return v[v.size() / 2];
    };
    const auto &o = board_offsets[c], &t = board_rtts[c];
    json += c ? ", " : "";
    if (o.empty()) {
      json += "null";
      continue;
    }
    json += "{\"camera\": " + std::to_string(c) + ", \"offset_median_ns\": " +
            std::to_string(median(o)) + ", \"rtt_median_ns\": " + std::to_string(median(t)) +
            ", \"captures\": " + std::to_string(o.size()) + "}";
    std::printf("board of camera %d: net clock offset median %.1f us, round trip median %.1f us "
                "over %zu captures\n", c, double(median(o)) / 1e3, double(median(t)) / 1e3, o.size());
  }
  json += "],\n  \"previews_hz\": [";
  std::string median_json, max_json, reports_json;
  for (int c = 0; c < kRigCameras; ++c) {
    const Preview &p = h.preview[c];
    char v[64];
    const double rate = preview_rate(p, now(h));
    std::snprintf(v, sizeof v, "%s%.3f", c ? ", " : "", rate);
    json += v;
    std::vector<double> ms;
    for (const auto &l : p.latencies) ms.push_back(l.second);
    std::sort(ms.begin(), ms.end());
    const std::string sep = c ? ", " : "";
    if (ms.empty()) {
      median_json += sep + "null";
      max_json += sep + "null";
    } else {
      std::snprintf(v, sizeof v, "%.3f", ms[ms.size() / 2]);
      median_json += sep + v;
      std::snprintf(v, sizeof v, "%.3f", ms.back());
      max_json += sep + v;
    }
    reports_json += sep + std::to_string(p.sender_reports);
    std::printf("preview cam %d: %.2f Hz over the last %.0f s (%" PRIu64 " frames), latency "
                "median %.1f ms, max %.1f ms; %" PRIu64 " RTCP sender reports\n",
                c, rate, double(kRateWindow) / 1e9, p.frames, ms.empty() ? NAN : ms[ms.size() / 2],
                ms.empty() ? NAN : ms.back(), p.sender_reports);
  }
  json += "],\n  \"preview_latency_median_ms\": [" + median_json +
          "],\n  \"preview_latency_max_ms\": [" + max_json + "],\n  \"sender_reports\": [" +
          reports_json;
  json += "],\n  \"malformed\": " + std::to_string(h.malformed) + ",\n  \"repeated_done\": " +
          std::to_string(h.repeated_done) + ",\n  \"bad_files\": " + std::to_string(h.bad_files) +
          "\n}\n";
  std::printf("%" PRIu64 " of %zu captures complete; %" PRIu64 " malformed messages\n", complete,
              h.captures.size(), h.malformed);
  std::string error;
  if (!h.o.report.empty() &&
      !write_file_atomically(h.o.report, [&json](FILE *f) { return std::fputs(json.c_str(), f) >= 0; }, &error))
    std::fprintf(stderr, "laser3d-rig host: %s\n", error.c_str());
  if (!h.o.preview_png.empty()) {
    compose(h);
    std::vector<uchar> png;
    cv::imencode(".png", h.composite, png);
    if (!write_file_atomically(h.o.preview_png, [&png](FILE *f) { return std::fwrite(png.data(), 1, png.size(), f) == png.size(); }, &error))
      std::fprintf(stderr, "laser3d-rig host: %s\n", error.c_str());
  }
}

}  // namespace

int run_host(const HostOptions &options) {
  /* OpenCV's own thread pool is not wanted in a program whose GStreamer streaming threads and
   * main loop share one lock around the composite (and the tiles are small) */
  cv::setNumThreads(0);
  Host h;
  h.o = options;
  h.loop = g_main_loop_new(nullptr, FALSE);
  g_unix_signal_add(SIGINT, on_stop, &h);
  g_unix_signal_add(SIGTERM, on_stop, &h);
  int status = 1;
  if (start_network(h) && start_previews(h)) {
    std::printf("laser3d-rig host: clock on port %d, base time %" PRIu64 " ns\n", h.o.clock_port,
                uint64_t(h.base));
    std::fflush(stdout);
    g_timeout_add(500, check_boards, &h);
    if (h.o.captures > 0) {
      h.join_timer = g_timeout_add(guint(h.o.join_timeout_s * 1000), on_join_timeout, &h);
    } else if (h.o.duration_s > 0) {
      g_timeout_add(guint(h.o.duration_s * 1000), on_stop, &h);
    }
    g_main_loop_run(h.loop);
    report(h);
    status = h.exit_status;
  }
  if (h.previews) {
    gst_element_set_state(h.previews, GST_STATE_NULL);
    gst_object_unref(h.previews);
  }
  if (h.display_pipeline) {
    gst_element_set_state(h.display_pipeline, GST_STATE_NULL);
    gst_object_unref(h.display);
    gst_object_unref(h.display_pipeline);
  }
  if (h.files_thread.joinable()) {
    g_cancellable_cancel(h.files_cancel);
    h.files_thread.join();
  }
  if (h.files_listener) {
    g_socket_listener_close(h.files_listener);
    g_object_unref(h.files_listener);
  }
  if (h.files_cancel) g_object_unref(h.files_cancel);
  if (h.provider) gst_object_unref(h.provider);
  if (h.clock) gst_object_unref(h.clock);
  g_main_loop_unref(h.loop);
  return status;
}

}  // namespace laser3d::rig
