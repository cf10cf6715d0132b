// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* libFuzzer target: the depayloader's receiver (laser3d::rtp::Depacketizer, all of
 * rtppolardepay's packet validation, caps assembly and parsing, SSRC probation, frame
 * reassembly, loss fill) without the GstHarness around it: ~20x the executions per second of
 * fuzz-rtppolardepay, for long campaigns (docs/rtp-payload.md "Fuzzing").
 *
 * Input: the fuzz-rtppolardepay format. One option byte (bit 0 fill, bit 1 SDP caps, bits 2-3
 * max-samples, bit 4 min-received 0 or 0.5, bit 5 SDP caps from the caps grammar over the
 * first chunk), then chunks [control:1][length:2 big-endian][bytes]: control bit 0 marker,
 * bits 1-2 sequence step +1/0/-1/+3, bit 3 timestamp step, bit 4 SSRC switch, bit 6 the chunk
 * is read by the caps grammar and sent as one or two in-band caps fragments.
 *
 * Invariants (abort = finding): every frame has total x record-size bytes of records, at most
 * max-samples records, the record count of fixed-count caps, every record received unless the
 * frame is filled, fill only in fill mode and with at least min-received of the records; its
 * caps are accepted by media.h. */
#include "fuzz_common.h"
#include "fuzz_input.h"

#include <laser3d/gst/media.h>

#include <cstring>
#include <string>
#include <vector>

using namespace laser3d;
using namespace laser3d::rtp;

namespace {

void check(const std::vector<Frame> &frames, const Depacketizer::Config &config) {
  for (const Frame &f : frames) {
    const StreamDescription &s = *f.stream;
    if (f.records.size() != size_t(f.total) * s.record_size) fuzz::fail("records != total x size");
    if (f.total > config.max_samples) fuzz::fail("frame over max-samples");
    if (s.fixed_count && f.total != s.records) fuzz::fail("record count disagrees with the caps");
    if (f.filled && !config.fill) fuzz::fail("filled frame in drop mode");
    if (!f.filled && !f.complete()) fuzz::fail("incomplete frame not marked filled");
    if (f.filled && double(f.received) < config.min_received * double(f.total))
      fuzz::fail("filled frame below min-received");
    const bool ok = s.media == MediaType::Profile ? bool(ProfileInfo::from_caps(s.caps.get()))
                                                  : bool(CloudInfo::from_caps(s.caps.get()));
    if (!ok) fuzz::fail("frame caps that media.h refuses");
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int *, char ***) {
  fuzz::init_gstreamer();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 1) return 0;
  const uint8_t options = data[0];
  static const uint32_t kMaxSamples[] = {16, 1000, 262144, 4194304};
  Depacketizer::Config config;
  config.fill = options & 1;
  config.max_samples = kMaxSamples[(options >> 2) & 3];
  config.min_received = options & 16 ? 0.0 : kDefaultMinReceived;
  Depacketizer d;
  d.configure(config);

  fuzz::ChunkReader chunks(data, size);
  fuzz::Chunk chunk;
  if (options & 2) {
    std::string text;
    if (options & 0x20) {
      if (chunks.next(&chunk)) text = fuzz::CapsGrammar(chunk.bytes, chunk.length).caps();
    } else {
      text = fuzz::valid_profile_caps_text();
    }
    if (StreamPtr stream = describe_stream_string(text, config.max_samples))
      d.set_out_of_band_caps(1, stream);
  }

  PacketInfo info;
  info.seq = 1000;
  info.ssrc = 0x11223344;
  std::vector<Frame> out;
  for (size_t packets = 0; packets < 512 && chunks.next(&chunk); ++packets) {
    const uint8_t control = chunk.control;
    for (const std::vector<uint8_t> &p : fuzz::chunk_payloads(chunk)) {
      static const int kSeqStep[] = {1, 0, -1, 3};
      info.seq = uint16_t(info.seq + kSeqStep[(control >> 1) & 3]);
      if (control & 8) info.rtp_timestamp += 3000;
      if (control & 16) info.ssrc ^= 0x5a5a;
      info.marker = control & 1;
      d.push(info, p.data(), p.size(), &out);
      check(out, config);
      out.clear();
    }
  }
  d.drain(&out);
  check(out, config);
  return 0;
}
