// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/**
 * SECTION:element-rtppolardepay
 *
 * Reassembles X-LASER3D RTP packets (docs/rtp-payload.md) into `application/x-laser-profile`
 * and `application/x-point-cloud` buffers whose caps and records equal the sender's, bit for
 * bit. The caps come from the RTP caps (`caps` = base64 from the SDP fmtp line, `capsid`) or
 * in-band from the sender's caps packets, so a receiver without an SDP file decodes the stream
 * after at most one `config-interval` of the sender.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 udpsrc port=5000 caps="application/x-rtp, media=application, \
 *     clock-rate=90000, encoding-name=X-LASER3D, payload=96" ! rtppolardepay ! \
 *     pointcloudsink format=csv location=-
 * ]|
 *
 * Properties, caps, formulas, errors and more examples: docs/elements/rtppolardepay.md (the one
 * documentation source; gst-inspect-1.0 rtppolardepay gives the one-line property summaries).
 */
#include "gstrtppolardepay.h"

#include "polar_rtp_format.h"

#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>

#include <gst/rtp/gstrtpbuffer.h>

#include <cstdlib>
#include <deque>
#include <memory>
#include <string>
#include <vector>

GST_DEBUG_CATEGORY_STATIC(gst_rtp_polar_depay_debug);
#define GST_CAT_DEFAULT gst_rtp_polar_depay_debug

using namespace laser3d;
using namespace laser3d::rtp;

namespace {

enum class PartialMode { Drop = 0, Fill = 1 };
enum class TimestampMode { Rtp = 0, Sender = 1 };

constexpr guint kDefaultStatsIntervalMs = 1000;

struct DepaySettings {
  PartialMode partial = PartialMode::Fill;
  guint max_samples = kDefaultMaxSamples;
  double min_received = kDefaultMinReceived;
  guint stats_interval_ms = kDefaultStatsIntervalMs;
  TimestampMode timestamps = TimestampMode::Rtp;
};

/* Streaming-thread state. */
struct DepayState {
  Depacketizer depacketizer;
  std::string current_caps;
  std::vector<Frame> frames;
  Counters posted;
  gint64 last_stats_us = 0;
  /* The base class keeps a timestamp/x-ntp meta only on the first packet of an RTP timestamp,
   * which may be a caps packet: remember the last packets that carried reference metas. */
  std::deque<std::pair<uint32_t, BufferPtr>> reference_packets;
};
constexpr size_t kReferencePackets = 4;

struct CounterProperty {
  const char *name, *nick, *blurb;
  uint64_t Counters::*member;
};

/* Order = property ids PROP_FIRST_COUNTER + index; also the fields of the stats message. */
const CounterProperty kCounterProperties[] = {
    {"frames", "Frames", "Frames pushed downstream (complete, or filled with partial=fill)",
     &Counters::frames},
    {"frames-incomplete", "Incomplete frames",
     "Frames that missed records (dropped or filled, see partial)",
     &Counters::frames_incomplete},
    {"frames-lost", "Lost frames", "Frames of which not a single packet arrived",
     &Counters::frames_lost},
    {"packets", "Packets", "RTP packets received", &Counters::packets},
    {"packets-lost", "Lost packets",
     "RTP sequence numbers never received",
     &Counters::packets_lost},
    {"packets-duplicated", "Duplicated packets", "Packets received more than once",
     &Counters::packets_duplicated},
    {"packets-reordered", "Reordered packets",
     "Packets that arrived after a higher sequence number", &Counters::packets_reordered},
    {"packets-late", "Late packets",
     "Packets of frames already finished: counted, never merged", &Counters::packets_late},
    {"packets-malformed", "Malformed packets",
     "Packets refused as truncated, inconsistent or oversized",
     &Counters::packets_malformed},
    {"packets-no-caps", "Packets without caps",
     "Record packets skipped because their caps are not known yet",
     &Counters::packets_no_caps},
    {"frames-sparse", "Sparse frames",
     "Incomplete frames dropped in fill mode because fewer than min-received of their records "
     "arrived",
     &Counters::frames_sparse},
    {"packets-other-source", "Packets of another source",
     "Valid packets of an SSRC other than the sender's, held until it proves a new sender "
     "(4 in a row)",
     &Counters::packets_other_source},
};
constexpr guint kCounterCount = G_N_ELEMENTS(kCounterProperties);

}  // namespace

struct _GstRtpPolarDepay {
  GstRTPBaseDepayload parent;
  DepaySettings settings; /* guarded by the object lock */
  Counters published;     /* guarded by the object lock */
  DepayState state;       /* streaming thread */
};

enum {
  PROP_0,
  PROP_PARTIAL,
  PROP_MAX_SAMPLES,
  PROP_MIN_RECEIVED,
  PROP_STATS_INTERVAL,
  PROP_TIMESTAMPS,
  PROP_FIRST_COUNTER,
};

#define GST_TYPE_RTP_POLAR_DEPAY_PARTIAL (rtp_polar_depay_partial_get_type())
LASER3D_DEFINE_ENUM_TYPE(rtp_polar_depay_partial_get_type, "GstRtpPolarDepayPartial",
      {int(PartialMode::Drop), "Drop frames that missed packets", "drop"},
      {int(PartialMode::Fill), "Emit them with the lost records NaN and flagged lost", "fill"})

#define GST_TYPE_RTP_POLAR_DEPAY_TIMESTAMPS (rtp_polar_depay_timestamps_get_type())
LASER3D_DEFINE_ENUM_TYPE(rtp_polar_depay_timestamps_get_type, "GstRtpPolarDepayTimestamps",
      {int(TimestampMode::Rtp),
       "Receiver timestamps from the RTP timestamps (rtpbin / jitterbuffer, RTCP-synced)", "rtp"},
      {int(TimestampMode::Sender), "The sender's PTS, unchanged (for recording)", "sender"})

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE(
    "sink", GST_PAD_SINK, GST_PAD_ALWAYS,
    GST_STATIC_CAPS("application/x-rtp, media = (string) application, "
                    "clock-rate = (int) 90000, encoding-name = (string) X-LASER3D"));

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE(
    "src", GST_PAD_SRC, GST_PAD_ALWAYS,
    GST_STATIC_CAPS(LASER3D_PROFILE_CAPS "; " LASER3D_CLOUD_CAPS));

static GstStaticCaps sender_pts_caps = GST_STATIC_CAPS("timestamp/x-laser3d-sender-pts");

#define gst_rtp_polar_depay_parent_class parent_class
G_DEFINE_TYPE(GstRtpPolarDepay, gst_rtp_polar_depay, GST_TYPE_RTP_BASE_DEPAYLOAD);
GST_ELEMENT_REGISTER_DEFINE(rtppolardepay, "rtppolardepay", GST_RANK_SECONDARY,
                            GST_TYPE_RTP_POLAR_DEPAY);

static void gst_rtp_polar_depay_set_property(GObject *object, guint prop_id,
                                             const GValue *value, GParamSpec *pspec) {
  GstRtpPolarDepay *self = GST_RTP_POLAR_DEPAY(object);
  GST_OBJECT_LOCK(self);
  switch (prop_id) {
    case PROP_PARTIAL: self->settings.partial = PartialMode(g_value_get_enum(value)); break;
    case PROP_MAX_SAMPLES: self->settings.max_samples = g_value_get_uint(value); break;
    case PROP_MIN_RECEIVED: self->settings.min_received = g_value_get_double(value); break;
    case PROP_STATS_INTERVAL: self->settings.stats_interval_ms = g_value_get_uint(value); break;
    case PROP_TIMESTAMPS: self->settings.timestamps = TimestampMode(g_value_get_enum(value)); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
}

static void gst_rtp_polar_depay_get_property(GObject *object, guint prop_id, GValue *value,
                                             GParamSpec *pspec) {
  GstRtpPolarDepay *self = GST_RTP_POLAR_DEPAY(object);
  GST_OBJECT_LOCK(self);
  if (prop_id >= PROP_FIRST_COUNTER && prop_id < PROP_FIRST_COUNTER + kCounterCount) {
    g_value_set_uint64(value, self->published.*kCounterProperties[prop_id - PROP_FIRST_COUNTER].member);
    GST_OBJECT_UNLOCK(self);
    return;
  }
  switch (prop_id) {
    case PROP_PARTIAL: g_value_set_enum(value, int(self->settings.partial)); break;
    case PROP_MAX_SAMPLES: g_value_set_uint(value, self->settings.max_samples); break;
    case PROP_MIN_RECEIVED: g_value_set_double(value, self->settings.min_received); break;
    case PROP_STATS_INTERVAL: g_value_set_uint(value, self->settings.stats_interval_ms); break;
    case PROP_TIMESTAMPS: g_value_set_enum(value, int(self->settings.timestamps)); break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
  GST_OBJECT_UNLOCK(self);
}

static GstStructure *stats_structure(const Counters &c, bool eos) {
  GstStructure *s = gst_structure_new_empty("rtppolardepay-stats");
  for (const CounterProperty &p : kCounterProperties)
    gst_structure_set(s, p.name, G_TYPE_UINT64, guint64(c.*p.member), nullptr);
  gst_structure_set(s, "eos", G_TYPE_BOOLEAN, gboolean(eos), nullptr);
  return s;
}

static bool same_counters(const Counters &a, const Counters &b) {
  for (const CounterProperty &p : kCounterProperties)
    if (a.*p.member != b.*p.member) return false;
  return true;
}

/* Publishes the counters for the properties and posts a stats message when due. */
static void update_stats(GstRtpPolarDepay *self, bool eos) {
  DepayState &st = self->state;
  const Counters &c = st.depacketizer.counters();
  GST_OBJECT_LOCK(self);
  self->published = c;
  const guint interval_ms = self->settings.stats_interval_ms;
  GST_OBJECT_UNLOCK(self);
  const gint64 now = g_get_monotonic_time();
  bool post = eos;
  if (!post && interval_ms > 0 && !same_counters(c, st.posted))
    post = now - st.last_stats_us >= gint64(interval_ms) * 1000;
  if (!post) return;
  st.posted = c;
  st.last_stats_us = now;
  gst_element_post_message(GST_ELEMENT(self),
                           gst_message_new_element(GST_OBJECT(self), stats_structure(c, eos)));
}

static void free_records(gpointer data) {
  std::unique_ptr<std::vector<uint8_t>> owned(static_cast<std::vector<uint8_t> *>(data));
}

/* The frame's records become the output buffer's memory (no copy). */
static GstBuffer *wrap_records(std::vector<uint8_t> &&records) {
  if (records.empty()) return gst_buffer_new();
  auto storage = std::make_unique<std::vector<uint8_t>>(std::move(records));
  uint8_t *data = storage->data();
  const gsize size = storage->size();
  return gst_buffer_new_wrapped_full(GstMemoryFlags(0), data, size, 0, size, storage.release(),
                                     free_records);
}

static void copy_reference_metas(GstBuffer *from, GstBuffer *to) {
  gpointer state = nullptr;
  while (GstMeta *meta = gst_buffer_iterate_meta_filtered(
             from, &state, GST_REFERENCE_TIMESTAMP_META_API_TYPE)) {
    auto *ref = reinterpret_cast<GstReferenceTimestampMeta *>(meta);
    gst_buffer_add_reference_timestamp_meta(to, ref->reference, ref->timestamp, ref->duration);
  }
}

static GstFlowReturn push_frames(GstRtpPolarDepay *self, TimestampMode timestamps) {
  DepayState &st = self->state;
  GstRTPBaseDepayload *depay = GST_RTP_BASE_DEPAYLOAD(self);
  GstFlowReturn ret = GST_FLOW_OK;
  for (Frame &frame : st.frames) {
    if (ret != GST_FLOW_OK) break;
    if (frame.stream->caps_string != st.current_caps) {
      GST_INFO_OBJECT(self, "output caps %s", frame.stream->caps_string.c_str());
      if (!gst_pad_set_caps(GST_RTP_BASE_DEPAYLOAD_SRCPAD(depay), frame.stream->caps.get())) {
        GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                          ("rtppolardepay: downstream refused the stream's caps %s",
                           frame.stream->caps_string.c_str()),
                          (nullptr));
        ret = GST_FLOW_NOT_NEGOTIATED;
        break;
      }
      st.current_caps = frame.stream->caps_string;
    }
    GstBuffer *out = wrap_records(std::move(frame.records));
    const GstClockTime arrival =
        frame.origin ? GST_BUFFER_PTS(frame.origin.get()) : GST_CLOCK_TIME_NONE;
    const GstClockTime sender_pts = frame.pts == kNoTime ? GST_CLOCK_TIME_NONE : frame.pts;
    const GstClockTime duration =
        frame.duration == kNoTime ? GST_CLOCK_TIME_NONE : frame.duration;
    const GstClockTime pts = timestamps == TimestampMode::Sender ? sender_pts : arrival;
    GST_BUFFER_PTS(out) = pts;
    GST_BUFFER_DURATION(out) = duration;
    if (frame.flags & kHdrDtsIsPts) GST_BUFFER_DTS(out) = pts;
    GST_BUFFER_FLAG_SET(out, buffer_flags_from_header(frame.flags));
    if (frame.discont) GST_BUFFER_FLAG_SET(out, GST_BUFFER_FLAG_DISCONT);
    if (frame.filled) GST_BUFFER_FLAG_SET(out, GST_BUFFER_FLAG_CORRUPTED);
    if (frame.origin) copy_reference_metas(frame.origin.get(), out);
    if (!gst_buffer_get_meta(out, GST_REFERENCE_TIMESTAMP_META_API_TYPE)) {
      for (const auto &[rtp_timestamp, packet] : st.reference_packets)
        if (rtp_timestamp == frame.rtp_timestamp && packet.get() != frame.origin.get())
          copy_reference_metas(packet.get(), out);
    }
    if (GST_CLOCK_TIME_IS_VALID(sender_pts)) {
      CapsPtr reference(gst_static_caps_get(&sender_pts_caps));
      gst_buffer_add_reference_timestamp_meta(out, reference.get(), sender_pts, duration);
    }
    GST_LOG_OBJECT(self, "frame %u: %u records%s", frame.number, frame.total,
                   frame.filled ? " (filled)" : "");
    ret = gst_rtp_base_depayload_push(depay, out);
  }
  st.frames.clear();
  return ret;
}

static void snapshot_settings(GstRtpPolarDepay *self, Depacketizer::Config *config,
                              TimestampMode *timestamps) {
  GST_OBJECT_LOCK(self);
  config->max_samples = self->settings.max_samples;
  config->fill = self->settings.partial == PartialMode::Fill;
  config->min_received = self->settings.min_received;
  *timestamps = self->settings.timestamps;
  GST_OBJECT_UNLOCK(self);
}

/* Caps the sink template refuses, named (watch_caps_refusals: before the pad's own check). */
static std::string sink_caps_refusal(GstElement *, GstCaps *caps) {
  CapsPtr accepted(gst_static_pad_template_get_caps(&sink_template));
  if (gst_caps_can_intersect(caps, accepted.get())) return "";
  return describe_caps_refusal("rtppolardepay: unsupported input", caps, accepted.get());
}

/* A refusal found in set_caps: posted once for these caps (they come again with every packet). */
#define REFUSE_CAPS(...)                                                                        \
  do {                                                                                          \
    GCharPtr why_(g_strdup_printf(__VA_ARGS__));                                                \
    post_caps_refusal(GST_ELEMENT(self), GST_RTP_BASE_DEPAYLOAD_SINKPAD(depay), caps, why_.get()); \
    return FALSE;                                                                               \
  } while (0)

static gboolean gst_rtp_polar_depay_set_caps(GstRTPBaseDepayload *depay, GstCaps *caps) {
  GstRtpPolarDepay *self = GST_RTP_POLAR_DEPAY(depay);
  const GstStructure *s = gst_caps_get_structure(caps, 0);
  gint clock_rate = kClockRate;
  if (gst_structure_get_int(s, "clock-rate", &clock_rate) && clock_rate != kClockRate) {
    REFUSE_CAPS("rtppolardepay: clock-rate %d; X-LASER3D uses 90000", clock_rate);
  }
  depay->clock_rate = kClockRate;
  const gchar *encoded = gst_structure_get_string(s, "caps");
  if (!encoded) return TRUE; /* in-band caps only */

  guint id = 0;
  if (const gchar *text = gst_structure_get_string(s, "capsid")) {
    gchar *end = nullptr;
    const guint64 parsed = g_ascii_strtoull(text, &end, 10);
    if (end == text || *end || parsed > 255) {
      REFUSE_CAPS("rtppolardepay: capsid '%s' is not a number in [0, 255]", text);
    }
    id = guint(parsed);
  } else {
    gint value = 0;
    if (gst_structure_get_int(s, "capsid", &value) && value >= 0 && value <= 255) id = guint(value);
  }
  Depacketizer::Config config;
  TimestampMode timestamps;
  snapshot_settings(self, &config, &timestamps);
  std::string why = "the caps field is not base64";
  auto text = decode_caps_from_sdp(encoded);
  StreamPtr stream = text ? describe_stream_string(*text, config.max_samples, &why) : nullptr;
  if (!stream) {
    REFUSE_CAPS("rtppolardepay: the 'caps' field of the RTP caps (SDP fmtp) is unusable: %s",
                why.c_str());
  }
  self->state.depacketizer.set_out_of_band_caps(uint8_t(id), stream);
  GST_INFO_OBJECT(self, "caps id %u from the RTP caps: %s", id, stream->caps_string.c_str());
  return TRUE;
}
#undef REFUSE_CAPS

static GstBuffer *gst_rtp_polar_depay_process(GstRTPBaseDepayload *depay, GstRTPBuffer *rtp) {
  GstRtpPolarDepay *self = GST_RTP_POLAR_DEPAY(depay);
  DepayState &st = self->state;
  Depacketizer::Config config;
  TimestampMode timestamps;
  snapshot_settings(self, &config, &timestamps);
  st.depacketizer.configure(config);

  PacketInfo info;
  info.ssrc = gst_rtp_buffer_get_ssrc(rtp);
  info.seq = gst_rtp_buffer_get_seq(rtp);
  info.rtp_timestamp = gst_rtp_buffer_get_timestamp(rtp);
  info.marker = gst_rtp_buffer_get_marker(rtp);
  info.buffer = rtp->buffer;
  const auto *payload = static_cast<const uint8_t *>(gst_rtp_buffer_get_payload(rtp));
  const guint size = gst_rtp_buffer_get_payload_len(rtp);

  if (gst_buffer_get_meta(rtp->buffer, GST_REFERENCE_TIMESTAMP_META_API_TYPE)) {
    st.reference_packets.emplace_back(info.rtp_timestamp, BufferPtr(gst_buffer_ref(rtp->buffer)));
    if (st.reference_packets.size() > kReferencePackets) st.reference_packets.pop_front();
  }
  const PacketError error = st.depacketizer.push(info, payload, size, &st.frames);
  if (error != PacketError::None)
    GST_DEBUG_OBJECT(self, "packet %u refused: %s", info.seq, describe(error));
  push_frames(self, timestamps);
  update_stats(self, false);
  return nullptr;
}

static gboolean gst_rtp_polar_depay_handle_event(GstRTPBaseDepayload *depay, GstEvent *event) {
  GstRtpPolarDepay *self = GST_RTP_POLAR_DEPAY(depay);
  DepayState &st = self->state;
  switch (GST_EVENT_TYPE(event)) {
    case GST_EVENT_EOS: {
      Depacketizer::Config config;
      TimestampMode timestamps;
      snapshot_settings(self, &config, &timestamps);
      st.depacketizer.configure(config);
      st.depacketizer.drain(&st.frames);
      push_frames(self, timestamps);
      update_stats(self, true);
      break;
    }
    case GST_EVENT_FLUSH_STOP:
      st.depacketizer.reset();
      st.frames.clear();
      break;
    default: break;
  }
  return GST_RTP_BASE_DEPAYLOAD_CLASS(parent_class)->handle_event(depay, event);
}

static gboolean gst_rtp_polar_depay_packet_lost(GstRTPBaseDepayload *depay, GstEvent *event) {
  GstRtpPolarDepay *self = GST_RTP_POLAR_DEPAY(depay);
  GST_OBJECT_LOCK(self);
  const bool fill = self->settings.partial == PartialMode::Fill;
  GST_OBJECT_UNLOCK(self);
  /* With partial=fill the frame itself (NaN records) covers the time: no GAP event. */
  if (fill) return TRUE;
  return GST_RTP_BASE_DEPAYLOAD_CLASS(parent_class)->packet_lost(depay, event);
}

static void reset_state(GstRtpPolarDepay *self) {
  destroy_member(&self->state);
  construct_member(&self->state);
  GST_OBJECT_LOCK(self);
  self->published = Counters();
  GST_OBJECT_UNLOCK(self);
}

static GstStateChangeReturn gst_rtp_polar_depay_change_state(GstElement *element,
                                                             GstStateChange transition) {
  GstRtpPolarDepay *self = GST_RTP_POLAR_DEPAY(element);
  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED) reset_state(self);
  GstStateChangeReturn ret = GST_ELEMENT_CLASS(parent_class)->change_state(element, transition);
  if (transition == GST_STATE_CHANGE_PAUSED_TO_READY) {
    /* Keep the counters readable after the pipeline stopped; free the frames. */
    self->state.depacketizer.reset();
    self->state.frames.clear();
  }
  return ret;
}

static void gst_rtp_polar_depay_finalize(GObject *object) {
  GstRtpPolarDepay *self = GST_RTP_POLAR_DEPAY(object);
  destroy_member(&self->settings);
  destroy_member(&self->published);
  destroy_member(&self->state);
  G_OBJECT_CLASS(parent_class)->finalize(object);
}

static void gst_rtp_polar_depay_init(GstRtpPolarDepay *self) {
  construct_member(&self->settings);
  construct_member(&self->published);
  construct_member(&self->state);
  /* We account for reordering and duplicates ourselves: let every packet through the base
   * class (its default drops packets older than the last one silently). */
  g_object_set(self, "max-reorder", 0, nullptr);
  watch_caps_refusals(GST_RTP_BASE_DEPAYLOAD_SINKPAD(self), sink_caps_refusal);
}

static void gst_rtp_polar_depay_class_init(GstRtpPolarDepayClass *klass) {
  GObjectClass *gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS(klass);
  GstRTPBaseDepayloadClass *depay_class = GST_RTP_BASE_DEPAYLOAD_CLASS(klass);

  gobject_class->set_property = gst_rtp_polar_depay_set_property;
  gobject_class->get_property = gst_rtp_polar_depay_get_property;
  gobject_class->finalize = gst_rtp_polar_depay_finalize;

  g_object_class_install_property(
      gobject_class, PROP_PARTIAL,
      g_param_spec_enum("partial", "Partial frames",
                        "Frames that missed packets: drop them, or fill the lost records with NaN",
                        GST_TYPE_RTP_POLAR_DEPAY_PARTIAL, int(PartialMode::Fill),
                        kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_MAX_SAMPLES,
      g_param_spec_uint("max-samples", "Max samples",
                        "Largest frame accepted, in records; bounds the receiver's memory",
                        1, guint(kMaxRecords), kDefaultMaxSamples, kParamReadWriteReady));
  g_object_class_install_property(
      gobject_class, PROP_MIN_RECEIVED,
      g_param_spec_double("min-received", "Minimum received fraction",
                          "partial=fill: drop a frame of which fewer than this fraction of the "
                          "records arrived",
                          0.0, 1.0, kDefaultMinReceived, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_STATS_INTERVAL,
      g_param_spec_uint("stats-interval", "Stats interval",
                        "Milliseconds between statistics messages; 0 = only at EOS",
                        0, 3600000, kDefaultStatsIntervalMs, kParamReadWritePlaying));
  g_object_class_install_property(
      gobject_class, PROP_TIMESTAMPS,
      g_param_spec_enum("timestamps", "Timestamps",
                        "Output PTS: the receiver's (from RTP) or the sender's unchanged (recording)",
                        GST_TYPE_RTP_POLAR_DEPAY_TIMESTAMPS, int(TimestampMode::Rtp),
                        kParamReadWritePlaying));
  for (guint i = 0; i < kCounterCount; ++i) {
    const CounterProperty &p = kCounterProperties[i];
    g_object_class_install_property(
        gobject_class, PROP_FIRST_COUNTER + i,
        g_param_spec_uint64(p.name, p.nick, p.blurb, 0, G_MAXUINT64, 0, kParamReadable));
  }

  gst_element_class_add_static_pad_template(element_class, &sink_template);
  gst_element_class_add_static_pad_template(element_class, &src_template);
  gst_element_class_set_static_metadata(
      element_class, "RTP laser profile / point cloud depayloader",
      "Codec/Depayloader/Network/RTP",
      "Reassembles X-LASER3D RTP packets into application/x-laser-profile and "
      "application/x-point-cloud buffers, bit-exact; lost records NaN or frame dropped; "
      "reordering, duplicates and hostile packets counted; allocation bounded by max-samples",
      "gst-laser3d developers");
  gst_type_mark_as_plugin_api(GST_TYPE_RTP_POLAR_DEPAY_PARTIAL, GstPluginAPIFlags(0));
  gst_type_mark_as_plugin_api(GST_TYPE_RTP_POLAR_DEPAY_TIMESTAMPS, GstPluginAPIFlags(0));

  element_class->change_state = GST_DEBUG_FUNCPTR(gst_rtp_polar_depay_change_state);
  depay_class->set_caps = GST_DEBUG_FUNCPTR(gst_rtp_polar_depay_set_caps);
  depay_class->process_rtp_packet = GST_DEBUG_FUNCPTR(gst_rtp_polar_depay_process);
  depay_class->handle_event = GST_DEBUG_FUNCPTR(gst_rtp_polar_depay_handle_event);
  depay_class->packet_lost = GST_DEBUG_FUNCPTR(gst_rtp_polar_depay_packet_lost);

  GST_DEBUG_CATEGORY_INIT(gst_rtp_polar_depay_debug, "rtppolardepay", 0,
                          "X-LASER3D RTP depayloader");
}
