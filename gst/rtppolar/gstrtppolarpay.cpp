// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/**
 * SECTION:element-rtppolarpay
 *
 * Puts `application/x-laser-profile` and `application/x-point-cloud` buffers into RTP packets of
 * the X-LASER3D payload format (docs/rtp-payload.md): every record bit-exact, records never
 * split across packets (a lost packet is a known sample range), at most `mtu` bytes per packet,
 * the marker bit on a frame's last packet, the 90 kHz RTP timestamp from the PTS and the
 * sender's PTS, duration and buffer flags in every packet.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 laserscenesrc scene=pipe is-live=true ! polarmap ! laserpeak ! \
 *     rtppolarpay ! udpsink host=127.0.0.1 port=5000
 * ]|
 *
 * Properties, caps, formulas, errors and more examples: docs/elements/rtppolarpay.md (the one
 * documentation source; gst-inspect-1.0 rtppolarpay gives the one-line property summaries).
 */
#include "gstrtppolarpay.h"

#include "caps_text.h"
#include "polar_rtp_format.h"

#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>

#include <gst/rtp/gstrtpbuffer.h>

#include <algorithm>
#include <cstring>
#include <string>

GST_DEBUG_CATEGORY_STATIC(gst_rtp_polar_pay_debug);
#define GST_CAT_DEFAULT gst_rtp_polar_pay_debug

using namespace laser3d;
using namespace laser3d::rtp;

namespace {

constexpr gint kDefaultConfigInterval = 1;

struct PaySettings {
  gint config_interval_s = kDefaultConfigInterval;
};

/* Streaming-thread state (set_caps and handle_buffer run in the streaming thread). */
struct PayState {
  StreamPtr stream;
  uint8_t caps_id = 0;
  bool caps_pending = true;
  GstClockTime last_config_pts = GST_CLOCK_TIME_NONE;
  gint64 last_config_us = 0; /* monotonic, for buffers without PTS */
  uint32_t frame = 0;
};

}  // namespace

struct _GstRtpPolarPay {
  GstRTPBasePayload parent;
  PaySettings settings; /* guarded by the object lock */
  PayState state;
};

enum { PROP_0, PROP_CONFIG_INTERVAL, PROP_MTU };

static GstStaticPadTemplate sink_template = GST_STATIC_PAD_TEMPLATE(
    "sink", GST_PAD_SINK, GST_PAD_ALWAYS,
    GST_STATIC_CAPS(LASER3D_PROFILE_CAPS "; " LASER3D_CLOUD_CAPS));

static GstStaticPadTemplate src_template = GST_STATIC_PAD_TEMPLATE(
    "src", GST_PAD_SRC, GST_PAD_ALWAYS,
    GST_STATIC_CAPS("application/x-rtp, media = (string) application, "
                    "payload = (int) " GST_RTP_PAYLOAD_DYNAMIC_STRING ", "
                    "clock-rate = (int) 90000, encoding-name = (string) X-LASER3D"));

#define gst_rtp_polar_pay_parent_class parent_class
G_DEFINE_TYPE(GstRtpPolarPay, gst_rtp_polar_pay, GST_TYPE_RTP_BASE_PAYLOAD);
GST_ELEMENT_REGISTER_DEFINE(rtppolarpay, "rtppolarpay", GST_RANK_SECONDARY,
                            GST_TYPE_RTP_POLAR_PAY);

static void gst_rtp_polar_pay_set_property(GObject *object, guint prop_id, const GValue *value,
                                           GParamSpec *pspec) {
  GstRtpPolarPay *self = GST_RTP_POLAR_PAY(object);
  switch (prop_id) {
    case PROP_CONFIG_INTERVAL:
      GST_OBJECT_LOCK(self);
      self->settings.config_interval_s = g_value_get_int(value);
      GST_OBJECT_UNLOCK(self);
      break;
    case PROP_MTU: /* the base class's field, which it reads */
      GST_OBJECT_LOCK(self);
      GST_RTP_BASE_PAYLOAD_MTU(self) = g_value_get_uint(value);
      GST_OBJECT_UNLOCK(self);
      break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
}

static void gst_rtp_polar_pay_get_property(GObject *object, guint prop_id, GValue *value,
                                           GParamSpec *pspec) {
  GstRtpPolarPay *self = GST_RTP_POLAR_PAY(object);
  switch (prop_id) {
    case PROP_CONFIG_INTERVAL:
      GST_OBJECT_LOCK(self);
      g_value_set_int(value, self->settings.config_interval_s);
      GST_OBJECT_UNLOCK(self);
      break;
    case PROP_MTU:
      GST_OBJECT_LOCK(self);
      g_value_set_uint(value, GST_RTP_BASE_PAYLOAD_MTU(self));
      GST_OBJECT_UNLOCK(self);
      break;
    default: G_OBJECT_WARN_INVALID_PROPERTY_ID(object, prop_id, pspec); break;
  }
}

static gboolean gst_rtp_polar_pay_set_caps(GstRTPBasePayload *payload, GstCaps *caps) {
  GstRtpPolarPay *self = GST_RTP_POLAR_PAY(payload);
  std::string why;
  StreamPtr stream = describe_stream(caps, &why);
  if (!stream) {
    CapsPtr accepted(gst_static_pad_template_get_caps(&sink_template));
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("%s", describe_caps_refusal("rtppolarpay", caps, accepted.get()).c_str()),
                      ("%s", why.c_str()));
    return FALSE;
  }
  /* What the receivers would refuse is refused here, with the reason, instead of a stream no
   * receiver decodes: the 16 KiB limit and the caps grammar (caps_text.h). */
  if (stream->caps_string.size() > kMaxCapsBytes || !parse_caps_text(stream->caps_string, &why)) {
    if (stream->caps_string.size() > kMaxCapsBytes)
      why = "the caps string is " + std::to_string(stream->caps_string.size()) +
            " bytes; receivers accept at most " + std::to_string(kMaxCapsBytes);
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION,
                      ("rtppolarpay: caps rtppolardepay cannot receive: %s", why.c_str()),
                      ("caps %s", stream->caps_string.c_str()));
    return FALSE;
  }
  PayState &st = self->state;
  if (!st.stream || st.stream->caps_string != stream->caps_string) {
    st.caps_id = uint8_t(st.caps_id + 1);
    st.caps_pending = true;
    GST_INFO_OBJECT(self, "caps id %u: %s", st.caps_id, stream->caps_string.c_str());
  }
  st.stream = stream;
  const std::string encoded = encode_caps_for_sdp(stream->caps_string);
  const std::string id = std::to_string(st.caps_id);
  return gst_rtp_base_payload_set_outcaps(payload, "caps", G_TYPE_STRING, encoded.c_str(),
                                          "capsid", G_TYPE_STRING, id.c_str(), nullptr);
}

/* A packet: RTP header + our header (+ `extra` bytes of payload space for caps fragments). */
static GstBuffer *new_packet(GstRtpPolarPay *self, const PayloadHeader &header, bool marker,
                             const uint8_t *extra, size_t extra_size) {
  GstBuffer *out = gst_rtp_base_payload_allocate_output_buffer(
      GST_RTP_BASE_PAYLOAD(self), guint(kPayloadHeaderSize + extra_size), 0, 0);
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  if (!gst_rtp_buffer_map(out, GST_MAP_WRITE, &rtp)) {
    gst_buffer_unref(out);
    return nullptr;
  }
  auto *data = static_cast<uint8_t *>(gst_rtp_buffer_get_payload(&rtp));
  write_header(header, data);
  if (extra_size) std::memcpy(data + kPayloadHeaderSize, extra, extra_size);
  gst_rtp_buffer_set_marker(&rtp, marker);
  gst_rtp_buffer_unmap(&rtp);
  if (marker) GST_BUFFER_FLAG_SET(out, GST_BUFFER_FLAG_MARKER);
  return out;
}

static bool config_due(GstRtpPolarPay *self, GstBuffer *buffer, gint interval_s) {
  PayState &st = self->state;
  if (st.caps_pending || interval_s < 0) return true;
  if (interval_s == 0) return false;
  const GstClockTime pts = GST_BUFFER_PTS(buffer);
  const GstClockTime interval = GstClockTime(interval_s) * GST_SECOND;
  if (GST_CLOCK_TIME_IS_VALID(pts) && GST_CLOCK_TIME_IS_VALID(st.last_config_pts))
    return pts < st.last_config_pts || pts - st.last_config_pts >= interval;
  return g_get_monotonic_time() - st.last_config_us >= gint64(interval / GST_USECOND);
}

static GstFlowReturn gst_rtp_polar_pay_handle_buffer(GstRTPBasePayload *payload,
                                                     GstBuffer *buffer) {
  GstRtpPolarPay *self = GST_RTP_POLAR_PAY(payload);
  BufferPtr input(buffer);
  PayState &st = self->state;
  if (!st.stream) {
    GST_ELEMENT_ERROR(self, CORE, NEGOTIATION, ("rtppolarpay: received a buffer before caps"),
                      (nullptr));
    return GST_FLOW_NOT_NEGOTIATED;
  }
  const StreamDescription &stream = *st.stream;
  const gsize bytes = gst_buffer_get_size(buffer);
  const gsize count = bytes / stream.record_size;
  if (bytes % stream.record_size != 0 || count > gsize(kMaxRecords) ||
      (stream.fixed_count && count != stream.records)) {
    GST_ELEMENT_ERROR(self, STREAM, FORMAT,
                      ("rtppolarpay: buffer of %" G_GSIZE_FORMAT " bytes does not match the caps "
                       "(%s%u records of %u bytes)",
                       bytes, stream.fixed_count ? "" : "a whole number of, at most ",
                       stream.fixed_count ? stream.records : uint32_t(kMaxRecords),
                       unsigned(stream.record_size)),
                      ("caps %s", stream.caps_string.c_str()));
    return GST_FLOW_ERROR;
  }
  const uint32_t mtu = GST_RTP_BASE_PAYLOAD_MTU(self);
  const uint32_t per_packet = records_per_packet(mtu, stream.record_size);
  if (per_packet == 0) {
    GST_ELEMENT_ERROR(self, RESOURCE, SETTINGS,
                      ("rtppolarpay: mtu=%u is too small: %s records need mtu >= %u", mtu,
                       to_string(stream.media), min_mtu(stream.record_size)),
                      (nullptr));
    return GST_FLOW_ERROR;
  }
  GST_OBJECT_LOCK(self);
  const gint interval_s = self->settings.config_interval_s;
  GST_OBJECT_UNLOCK(self);

  PayloadHeader header;
  header.media = stream.media;
  header.caps_id = st.caps_id;
  header.frame = st.frame;
  header.pts = GST_BUFFER_PTS_IS_VALID(buffer) ? GST_BUFFER_PTS(buffer) : kNoTime;
  header.duration = GST_BUFFER_DURATION_IS_VALID(buffer) ? GST_BUFFER_DURATION(buffer) : kNoTime;

  const bool send_caps = config_due(self, buffer, interval_s);
  const uint32_t caps_chunk = mtu - uint32_t(kRtpHeaderSize + kPayloadHeaderSize);
  const size_t caps_bytes = stream.caps_string.size();
  const guint data_packets = guint(std::max<gsize>(1, (count + per_packet - 1) / per_packet));
  const guint caps_packets = send_caps ? guint((caps_bytes + caps_chunk - 1) / caps_chunk) : 0;
  GstBufferList *list = gst_buffer_list_new_sized(data_packets + caps_packets);

  auto stamp = [&](GstBuffer *packet) {
    GST_BUFFER_PTS(packet) = GST_BUFFER_PTS(buffer);
    GST_BUFFER_DTS(packet) = GST_BUFFER_DTS(buffer);
    gst_buffer_list_add(list, packet);
  };
  bool ok = true;
  if (send_caps) {
    /* In-band caps (docs/rtp-payload.md section 4): byte fragments of the caps string. */
    PayloadHeader caps = header;
    caps.kind = PacketKind::Caps;
    caps.unit_size = 1;
    caps.total = uint32_t(caps_bytes);
    const auto *text = reinterpret_cast<const uint8_t *>(stream.caps_string.data());
    for (size_t offset = 0; offset < caps_bytes && ok; offset += caps_chunk) {
      caps.first = uint32_t(offset);
      const size_t n = std::min<size_t>(caps_chunk, caps_bytes - offset);
      GstBuffer *packet = new_packet(self, caps, false, text + offset, n);
      ok = packet != nullptr;
      if (ok) stamp(packet);
    }
    st.caps_pending = false;
    st.last_config_pts = GST_BUFFER_PTS(buffer);
    st.last_config_us = g_get_monotonic_time();
  }

  header.kind = PacketKind::Records;
  header.unit_size = stream.record_size;
  header.total = uint32_t(count);
  header.flags = header_flags_from_buffer(buffer);
  uint32_t first = 0;
  do {
    const uint32_t n = std::min<uint32_t>(per_packet, uint32_t(count) - first);
    header.first = first;
    const bool last = first + n == count;
    GstBuffer *packet = new_packet(self, header, last, nullptr, 0);
    ok = packet != nullptr;
    if (!ok) break;
    if (n) {
      /* Zero copy: the packet references the input's memory. */
      GstBuffer *records = gst_buffer_copy_region(
          buffer, GST_BUFFER_COPY_MEMORY, size_t(first) * stream.record_size,
          size_t(n) * stream.record_size);
      packet = gst_buffer_append(packet, records);
    }
    stamp(packet);
    first += n;
  } while (first < count);

  if (!ok) {
    gst_buffer_list_unref(list);
    GST_ELEMENT_ERROR(self, RESOURCE, FAILED, ("rtppolarpay: cannot map an output packet"),
                      (nullptr));
    return GST_FLOW_ERROR;
  }
  GST_LOG_OBJECT(self, "frame %u: %" G_GSIZE_FORMAT " records in %u packets%s", st.frame, count,
                 data_packets, send_caps ? " + caps" : "");
  st.frame++;
  return gst_rtp_base_payload_push_list(payload, list);
}

static gboolean gst_rtp_polar_pay_sink_event(GstRTPBasePayload *payload, GstEvent *event) {
  GstRtpPolarPay *self = GST_RTP_POLAR_PAY(payload);
  if (GST_EVENT_TYPE(event) == GST_EVENT_FLUSH_STOP) self->state.caps_pending = true;
  return GST_RTP_BASE_PAYLOAD_CLASS(parent_class)->sink_event(payload, event);
}

static GstStateChangeReturn gst_rtp_polar_pay_change_state(GstElement *element,
                                                           GstStateChange transition) {
  GstRtpPolarPay *self = GST_RTP_POLAR_PAY(element);
  if (transition == GST_STATE_CHANGE_READY_TO_PAUSED) {
    self->state.caps_pending = true;
    self->state.last_config_pts = GST_CLOCK_TIME_NONE;
  }
  return GST_ELEMENT_CLASS(parent_class)->change_state(element, transition);
}

static void gst_rtp_polar_pay_finalize(GObject *object) {
  GstRtpPolarPay *self = GST_RTP_POLAR_PAY(object);
  destroy_member(&self->settings);
  destroy_member(&self->state);
  G_OBJECT_CLASS(parent_class)->finalize(object);
}

static void gst_rtp_polar_pay_init(GstRtpPolarPay *self) {
  construct_member(&self->settings);
  construct_member(&self->state);
  gst_rtp_base_payload_set_options(GST_RTP_BASE_PAYLOAD(self), "application", TRUE,
                                   kEncodingName, kClockRate);
}

static void gst_rtp_polar_pay_class_init(GstRtpPolarPayClass *klass) {
  GObjectClass *gobject_class = G_OBJECT_CLASS(klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS(klass);
  GstRTPBasePayloadClass *payload_class = GST_RTP_BASE_PAYLOAD_CLASS(klass);

  gobject_class->set_property = gst_rtp_polar_pay_set_property;
  gobject_class->get_property = gst_rtp_polar_pay_get_property;
  gobject_class->finalize = gst_rtp_polar_pay_finalize;

  g_object_class_install_property(
      gobject_class, PROP_CONFIG_INTERVAL,
      g_param_spec_int("config-interval", "Caps re-send interval",
                       "Seconds of stream time between in-band caps packets; 0 = at start and on change, -1 = every frame",
                       -1, 3600, kDefaultConfigInterval, kParamReadWritePlaying));

  /* GstRTPBasePayload's mtu starts at 28 (an RTP header and 16 bytes), which carries none of our
   * packets: the same property with our least, the 48 header bytes and one 16-byte profile
   * sample (a cloud point, 20 bytes, needs 68: refused when the caps say clouds). The base
   * class's pspec is shared with every payloader, so it is shadowed here, not edited. */
  {
    GParamSpec *base = g_object_class_find_property(gobject_class, "mtu");
    const GParamSpecUInt *base_uint = G_PARAM_SPEC_UINT(base);
    g_object_class_install_property(
        gobject_class, PROP_MTU,
        g_param_spec_uint("mtu", "MTU",
                          "Largest RTP packet in bytes, header included; 64 = one profile sample per packet, clouds need 68",
                          min_mtu(uint16_t(sizeof(laser3d::ProfileSample))), base_uint->maximum,
                          base_uint->default_value, kParamReadWrite));
  }

  gst_element_class_add_static_pad_template(element_class, &sink_template);
  gst_element_class_add_static_pad_template(element_class, &src_template);
  gst_element_class_set_static_metadata(
      element_class, "RTP laser profile / point cloud payloader", "Codec/Payloader/Network/RTP",
      "Payloads application/x-laser-profile and application/x-point-cloud buffers as X-LASER3D "
      "RTP packets: lossless, MTU-fragmented on record boundaries, in-band and SDP caps, "
      "sender timestamps in every packet",
      "gst-laser3d developers");

  element_class->change_state = GST_DEBUG_FUNCPTR(gst_rtp_polar_pay_change_state);
  payload_class->set_caps = GST_DEBUG_FUNCPTR(gst_rtp_polar_pay_set_caps);
  payload_class->handle_buffer = GST_DEBUG_FUNCPTR(gst_rtp_polar_pay_handle_buffer);
  payload_class->sink_event = GST_DEBUG_FUNCPTR(gst_rtp_polar_pay_sink_event);

  GST_DEBUG_CATEGORY_INIT(gst_rtp_polar_pay_debug, "rtppolarpay", 0,
                          "X-LASER3D RTP payloader");
}
