// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "polar_rtp_format.h"

#include "caps_text.h"

#include <algorithm>
#include <cstring>
#include <limits>

namespace laser3d::rtp {

namespace {

/* Frame numbers further than this from the expected one are a jump (restart or corruption). */
constexpr int32_t kMaxFrameJump = 1024;
/* In-band caps remembered besides the out-of-band (SDP) ones. */
constexpr size_t kMaxKnownCaps = 8;

void set_why(std::string *why, std::string text) {
  if (why) *why = std::move(text);
}

void put16(uint8_t *p, uint16_t v) {
  p[0] = uint8_t(v >> 8);
  p[1] = uint8_t(v);
}
void put32(uint8_t *p, uint32_t v) {
  put16(p, uint16_t(v >> 16));
  put16(p + 2, uint16_t(v));
}
void put64(uint8_t *p, uint64_t v) {
  put32(p, uint32_t(v >> 32));
  put32(p + 4, uint32_t(v));
}
uint16_t get16(const uint8_t *p) { return uint16_t((p[0] << 8) | p[1]); }
uint32_t get32(const uint8_t *p) { return (uint32_t(get16(p)) << 16) | get16(p + 2); }
uint64_t get64(const uint8_t *p) { return (uint64_t(get32(p)) << 32) | get32(p + 4); }

struct FlagPair {
  GstBufferFlags buffer;
  uint16_t wire;
};
constexpr FlagPair kFlagMap[] = {
    {GST_BUFFER_FLAG_DISCONT, kHdrDiscont},       {GST_BUFFER_FLAG_GAP, kHdrGap},
    {GST_BUFFER_FLAG_DELTA_UNIT, kHdrDeltaUnit},  {GST_BUFFER_FLAG_HEADER, kHdrHeader},
    {GST_BUFFER_FLAG_DROPPABLE, kHdrDroppable},   {GST_BUFFER_FLAG_CORRUPTED, kHdrCorrupted},
    {GST_BUFFER_FLAG_NON_DROPPABLE, kHdrNonDroppable},
};

}  // namespace

const char *to_string(MediaType m) { return m == MediaType::Cloud ? "cloud" : "profile"; }

uint16_t record_size(MediaType m) {
  return m == MediaType::Cloud ? uint16_t(sizeof(CloudPoint)) : uint16_t(sizeof(ProfileSample));
}

uint16_t header_flags_from_buffer(GstBuffer *buffer) {
  uint16_t flags = 0;
  for (const FlagPair &f : kFlagMap)
    if (GST_BUFFER_FLAG_IS_SET(buffer, f.buffer)) flags |= f.wire;
  if (GST_BUFFER_DTS_IS_VALID(buffer) && GST_BUFFER_DTS(buffer) == GST_BUFFER_PTS(buffer))
    flags |= kHdrDtsIsPts;
  return flags;
}

GstBufferFlags buffer_flags_from_header(uint16_t flags) {
  unsigned out = 0;
  for (const FlagPair &f : kFlagMap)
    if (flags & f.wire) out |= f.buffer;
  return GstBufferFlags(out);
}

void write_header(const PayloadHeader &h, uint8_t *out) {
  out[0] = uint8_t(((h.version & 0x7) << 5) | ((uint8_t(h.media) & 0x3) << 3) |
                   ((uint8_t(h.kind) & 0x1) << 2));
  out[1] = h.caps_id;
  put16(out + 2, h.unit_size);
  put32(out + 4, h.frame);
  put32(out + 8, h.total);
  put32(out + 12, h.first);
  put16(out + 16, h.flags);
  put16(out + 18, 0);
  put64(out + 20, h.pts);
  put64(out + 28, h.duration);
}

const char *describe(PacketError e) {
  switch (e) {
    case PacketError::None: return "ok";
    case PacketError::Truncated: return "payload shorter than the 36-byte header";
    case PacketError::BadVersion: return "unsupported payload version";
    case PacketError::BadMediaType: return "unknown media type";
    case PacketError::BadUnitSize: return "unit size does not match the media type";
    case PacketError::PartialUnit: return "payload is not a whole number of units";
    case PacketError::Empty: return "packet carries no units";
    case PacketError::RangeBeyondFrame: return "units beyond the end of the frame";
    case PacketError::CapsTooLarge: return "in-band caps longer than 16384 bytes";
    case PacketError::OverMaxSamples: return "frame larger than max-samples";
    case PacketError::CapsMismatch: return "records disagree with the caps";
    case PacketError::Inconsistent: return "packet disagrees with earlier packets of its frame";
    case PacketError::OverlapsReceived: return "packet overlaps records already received";
    case PacketError::BadCaps: return "in-band caps refused";
    case PacketError::SequenceJump: return "RTP sequence number jump (probation)";
    case PacketError::FrameJump: return "frame number jump (probation)";
  }
  return "unknown";
}

PacketError parse_packet(const uint8_t *payload, size_t size, ParsedPacket *out) {
  if (!payload || size < kPayloadHeaderSize) return PacketError::Truncated;
  PayloadHeader &h = out->header;
  h.version = uint8_t(payload[0] >> 5);
  if (h.version != kPayloadVersion) return PacketError::BadVersion;
  const unsigned media = (payload[0] >> 3) & 0x3;
  if (media != unsigned(MediaType::Profile) && media != unsigned(MediaType::Cloud))
    return PacketError::BadMediaType;
  h.media = MediaType(media);
  h.kind = (payload[0] >> 2) & 0x1 ? PacketKind::Caps : PacketKind::Records;
  h.caps_id = payload[1];
  h.unit_size = get16(payload + 2);
  h.frame = get32(payload + 4);
  h.total = get32(payload + 8);
  h.first = get32(payload + 12);
  h.flags = get16(payload + 16);
  h.pts = get64(payload + 20);
  h.duration = get64(payload + 28);

  const uint16_t expected_unit = h.kind == PacketKind::Caps ? 1 : record_size(h.media);
  if (h.unit_size != expected_unit) return PacketError::BadUnitSize;
  const size_t bytes = size - kPayloadHeaderSize;
  if (bytes % h.unit_size != 0) return PacketError::PartialUnit;
  const uint64_t count = bytes / h.unit_size;
  if (h.kind == PacketKind::Caps) {
    if (h.total > kMaxCapsBytes) return PacketError::CapsTooLarge;
    if (count == 0 || h.total == 0) return PacketError::Empty;
  } else if (count == 0 && h.total != 0) {
    return PacketError::Empty;
  }
  if (uint64_t(h.first) + count > uint64_t(h.total)) return PacketError::RangeBeyondFrame;
  out->units = payload + kPayloadHeaderSize;
  out->count = uint32_t(count);
  return PacketError::None;
}

StreamPtr describe_stream(const GstCaps *caps, std::string *why) {
  if (!caps || gst_caps_get_size(caps) != 1 || !gst_caps_is_fixed(caps)) {
    set_why(why, "caps must be fixed");
    return nullptr;
  }
  auto desc = std::make_shared<StreamDescription>();
  const GstStructure *s = gst_caps_get_structure(caps, 0);
  if (gst_structure_has_name(s, kProfileMediaType)) {
    auto info = ProfileInfo::from_caps(caps, why);
    if (!info) return nullptr;
    desc->media = MediaType::Profile;
    desc->fixed_count = true;
    desc->records = uint32_t(info->samples);
  } else if (gst_structure_has_name(s, kCloudMediaType)) {
    auto info = CloudInfo::from_caps(caps, why);
    if (!info) return nullptr;
    desc->media = MediaType::Cloud;
    desc->fixed_count = info->organized;
    desc->records = info->organized ? uint32_t(info->points) : 0;
  } else {
    set_why(why, std::string("not ") + kProfileMediaType + " or " + kCloudMediaType + ": " +
                     gst_structure_get_name(s));
    return nullptr;
  }
  desc->record_size = record_size(desc->media);
  GCharPtr text(gst_caps_to_string(caps));
  desc->caps_string = text.get();
  desc->caps.reset(gst_caps_copy(caps));
  return desc;
}

StreamPtr describe_stream_string(const std::string &text, uint32_t max_samples,
                                 std::string *why) {
  if (text.empty() || text.size() > kMaxCapsBytes) {
    set_why(why, "caps string is empty or longer than 16384 bytes");
    return nullptr;
  }
  /* Our own parser, never gst_caps_from_string: see caps_text.h. */
  CapsPtr caps = parse_caps_text(text, why);
  if (!caps) return nullptr;
  StreamPtr stream = describe_stream(caps.get(), why);
  if (!stream) return nullptr;
  if (stream->fixed_count && stream->records > max_samples) {
    set_why(why, "caps announce " + std::to_string(stream->records) +
                     " records per frame, more than max-samples=" + std::to_string(max_samples));
    return nullptr;
  }
  return stream;
}

std::string encode_caps_for_sdp(const std::string &caps_string) {
  GCharPtr b64(g_base64_encode(reinterpret_cast<const guchar *>(caps_string.data()),
                               caps_string.size()));
  return b64.get();
}

std::optional<std::string> decode_caps_from_sdp(const char *base64) {
  if (!base64 || !*base64 || std::strlen(base64) > (kMaxCapsBytes / 3 + 1) * 4)
    return std::nullopt;
  gsize length = 0;
  guchar *bytes = g_base64_decode(base64, &length);
  std::string text(reinterpret_cast<const char *>(bytes), length);
  g_free(bytes);
  if (text.empty()) return std::nullopt;
  return text;
}

uint32_t records_per_packet(uint32_t mtu, uint16_t record_bytes) {
  if (record_bytes == 0 || mtu < min_mtu(record_bytes)) return 0;
  return uint32_t((mtu - kRtpHeaderSize - kPayloadHeaderSize) / record_bytes);
}

/* ---- sequence numbers ---- */

void SequenceTracker::reset() {
  started_ = false;
  seen_.reset();
  bad_seq_ = -1;
}

SequenceTracker::Verdict SequenceTracker::observe(uint16_t seq, uint32_t *gap) {
  constexpr uint64_t kBase = uint64_t(1) << 32;
  *gap = 0;
  if (!started_) {
    started_ = true;
    highest_ = kBase + seq;
    first_ = highest_;
    seen_.reset();
    seen_.set(highest_ % kWindow);
    bad_seq_ = -1;
    return Verdict::First;
  }
  const int delta = int16_t(uint16_t(seq - uint16_t(highest_ & 0xffff)));
  if (delta > 0 && delta <= kMaxDropout) {
    *gap = uint32_t(delta - 1);
    if (delta - 1 >= kWindow) {
      seen_.reset();
    } else {
      for (int i = 1; i < delta; ++i) seen_.reset((highest_ + uint64_t(i)) % kWindow);
    }
    highest_ += uint64_t(delta);
    seen_.set(highest_ % kWindow);
    bad_seq_ = -1;
    return Verdict::InOrder;
  }
  if (delta == 0) return Verdict::Duplicate;
  if (delta < 0 && -delta < kMaxMisorder) {
    const uint64_t ext = highest_ - uint64_t(-delta);
    if (seen_.test(ext % kWindow)) return Verdict::Duplicate;
    seen_.set(ext % kWindow);
    bad_seq_ = -1;
    if (ext < first_) {
      first_ = ext;
      return Verdict::Early;
    }
    return Verdict::Recovered;
  }
  /* A large jump: accept it only when the next packet confirms it (RFC 3550 A.1). */
  if (bad_seq_ == int32_t(seq)) {
    started_ = false;
    observe(seq, gap);
    return Verdict::Restart;
  }
  bad_seq_ = int32_t((seq + 1) & 0xffff);
  return Verdict::Jump;
}

/* ---- bitmaps ---- */

namespace {
template <class Fn>
void for_each_word(uint32_t first, uint32_t count, Fn &&fn) {
  uint64_t i = first;
  const uint64_t end = uint64_t(first) + count;
  while (i < end) {
    const size_t word = size_t(i / 64);
    const unsigned bit = unsigned(i % 64);
    const uint64_t take = std::min<uint64_t>(64 - bit, end - i);
    const uint64_t mask = (take == 64 ? ~uint64_t(0) : ((uint64_t(1) << take) - 1)) << bit;
    fn(word, mask);
    i += take;
  }
}
}  // namespace

uint32_t count_marked(const std::vector<uint64_t> &bits, uint32_t first, uint32_t count) {
  uint32_t n = 0;
  for_each_word(first, count, [&](size_t word, uint64_t mask) {
    n += uint32_t(__builtin_popcountll(bits[word] & mask));
  });
  return n;
}

void mark_range(std::vector<uint64_t> &bits, uint32_t first, uint32_t count) {
  for_each_word(first, count, [&](size_t word, uint64_t mask) { bits[word] |= mask; });
}

void fill_missing_records(Frame &frame) {
  const uint16_t size = frame.stream->record_size;
  uint8_t pattern[sizeof(CloudPoint)];
  const float nan = std::numeric_limits<float>::quiet_NaN();
  if (frame.stream->media == MediaType::Cloud) {
    const CloudPoint lost{nan, nan, nan, nan, kFlagLost};
    std::memcpy(pattern, &lost, sizeof lost);
  } else {
    const ProfileSample lost{nan, nan, nan, kFlagLost};
    std::memcpy(pattern, &lost, sizeof lost);
  }
  for (uint32_t i = 0; i < frame.total; ++i) {
    const uint64_t word = frame.received_bits[i / 64];
    if (word == ~uint64_t(0) && i % 64 == 0 && i + 64 <= frame.total) {
      i += 63;
      continue;
    }
    if (!(word >> (i % 64) & 1)) std::memcpy(frame.records.data() + size_t(i) * size, pattern, size);
  }
}

/* ---- the receiver ---- */

void Depacketizer::set_out_of_band_caps(uint8_t id, StreamPtr stream) {
  for (KnownCaps &k : known_caps_) {
    if (k.id == id) {
      k.stream = std::move(stream);
      k.out_of_band = true;
      return;
    }
  }
  known_caps_.push_back({id, std::move(stream), true});
}

StreamPtr Depacketizer::find_caps(uint8_t id) const {
  for (auto it = known_caps_.rbegin(); it != known_caps_.rend(); ++it)
    if (it->id == id) return it->stream;
  return nullptr;
}

void Depacketizer::reset() {
  open_.clear();
  candidate_.clear();
  sequence_.reset();
  have_ssrc_ = false;
  have_next_frame_ = false;
  frame_probation_ = false;
  pending_discont_ = false;
  caps_assembly_ = CapsAssembly();
}

void Depacketizer::restart(std::vector<Frame> *out) {
  drain(out);
  have_next_frame_ = false;
  frame_probation_ = false;
  caps_assembly_ = CapsAssembly();
}

PacketError Depacketizer::push(const PacketInfo &info, const uint8_t *payload, size_t size,
                               std::vector<Frame> *out) {
  counters_.packets++;
  if (have_ssrc_ && info.ssrc != ssrc_) return push_other_source(info, payload, size, out);
  candidate_.clear(); /* the current sender is alive: no switch */
  have_ssrc_ = true;
  ssrc_ = info.ssrc;
  return push_current(info, payload, size, out);
}

PacketError Depacketizer::push_other_source(const PacketInfo &info, const uint8_t *payload,
                                            size_t size, std::vector<Frame> *out) {
  ParsedPacket packet;
  const PacketError error = parse_packet(payload, size, &packet);
  if (error != PacketError::None) {
    counters_.packets_malformed++;
    return error;
  }
  if (candidate_ssrc_ != info.ssrc) candidate_.clear();
  candidate_ssrc_ = info.ssrc;
  counters_.packets_other_source++;
  HeldPacket held{info, BufferPtr(info.buffer ? gst_buffer_ref(info.buffer) : nullptr),
                  std::vector<uint8_t>(payload, payload + size)};
  held.info.buffer = held.buffer.get();
  candidate_.push_back(std::move(held));
  if (candidate_.size() < kNewSourcePackets) return PacketError::None;

  /* A new sender: its caps ids and frame numbers mean nothing to the old ones. */
  restart(out);
  sequence_.reset();
  known_caps_.erase(std::remove_if(known_caps_.begin(), known_caps_.end(),
                                   [](const KnownCaps &k) { return !k.out_of_band; }),
                    known_caps_.end());
  ssrc_ = info.ssrc;
  std::vector<HeldPacket> held_packets = std::move(candidate_);
  candidate_.clear();
  counters_.packets_other_source -= held_packets.size();
  PacketError last = PacketError::None;
  for (const HeldPacket &p : held_packets)
    last = push_current(p.info, p.payload.data(), p.payload.size(), out);
  return last;
}

PacketError Depacketizer::push_current(const PacketInfo &info, const uint8_t *payload,
                                       size_t size, std::vector<Frame> *out) {
  uint32_t gap = 0;
  switch (sequence_.observe(info.seq, &gap)) {
    case SequenceTracker::Verdict::First: break;
    case SequenceTracker::Verdict::InOrder: counters_.packets_lost += gap; break;
    case SequenceTracker::Verdict::Recovered:
      counters_.packets_reordered++;
      if (counters_.packets_lost > 0) counters_.packets_lost--;
      break;
    case SequenceTracker::Verdict::Early: counters_.packets_reordered++; break;
    case SequenceTracker::Verdict::Duplicate: counters_.packets_duplicated++; return PacketError::None;
    case SequenceTracker::Verdict::Jump:
      counters_.packets_malformed++;
      return PacketError::SequenceJump;
    case SequenceTracker::Verdict::Restart: restart(out); break;
  }

  ParsedPacket packet;
  const PacketError error = parse_packet(payload, size, &packet);
  if (error != PacketError::None) {
    counters_.packets_malformed++;
    return error;
  }
  return packet.header.kind == PacketKind::Caps ? push_caps(packet)
                                                : push_records(info, packet, out);
}

PacketError Depacketizer::push_caps(const ParsedPacket &p) {
  const PayloadHeader &h = p.header;
  CapsAssembly &a = caps_assembly_;
  const bool same = a.active && a.id == h.caps_id && a.total == h.total && a.media == h.media;
  if (!same || count_marked(a.received_bits, h.first, p.count) != 0) {
    /* A new caps string (or a re-send of one we were assembling): start over. */
    a.active = true;
    a.id = h.caps_id;
    a.media = h.media;
    a.total = h.total;
    a.received = 0;
    a.bytes.assign(h.total, '\0');
    a.received_bits.assign((size_t(h.total) + 63) / 64, 0);
  }
  std::memcpy(&a.bytes[h.first], p.units, p.count);
  mark_range(a.received_bits, h.first, p.count);
  a.received += p.count;
  if (a.received < a.total) return PacketError::None;

  a.active = false;
  std::string why;
  StreamPtr stream = describe_stream_string(a.bytes, config_.max_samples, &why);
  if (!stream || stream->media != a.media) {
    counters_.packets_malformed++;
    return PacketError::BadCaps;
  }
  for (KnownCaps &k : known_caps_) {
    if (k.id != a.id) continue;
    if (k.stream->caps_string == stream->caps_string) {
      counters_.caps_received++;
      return PacketError::None;
    }
    if (k.out_of_band) {
      /* The SDP (set out of band, by the application) is the authority for its caps id: a
       * packet claiming other caps under that id is refused, never taken. */
      counters_.packets_malformed++;
      return PacketError::BadCaps;
    }
    counters_.caps_received++;
    k.stream = std::move(stream);
    return PacketError::None;
  }
  counters_.caps_received++;
  known_caps_.push_back({a.id, std::move(stream), false});
  size_t in_band = 0;
  for (const KnownCaps &k : known_caps_) in_band += !k.out_of_band;
  if (in_band > kMaxKnownCaps) {
    auto oldest = std::find_if(known_caps_.begin(), known_caps_.end(),
                               [](const KnownCaps &k) { return !k.out_of_band; });
    known_caps_.erase(oldest);
  }
  return PacketError::None;
}

PacketError Depacketizer::push_records(const PacketInfo &info, const ParsedPacket &p,
                                       std::vector<Frame> *out) {
  const PayloadHeader &h = p.header;
  StreamPtr stream = find_caps(h.caps_id);
  if (!stream) {
    counters_.packets_no_caps++;
    return PacketError::None;
  }
  auto malformed = [this](PacketError e) {
    counters_.packets_malformed++;
    return e;
  };
  if (stream->media != h.media || stream->record_size != h.unit_size)
    return malformed(PacketError::CapsMismatch);
  if (h.total > config_.max_samples) return malformed(PacketError::OverMaxSamples);
  if (stream->fixed_count && h.total != stream->records)
    return malformed(PacketError::CapsMismatch);
  if (info.marker != (uint64_t(h.first) + p.count == h.total))
    return malformed(PacketError::Inconsistent);

  if (!have_next_frame_) {
    have_next_frame_ = true;
    next_frame_ = h.frame;
  }
  const int32_t distance = int32_t(h.frame - next_frame_);
  if (distance > kMaxFrameJump || distance < -kMaxFrameJump) {
    if (frame_probation_ && uint32_t(h.frame - probation_frame_) <= 2) {
      restart(out);
      have_next_frame_ = true;
      next_frame_ = h.frame;
      frame_probation_ = false;
    } else {
      frame_probation_ = true;
      probation_frame_ = h.frame;
      return malformed(PacketError::FrameJump);
    }
  } else if (distance < 0) {
    counters_.packets_late++;
    return PacketError::None;
  }
  frame_probation_ = false;

  auto it = std::find_if(open_.begin(), open_.end(),
                         [&](const Frame &f) { return f.number == h.frame; });
  if (it == open_.end()) {
    const bool newest = open_.empty() || int32_t(h.frame - open_.back().number) > 0;
    if (!newest && open_.size() >= kOpenFrames) {
      /* Older than every frame we are assembling and no room: its time is over. */
      counters_.packets_late++;
      return PacketError::None;
    }
    while (open_.size() >= kOpenFrames) finish_oldest(out);
    Frame f;
    f.stream = stream;
    f.number = h.frame;
    f.total = h.total;
    f.rtp_timestamp = info.rtp_timestamp;
    f.pts = h.pts;
    f.duration = h.duration;
    f.flags = h.flags;
    f.records.resize(size_t(h.total) * h.unit_size);
    f.received_bits.assign((size_t(h.total) + 63) / 64, 0);
    if (info.buffer) f.origin.reset(gst_buffer_ref(info.buffer));
    auto pos = std::find_if(open_.begin(), open_.end(), [&](const Frame &o) {
      return int32_t(h.frame - o.number) < 0;
    });
    it = open_.insert(pos, std::move(f));
  } else {
    const Frame &f = *it;
    if ((f.stream != stream && f.stream->caps_string != stream->caps_string) ||
        f.total != h.total || f.pts != h.pts || f.duration != h.duration || f.flags != h.flags ||
        f.rtp_timestamp != info.rtp_timestamp)
      return malformed(PacketError::Inconsistent);
  }

  Frame &f = *it;
  const uint32_t already = count_marked(f.received_bits, h.first, p.count);
  if (p.count > 0 && already == p.count) {
    counters_.packets_duplicated++;
    return PacketError::None;
  }
  if (already) return malformed(PacketError::OverlapsReceived);
  if (p.count) {
    std::memcpy(f.records.data() + size_t(h.first) * h.unit_size, p.units,
                size_t(p.count) * h.unit_size);
    mark_range(f.received_bits, h.first, p.count);
    f.received += p.count;
  }
  emit_ready(out);
  return PacketError::None;
}

void Depacketizer::emit_ready(std::vector<Frame> *out) {
  while (!open_.empty()) {
    if (open_.front().complete()) {
      finish_oldest(out);
      continue;
    }
    /* A newer frame is complete: the sender sent the older frame's packets before it, so
     * the missing ones are lost (a straggler will be counted late). */
    const bool newer_complete =
        std::any_of(open_.begin() + 1, open_.end(), [](const Frame &f) { return f.complete(); });
    if (!newer_complete) break;
    finish_oldest(out);
  }
}

void Depacketizer::finish_oldest(std::vector<Frame> *out) {
  Frame f = std::move(open_.front());
  open_.pop_front();
  const uint32_t skipped = f.number - next_frame_;
  counters_.frames_lost += skipped;
  next_frame_ = f.number + 1;
  const bool discont = pending_discont_ || skipped > 0;
  if (!f.complete()) {
    counters_.frames_incomplete++;
    const bool sparse = double(f.received) < config_.min_received * double(f.total);
    counters_.frames_sparse += config_.fill && sparse;
    if (!config_.fill || sparse) {
      pending_discont_ = true;
      return;
    }
    fill_missing_records(f);
    f.filled = true;
  }
  pending_discont_ = false;
  f.discont = discont;
  counters_.frames++;
  out->push_back(std::move(f));
}

void Depacketizer::drain(std::vector<Frame> *out) {
  while (!open_.empty()) finish_oldest(out);
}

}  // namespace laser3d::rtp
