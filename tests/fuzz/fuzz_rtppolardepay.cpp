// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* libFuzzer target: hostile packet streams into rtppolardepay (GstHarness, like GStreamer's
 * ci/fuzzing targets push data through appsrc ! element ! fakesink).
 *
 * Input: one option byte, then chunks [control:1][length:2 big-endian][bytes]. The control byte
 * picks how the chunk becomes an RTP packet: as our payload under a generated RTP header
 * (marker bit, sequence step +1/0/-1/+3, timestamp step, SSRC switch) or as a raw RTP packet.
 * A chunk with control bit 0x40 is read by the caps grammar (caps_grammar.h) instead: the caps
 * string it yields travels as an in-band caps packet (caps id, media type and a split into two
 * fragments from the chunk's first byte).
 * Options: partial=drop|fill, whether the RTP caps carry SDP caps (a valid string, or with
 * option 0x20 one from the caps grammar over the first chunk), max-samples, timestamps.
 *
 * Invariants checked on every output buffer (abort = finding): its caps parse as laser3d media
 * caps, its size is a whole number of records and equals the caps' record count when fixed,
 * and it is never larger than max-samples records. */
#include "fuzz_common.h"
#include "fuzz_input.h"

#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>

#include <gst/check/gstharness.h>
#include <gst/rtp/gstrtpbuffer.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

using namespace laser3d;

namespace {

/* RTP caps with, when asked, a caps string in base64 as an SDP would carry it (id 1): a valid
 * 720-sample profile, or `sdp_text` when not empty. */
GstCaps *rtp_caps(bool with_sdp_caps, const std::string &sdp_text) {
  GstCaps *caps = gst_caps_from_string(
      "application/x-rtp, media=(string)application, clock-rate=(int)90000, "
      "encoding-name=(string)X-LASER3D, payload=(int)96");
  if (with_sdp_caps) {
    std::string text = sdp_text;
    if (text.empty()) {
      text = fuzz::valid_profile_caps_text();
    }
    GCharPtr b64(g_base64_encode(reinterpret_cast<const guchar *>(text.data()), text.size()));
    gst_caps_set_simple(caps, "caps", G_TYPE_STRING, b64.get(), "capsid", G_TYPE_STRING, "1",
                        nullptr);
  }
  return caps;
}

void check_output(GstHarness *h, guint max_samples) {
  while (GstBuffer *b = gst_harness_try_pull(h)) {
    CapsPtr caps(gst_pad_get_current_caps(h->sinkpad));
    if (!caps) laser3d::fuzz::fail("buffer without caps");
    const gsize size = gst_buffer_get_size(b);
    const GstStructure *s = gst_caps_get_structure(caps.get(), 0);
    if (gst_structure_has_name(s, kProfileMediaType)) {
      auto info = ProfileInfo::from_caps(caps.get());
      if (!info) laser3d::fuzz::fail("profile caps that media.h refuses");
      if (size != info->buffer_size()) laser3d::fuzz::fail("profile size != samples x 16");
    } else {
      auto info = CloudInfo::from_caps(caps.get());
      if (!info) laser3d::fuzz::fail("cloud caps that media.h refuses");
      if (!info->accepts_size(size)) laser3d::fuzz::fail("cloud size disagrees with the caps");
    }
    if (size > gsize(max_samples) * sizeof(CloudPoint)) laser3d::fuzz::fail("over max-samples");
    gst_buffer_unref(b);
  }
}

/* One chunk as an RTP packet: raw (control 0x80) or our payload under a generated header. */
void push_packet(GstHarness *h, uint8_t control, const std::vector<uint8_t> &payload,
                 uint16_t *seq, uint32_t *timestamp, uint32_t *ssrc) {
  const size_t length = payload.size();
  GstBuffer *packet = nullptr;
  if (control & 0x80) {
    /* raw RTP, as received from the network */
    packet = gst_buffer_new_allocate(nullptr, length, nullptr);
    if (length) gst_buffer_fill(packet, 0, payload.data(), length);
    GstRTPBuffer check = GST_RTP_BUFFER_INIT;
    if (!gst_rtp_buffer_map(packet, GST_MAP_READ, &check)) {
      gst_buffer_unref(packet);
      return; /* udpsrc/rtpbin would not pass it on either */
    }
    gst_rtp_buffer_unmap(&check);
  } else {
    static const int kSeqStep[] = {1, 0, -1, 3};
    *seq = uint16_t(*seq + kSeqStep[(control >> 1) & 3]);
    if (control & 8) *timestamp += 3000;
    if (control & 16) *ssrc ^= 0x5a5a;
    packet = gst_rtp_buffer_new_allocate(guint(length), 0, 0);
    GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
    gst_rtp_buffer_map(packet, GST_MAP_WRITE, &rtp);
    gst_rtp_buffer_set_payload_type(&rtp, 96);
    gst_rtp_buffer_set_seq(&rtp, *seq);
    gst_rtp_buffer_set_timestamp(&rtp, *timestamp);
    gst_rtp_buffer_set_ssrc(&rtp, *ssrc);
    gst_rtp_buffer_set_marker(&rtp, control & 1);
    if (length) std::memcpy(gst_rtp_buffer_get_payload(&rtp), payload.data(), length);
    gst_rtp_buffer_unmap(&rtp);
  }
  GST_BUFFER_PTS(packet) = GstClockTime(*timestamp) * 100000 / 9;
  gst_harness_push(h, packet);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int *, char ***) {
  laser3d::fuzz::init_gstreamer();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 1) return 0;
  const uint8_t options = data[0];
  static const guint kMaxSamples[] = {16, 1000, 262144, 4194304};
  const guint max_samples = kMaxSamples[(options >> 2) & 3];

  GstHarness *h = gst_harness_new("rtppolardepay");
  g_object_set(h->element, "max-samples", max_samples, "stats-interval", 0u, nullptr);
  gst_util_set_object_arg(G_OBJECT(h->element), "partial", options & 1 ? "fill" : "drop");
  gst_util_set_object_arg(G_OBJECT(h->element), "timestamps", options & 16 ? "sender" : "rtp");
  laser3d::fuzz::ChunkReader chunks(data, size);
  laser3d::fuzz::Chunk chunk;
  std::string sdp_text;
  if ((options & 0x22) == 0x22 && chunks.next(&chunk))
    sdp_text = laser3d::fuzz::CapsGrammar(chunk.bytes, chunk.length).caps();
  gst_harness_set_src_caps(h, rtp_caps(options & 2, sdp_text));

  uint16_t seq = 1000;
  uint32_t timestamp = 0, ssrc = 0x11223344;
  for (size_t packets = 0; packets < 512 && chunks.next(&chunk); ++packets) {
    for (const std::vector<uint8_t> &payload : laser3d::fuzz::chunk_payloads(chunk)) {
      push_packet(h, chunk.control, payload, &seq, &timestamp, &ssrc);
      check_output(h, max_samples);
    }
  }
  gst_harness_push_event(h, gst_event_new_eos());
  check_output(h, max_samples);
  gst_harness_teardown(h);
  return 0;
}
