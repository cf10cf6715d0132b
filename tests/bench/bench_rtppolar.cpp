/* bench-rtppolar: cost of rtppolarpay + rtppolardepay per frame (720-sample profile, 720-point
 * cloud) beside baselines measured in the same run, and end-to-end latency over loopback UDP.
 *
 *   1. per frame, in process (GstHarness "pay ! depay", push one buffer, pull it back):
 *        ours          rtppolarpay ! rtppolardepay
 *        rtpgst        rtpgstpay ! rtpgstdepay (GStreamer's generic buffer payloader)
 *        memcpy        copying the frame's bytes once (the memory floor)
 *      plus the two halves of ours alone (payloader; depayloader on prebuilt packets).
 *   2. latency: appsrc ! pay ! udpsink 127.0.0.1  ->  udpsrc ! depay ! appsink in one process,
 *      frames paced 5 ms apart; send-to-receive time per frame (median, p99, max), for ours and
 *      for rtpgstpay/rtpgstdepay.
 *
 * Usage: bench-rtppolar [frames=3000] [latency-frames=600]; GST_PLUGIN_PATH must reach the
 * rtppolar plugin (meson devenv, or tests/bench/run.sh). Ratios matter, not absolutes. */
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>

#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>
#include <gst/check/gstharness.h>
#include <gst/gst.h>

#include "polar_rtp_format.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <vector>

using namespace laser3d;
using Clock = std::chrono::steady_clock;

namespace {

struct Media {
  const char *name;
  CapsPtr caps;
  size_t bytes;
};

Media profile_media() {
  ProfileInfo info;
  info.samples = 720;
  info.geometry = ProfileGeometry::Polar;
  info.image_width = 720;
  info.image_height = 256;
  info.fps_n = 30;
  info.polar = PolarGrid{320, 240, 20, 0.75, 0, 0.5};
  info.intrinsics = Intrinsics{375.5, 375.5, 319.5, 239.5};
  return {"profile 720", CapsPtr(info.to_caps()), 720 * sizeof(ProfileSample)};
}

Media cloud_media() {
  CloudInfo info;
  info.points = 720;
  info.fps_n = 30;
  return {"cloud 720", CapsPtr(info.to_caps()), 720 * sizeof(CloudPoint)};
}

GstBuffer *frame_buffer(size_t bytes, int i) {
  GstBuffer *b = gst_buffer_new_allocate(nullptr, bytes, nullptr);
  GstMapInfo map;
  gst_buffer_map(b, &map, GST_MAP_WRITE);
  for (size_t k = 0; k < bytes; ++k) map.data[k] = uint8_t(k * 7 + i);
  gst_buffer_unmap(b, &map);
  GST_BUFFER_PTS(b) = GstClockTime(i) * 33333333;
  GST_BUFFER_DURATION(b) = 33333333;
  return b;
}

double elapsed_us(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

/* us per frame through a "pay ! depay" harness; the input buffers are made beforehand. */
double chain_us(const char *description, const Media &m, int frames) {
  GstHarness *h = gst_harness_new_parse(description);
  gst_harness_set_src_caps(h, gst_caps_ref(m.caps.get()));
  /* one input buffer, pushed again and again (neither payloader writes to it): the figure is
   * the elements' cost, not the making of test data */
  GstBuffer *input = frame_buffer(m.bytes, 1);
  for (int i = 0; i < 100; ++i) { /* warm up */
    gst_harness_push(h, gst_buffer_ref(input));
    gst_buffer_unref(gst_harness_pull(h));
  }
  const auto t0 = Clock::now();
  for (int i = 0; i < frames; ++i) {
    gst_harness_push(h, gst_buffer_ref(input));
    GstBuffer *out = gst_harness_pull(h);
    if (!out || gst_buffer_get_size(out) != m.bytes) {
      std::fprintf(stderr, "bench: %s lost a frame\n", description);
      std::exit(1);
    }
    gst_buffer_unref(out);
  }
  const auto t1 = Clock::now();
  gst_buffer_unref(input);
  gst_harness_teardown(h);
  return elapsed_us(t0, t1) / frames;
}

/* The wire-format library alone (rtppolar_format_dep): prebuilt packets of one frame through
 * the Depacketizer, no GStreamer in the loop. */
double format_only_us(const Media &m, int frames) {
  using namespace laser3d::rtp;
  StreamPtr stream = describe_stream(m.caps.get());
  const uint16_t rs = stream->record_size;
  const uint32_t total = uint32_t(m.bytes / rs), per = records_per_packet(1400, rs);
  std::vector<uint8_t> records(m.bytes, 7);
  std::vector<std::vector<uint8_t>> packets;
  for (uint32_t first = 0; first < total; first += per) {
    const uint32_t n = std::min(per, total - first);
    PayloadHeader h;
    h.media = stream->media;
    h.caps_id = 1;
    h.unit_size = rs;
    h.total = total;
    h.first = first;
    std::vector<uint8_t> p(kPayloadHeaderSize + size_t(n) * rs);
    write_header(h, p.data());
    std::memcpy(p.data() + kPayloadHeaderSize, records.data() + size_t(first) * rs, size_t(n) * rs);
    packets.push_back(std::move(p));
  }
  Depacketizer d;
  d.set_out_of_band_caps(1, stream);
  std::vector<Frame> out;
  uint16_t seq = 0;
  const auto t0 = Clock::now();
  for (int f = 0; f < frames; ++f) {
    for (size_t k = 0; k < packets.size(); ++k) {
      auto &p = packets[k];
      p[4] = uint8_t(f >> 24), p[5] = uint8_t(f >> 16), p[6] = uint8_t(f >> 8), p[7] = uint8_t(f);
      PacketInfo info;
      info.seq = seq++;
      info.marker = k + 1 == packets.size();
      d.push(info, p.data(), p.size(), &out);
    }
    if (out.size() != 1) std::exit(1);
    out.clear();
  }
  const auto t1 = Clock::now();
  return elapsed_us(t0, t1) / frames;
}

double pay_only_us(const Media &m, int frames, std::vector<GstBuffer *> *packets_out,
                   GstCaps **rtp_caps) {
  GstHarness *h = gst_harness_new("rtppolarpay");
  g_object_set(h->element, "config-interval", 0, nullptr);
  gst_harness_set_src_caps(h, gst_caps_ref(m.caps.get()));
  std::vector<GstBuffer *> in;
  for (int i = 0; i < frames; ++i) in.push_back(frame_buffer(m.bytes, i));
  const auto t0 = Clock::now();
  for (int i = 0; i < frames; ++i) {
    gst_harness_push(h, in[i]);
    while (GstBuffer *p = gst_harness_try_pull(h)) packets_out->push_back(p);
  }
  const auto t1 = Clock::now();
  *rtp_caps = gst_pad_get_current_caps(h->sinkpad);
  gst_harness_teardown(h);
  return elapsed_us(t0, t1) / frames;
}

double depay_only_us(const std::vector<GstBuffer *> &packets, GstCaps *rtp_caps, int frames) {
  GstHarness *h = gst_harness_new("rtppolardepay");
  g_object_set(h->element, "stats-interval", 0u, nullptr);
  gst_harness_set_src_caps(h, gst_caps_ref(rtp_caps));
  const auto t0 = Clock::now();
  int got = 0;
  for (GstBuffer *p : packets) {
    gst_harness_push(h, gst_buffer_ref(p));
    while (GstBuffer *out = gst_harness_try_pull(h)) {
      got++;
      gst_buffer_unref(out);
    }
  }
  const auto t1 = Clock::now();
  gst_harness_teardown(h);
  if (got != frames) {
    std::fprintf(stderr, "bench: depayloader returned %d of %d frames\n", got, frames);
    std::exit(1);
  }
  return elapsed_us(t0, t1) / frames;
}

double memcpy_us(size_t bytes, int frames) {
  std::vector<uint8_t> a(bytes, 1), b(bytes);
  volatile uint8_t sink = 0;
  const auto t0 = Clock::now();
  for (int i = 0; i < frames * 10; ++i) {
    a[size_t(i) % bytes] = uint8_t(i);
    std::memcpy(b.data(), a.data(), bytes);
    asm volatile("" : : "r"(b.data()) : "memory"); /* the copy must happen every time */
    sink = sink + b[size_t(i * 13) % bytes];
  }
  const auto t1 = Clock::now();
  return elapsed_us(t0, t1) / (frames * 10);
}

struct Latency {
  double median, p99, max;
  int received;
};

/* Send-to-receive latency through real UDP sockets on 127.0.0.1. */
Latency loopback_latency(const char *pay, const char *depay, const char *encoding,
                         const Media &m, int frames, int port) {
  char send_desc[512], recv_desc[768];
  std::snprintf(send_desc, sizeof send_desc,
                "appsrc name=src format=time ! %s ! udpsink host=127.0.0.1 port=%d sync=false "
                "async=false",
                pay, port);
  std::snprintf(recv_desc, sizeof recv_desc,
                "udpsrc port=%d buffer-size=4194304 caps=\"application/x-rtp, "
                "media=application, clock-rate=90000, encoding-name=%s, payload=96\" ! %s ! "
                "appsink name=sink sync=false emit-signals=true",
                port, encoding, depay);
  GstElement *sender = gst_parse_launch(send_desc, nullptr);
  GstElement *receiver = gst_parse_launch(recv_desc, nullptr);
  if (!sender || !receiver) {
    std::fprintf(stderr, "bench: cannot build the loopback pipelines\n");
    std::exit(1);
  }
  struct Shared {
    std::mutex lock;
    std::map<GstClockTime, Clock::time_point> sent;
    std::vector<double> latency_us;
  } shared;
  GstElement *sink = gst_bin_get_by_name(GST_BIN(receiver), "sink");
  g_signal_connect(sink, "new-sample", G_CALLBACK(+[](GstElement *s, gpointer data) {
                     auto *sh = static_cast<Shared *>(data);
                     GstSample *sample = gst_app_sink_pull_sample(GST_APP_SINK(s));
                     const auto now = Clock::now();
                     /* rtppolardepay keeps the sender PTS in a meta; rtpgstdepay has none, so
                      * match by the frame's first byte (the frame index mod 256). */
                     GstBuffer *b = gst_sample_get_buffer(sample);
                     guint8 first = 0;
                     gst_buffer_extract(b, 0, &first, 1);
                     std::lock_guard<std::mutex> g(sh->lock);
                     for (auto it = sh->sent.begin(); it != sh->sent.end(); ++it) {
                       if (uint8_t(it->first) == first) {
                         sh->latency_us.push_back(elapsed_us(it->second, now));
                         sh->sent.erase(it);
                         break;
                       }
                     }
                     gst_sample_unref(sample);
                     return GST_FLOW_OK;
                   }),
                   &shared);
  gst_object_unref(sink);
  gst_element_set_state(receiver, GST_STATE_PLAYING);
  gst_element_set_state(sender, GST_STATE_PLAYING);
  gst_element_get_state(receiver, nullptr, nullptr, GST_SECOND);
  GstElement *src = gst_bin_get_by_name(GST_BIN(sender), "src");
  g_object_set(src, "caps", m.caps.get(), nullptr);
  g_usleep(200000);
  for (int i = 0; i < frames; ++i) {
    GstBuffer *b = frame_buffer(m.bytes, 0);
    GstMapInfo map;
    gst_buffer_map(b, &map, GST_MAP_WRITE);
    map.data[0] = uint8_t(i); /* the frame's tag */
    gst_buffer_unmap(b, &map);
    {
      std::lock_guard<std::mutex> g(shared.lock);
      shared.sent[GstClockTime(i)] = Clock::now();
    }
    gst_app_src_push_buffer(GST_APP_SRC(src), b);
    g_usleep(5000);
  }
  g_usleep(300000);
  gst_element_set_state(sender, GST_STATE_NULL);
  gst_element_set_state(receiver, GST_STATE_NULL);
  gst_object_unref(src);
  gst_object_unref(sender);
  gst_object_unref(receiver);
  std::vector<double> v = shared.latency_us;
  std::sort(v.begin(), v.end());
  if (v.empty()) return {0, 0, 0, 0};
  return {v[v.size() / 2], v[std::min(v.size() - 1, size_t(double(v.size()) * 0.99))], v.back(),
          int(v.size())};
}

}  // namespace

/* One figure only, for valgrind --tool=callgrind: run it with two frame counts and divide the
 * difference of the instruction totals by the difference of the counts (docs/benchmarks.md). */
int run_one(const std::string &what, const std::string &media, int frames) {
  const Media m = media == "cloud" ? cloud_media() : profile_media();
  if (what == "ours") {
    chain_us("rtppolarpay ! rtppolardepay", m, frames);
  } else if (what == "rtpgst") {
    chain_us("rtpgstpay ! rtpgstdepay", m, frames);
  } else if (what == "format") {
    format_only_us(m, frames);
  } else if (what == "memcpy") {
    memcpy_us(m.bytes, (frames + 9) / 10);
  } else {
    std::fprintf(stderr, "bench: --one ours|rtpgst|format|memcpy profile|cloud FRAMES\n");
    return 2;
  }
  return 0;
}

int main(int argc, char **argv) {
  gst_init(&argc, &argv);
  if (argc == 5 && std::string(argv[1]) == "--one") return run_one(argv[2], argv[3], std::atoi(argv[4]));
  const int frames = argc > 1 ? std::atoi(argv[1]) : 3000;
  const int latency_frames = argc > 2 ? std::atoi(argv[2]) : 600;
  if (!gst_element_factory_find("rtppolarpay")) {
    std::fprintf(stderr, "bench: rtppolarpay not found (set GST_PLUGIN_PATH)\n");
    return 1;
  }
  std::printf("# bench-rtppolar: %d frames per figure, one thread per element\n", frames);
  std::printf("%-12s %-34s %10s %10s\n", "media", "what", "us/frame", "vs rtpgst");
  for (const Media &m : {profile_media(), cloud_media()}) {
    const double ours = chain_us("rtppolarpay ! rtppolardepay", m, frames);
    const double gst = chain_us("rtpgstpay ! rtpgstdepay", m, frames);
    const double copy = memcpy_us(m.bytes, frames);
    const double format = format_only_us(m, frames);
    /* the depayloader alone, on packets made beforehand (the payloader alone is not shown: a
     * harness collecting its 9-11 packets per frame costs more than the payloader) */
    std::vector<GstBuffer *> packets;
    GstCaps *rtp_caps = nullptr;
    pay_only_us(m, frames, &packets, &rtp_caps);
    const double depay = depay_only_us(packets, rtp_caps, frames);
    for (GstBuffer *p : packets) gst_buffer_unref(p);
    gst_caps_unref(rtp_caps);
    std::printf("%-12s %-34s %10.2f %10.2f\n", m.name, "rtppolarpay ! rtppolardepay", ours, ours / gst);
    std::printf("%-12s %-34s %10.2f %10.2f\n", m.name, "  rtppolardepay alone", depay, depay / gst);
    std::printf("%-12s %-34s %10.2f %10.2f\n", m.name, "  reassembly library alone", format, format / gst);
    std::printf("%-12s %-34s %10.2f %10.2f\n", m.name, "rtpgstpay ! rtpgstdepay (baseline)", gst, 1.0);
    std::printf("%-12s %-34s %10.2f %10.2f\n", m.name, "memcpy of the frame (floor)", copy, copy / gst);
  }
  std::printf("\n# loopback UDP latency, send (appsrc push) to receive (appsink), %d frames 5 ms apart\n",
              latency_frames);
  std::printf("%-12s %-28s %9s %10s %9s %9s\n", "media", "payloader", "received", "median us",
              "p99 us", "max us");
  const int port = 20000 + int(g_random_int_range(0, 20000));
  for (const Media &m : {profile_media(), cloud_media()}) {
    const Latency ours = loopback_latency("rtppolarpay", "rtppolardepay", "X-LASER3D", m,
                                          latency_frames, port);
    const Latency gst = loopback_latency("rtpgstpay", "rtpgstdepay", "X-GST", m,
                                         latency_frames, port + 2);
    std::printf("%-12s %-28s %9d %10.1f %9.1f %9.1f\n", m.name, "rtppolarpay/depay",
                ours.received, ours.median, ours.p99, ours.max);
    std::printf("%-12s %-28s %9d %10.1f %9.1f %9.1f\n", m.name, "rtpgstpay/depay (baseline)",
                gst.received, gst.median, gst.p99, gst.max);
  }
  return 0;
}
