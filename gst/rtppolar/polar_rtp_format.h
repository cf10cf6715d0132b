// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: the X-LASER3D RTP payload format (docs/rtp-payload.md) — header packing and
 * parsing, validation of everything that comes from the wire, caps signalling, and the
 * receiver's frame reassembly with loss/reorder/duplicate accounting.
 *
 * This file is the only place that knows the wire format. rtppolarpay, rtppolardepay, the unit
 * test, the fuzz targets and the benchmark all use exactly this code (static library
 * `rtppolar_format_dep`).
 *
 * Layout of one packet (after the 12-byte RTP header), all header fields big-endian:
 *
 *   0       V(3) | MT(2) | K(1) | R(2)    version 1, media type (1 profile, 2 cloud), kind
 *                                          (0 records, 1 caps fragment), reserved (zero)
 *   1       CAPS ID                        which caps the records follow (in-band or SDP)
 *   2..3    UNIT SIZE                      bytes per unit: 16 (profile), 20 (cloud), 1 (caps)
 *   4..7    FRAME                          frame counter of the sender (wraps)
 *   8..11   TOTAL                          units in the frame (records, or caps bytes)
 *   12..15  FIRST                          index of the first unit carried here
 *   16..17  FLAGS                          sender buffer flags (HeaderFlags)
 *   18..19  RESERVED                       zero
 *   20..27  PTS                            sender PTS, ns (all ones = none)
 *   28..35  DURATION                       sender duration, ns (all ones = none)
 *   36..    units                          records exactly as in the buffer (little-endian)
 */
#pragma once

#include <gst/gst.h>

#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>

#include <bitset>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace laser3d::rtp {

inline constexpr const char *kEncodingName = "X-LASER3D";
inline constexpr int kClockRate = 90000;
inline constexpr uint8_t kPayloadVersion = 1;
inline constexpr size_t kRtpHeaderSize = 12; /* no CSRC, no extension (what the payloader sends) */
inline constexpr size_t kPayloadHeaderSize = 36;
/* In-band caps strings longer than this are refused (ours are ~300-700 bytes). */
inline constexpr size_t kMaxCapsBytes = 16384;
inline constexpr uint64_t kNoTime = ~uint64_t(0);
/* rtppolardepay max-samples default: 256 Ki records = 5 MiB per frame for clouds. */
inline constexpr uint32_t kDefaultMaxSamples = 262144;
/* rtppolardepay min-received default: partial=fill emits a frame only when at least half of its
 * records arrived (below that it is more NaN than data, and a cheap way to flood downstream). */
inline constexpr double kDefaultMinReceived = 0.5;
/* Frames the receiver assembles at the same time (reordering across one frame boundary). */
inline constexpr size_t kOpenFrames = 2;
/* GstReferenceTimestampMeta reference on depayloaded buffers: the sender's PTS/duration. */
inline constexpr const char *kSenderPtsReference = "timestamp/x-laser3d-sender-pts";

enum class MediaType : uint8_t { Profile = 1, Cloud = 2 };
enum class PacketKind : uint8_t { Records = 0, Caps = 1 };

const char *to_string(MediaType m);
/* Bytes per record of a media type (16 or 20). */
uint16_t record_size(MediaType m);

/* FLAGS field: the sender's buffer flags that survive the network. */
enum HeaderFlags : uint16_t {
  kHdrDiscont = 1u << 0,
  kHdrGap = 1u << 1,
  kHdrDeltaUnit = 1u << 2,
  kHdrHeader = 1u << 3,
  kHdrDroppable = 1u << 4,
  kHdrCorrupted = 1u << 5,
  kHdrNonDroppable = 1u << 6,
  kHdrDtsIsPts = 1u << 15, /* the sender's DTS equalled its PTS */
};
uint16_t header_flags_from_buffer(GstBuffer *buffer);
/* GstBufferFlags to set on the receiver's buffer (kHdrDtsIsPts is not a buffer flag). */
GstBufferFlags buffer_flags_from_header(uint16_t flags);

struct PayloadHeader {
  uint8_t version = kPayloadVersion;
  MediaType media = MediaType::Profile;
  PacketKind kind = PacketKind::Records;
  uint8_t caps_id = 0;
  uint16_t unit_size = 0;
  uint32_t frame = 0;
  uint32_t total = 0;
  uint32_t first = 0;
  uint16_t flags = 0;
  uint64_t pts = kNoTime;
  uint64_t duration = kNoTime;
};

/* Writes exactly kPayloadHeaderSize bytes. */
void write_header(const PayloadHeader &h, uint8_t *out);

/* Why a payload was refused. Every value is counted as a malformed packet by the receiver. */
enum class PacketError {
  None,
  Truncated,        /* shorter than the 36-byte header */
  BadVersion,       /* V != 1 */
  BadMediaType,     /* MT not 1 or 2 */
  BadUnitSize,      /* unit size does not match the media type (or 1 for caps) */
  PartialUnit,      /* payload is not a whole number of units */
  Empty,            /* no units although the frame has some */
  RangeBeyondFrame, /* FIRST + count > TOTAL */
  CapsTooLarge,     /* caps fragment of a string over kMaxCapsBytes */
  /* stateful checks (Depacketizer) */
  OverMaxSamples,   /* TOTAL above max-samples */
  CapsMismatch,     /* media type, record size or record count disagree with the caps */
  Inconsistent,     /* disagrees with earlier packets of the same frame */
  OverlapsReceived, /* covers some records already received (and others not) */
  BadCaps,          /* an in-band caps string that does not parse or is not accepted */
  SequenceJump,     /* RTP sequence number far outside the stream (probation) */
  FrameJump,        /* frame number far outside the stream (probation) */
};
const char *describe(PacketError e);

/* A payload checked for everything that can be checked without state. `units` points into the
 * caller's payload. */
struct ParsedPacket {
  PayloadHeader header;
  const uint8_t *units = nullptr;
  uint32_t count = 0;
};
PacketError parse_packet(const uint8_t *payload, size_t size, ParsedPacket *out);

/* What the depayloader needs to know about the stream, derived from its media caps. */
struct StreamDescription {
  MediaType media = MediaType::Profile;
  uint16_t record_size = 0;
  bool fixed_count = false; /* profiles and organized clouds: every frame has `records` */
  uint32_t records = 0;
  std::string caps_string; /* gst_caps_to_string of the media caps: what travels */
  CapsPtr caps;
};
using StreamPtr = std::shared_ptr<const StreamDescription>;

/* nullptr (and *why) unless the caps are fixed profile/cloud caps accepted by media.h. */
StreamPtr describe_stream(const GstCaps *caps, std::string *why = nullptr);
/* The same from a string received from the network (in-band or SDP), read by the project's
 * own caps grammar (caps_text.h: one structure of whitelisted scalar types, never
 * gst_caps_from_string), and refused when it announces more records than max_samples. */
StreamPtr describe_stream_string(const std::string &text, uint32_t max_samples,
                                 std::string *why = nullptr);

/* SDP fmtp values (`caps` = base64 of the caps string, `capsid` = decimal id). */
std::string encode_caps_for_sdp(const std::string &caps_string);
std::optional<std::string> decode_caps_from_sdp(const char *base64);

/* Records in one packet of at most `mtu` bytes (RTP header included); 0 when the MTU cannot
 * hold the headers plus one record. */
uint32_t records_per_packet(uint32_t mtu, uint16_t record_bytes);
/* Smallest MTU that carries one record of this size. */
inline uint32_t min_mtu(uint16_t record_bytes) {
  return uint32_t(kRtpHeaderSize + kPayloadHeaderSize + record_bytes);
}

/* RTP sequence numbers -> lost, reordered, duplicated (RFC 3550 A.1 probation for jumps). */
class SequenceTracker {
 public:
  /* Recovered: filled a gap counted lost; Early: older than the first packet seen. */
  enum class Verdict { First, InOrder, Recovered, Early, Duplicate, Jump, Restart };
  /* *gap receives the number of sequence numbers skipped (InOrder only). */
  Verdict observe(uint16_t seq, uint32_t *gap);
  void reset();

 private:
  static constexpr int kWindow = 1024;    /* sequence numbers remembered below the highest */
  static constexpr int kMaxDropout = 3000;
  static constexpr int kMaxMisorder = 512;
  bool started_ = false;
  uint64_t highest_ = 0; /* extended, offset so that highest_ - kWindow never underflows */
  uint64_t first_ = 0;   /* extended sequence number of the first packet */
  std::bitset<kWindow> seen_;
  int32_t bad_seq_ = -1;
};

struct Counters {
  uint64_t frames = 0;            /* frames pushed downstream (complete or filled) */
  uint64_t frames_incomplete = 0; /* frames that missed records (dropped or filled) */
  uint64_t frames_lost = 0;       /* frames of which not a single packet arrived */
  uint64_t packets = 0;           /* RTP packets received */
  uint64_t packets_lost = 0;      /* sequence numbers never received (late arrivals subtract) */
  uint64_t packets_duplicated = 0;
  uint64_t packets_reordered = 0; /* arrived after a higher sequence number */
  uint64_t packets_late = 0;      /* belonged to a frame already finished: counted, not merged */
  uint64_t packets_malformed = 0; /* refused by a PacketError */
  uint64_t packets_no_caps = 0;   /* records whose caps id is not (yet) known */
  uint64_t caps_received = 0;     /* in-band caps strings accepted */
  uint64_t frames_sparse = 0;     /* incomplete frames dropped below min_received (fill mode) */
  uint64_t packets_other_source = 0; /* valid packets of an SSRC not (yet) taken as the sender */
};

/* Per-packet facts from the RTP header. `buffer` is borrowed: the Depacketizer takes a ref of
 * the first packet of each frame (arrival PTS, reference timestamp metas). */
struct PacketInfo {
  uint32_t ssrc = 0;
  uint16_t seq = 0;
  uint32_t rtp_timestamp = 0;
  bool marker = false;
  GstBuffer *buffer = nullptr;
};

/* One reassembled frame, in frame order. */
struct Frame {
  StreamPtr stream;
  uint32_t number = 0;
  uint32_t total = 0;
  uint32_t rtp_timestamp = 0;
  uint64_t pts = kNoTime, duration = kNoTime;
  uint16_t flags = 0;
  std::vector<uint8_t> records; /* total * record_size bytes */
  std::vector<uint64_t> received_bits;
  uint32_t received = 0;
  bool filled = false;  /* records were lost and are NaN + kFlagLost (partial=fill) */
  bool discont = false; /* frames or records before this one were lost */
  BufferPtr origin;     /* first packet that arrived for this frame */
  bool complete() const { return received == total; }
};

/* The receiver. Feed it packets in arrival order; it returns finished frames in order. Memory
 * is bounded: at most kOpenFrames frames of at most max_samples records, one caps string being
 * assembled and a few known caps. */
class Depacketizer {
 public:
  struct Config {
    uint32_t max_samples = kDefaultMaxSamples;
    bool fill = true; /* partial=fill: emit incomplete frames with NaN; else drop them */
    /* partial=fill: an incomplete frame with fewer than this fraction of its records received is
     * dropped all the same (one 56-byte packet announcing max-samples records would otherwise
     * push max-samples NaN records downstream: a ~3700x amplification). */
    double min_received = kDefaultMinReceived;
  };
  /* A packet with another SSRC is validated, held, and the sender switched to it only after
   * kNewSourcePackets valid packets of that SSRC arrive with none of the current one between
   * (RFC 3550 A.1's probation for sources): a truncated or stray packet, or a second sender
   * interleaved with the current one, never restarts the stream. The held packets are then
   * replayed, so a restarted sender loses nothing. */
  static constexpr size_t kNewSourcePackets = 4;

  void configure(const Config &config) { config_ = config; }
  const Config &config() const { return config_; }
  /* Caps from SDP / sink caps for a caps id (kept across resets). */
  void set_out_of_band_caps(uint8_t id, StreamPtr stream);

  /* Returns PacketError::None when the packet was used (or was a harmless duplicate, late or
   * caps-less packet: see counters()). */
  PacketError push(const PacketInfo &info, const uint8_t *payload, size_t size,
                   std::vector<Frame> *out);
  /* End of stream: finishes every open frame (complete, filled or dropped). */
  void drain(std::vector<Frame> *out);
  /* Flush: forgets open frames and sequence state; keeps the known caps and the counters. */
  void reset();
  void reset_counters() { counters_ = Counters(); }
  const Counters &counters() const { return counters_; }

 private:
  struct KnownCaps {
    uint8_t id;
    StreamPtr stream;
    bool out_of_band;
  };
  struct CapsAssembly {
    bool active = false;
    uint8_t id = 0;
    MediaType media = MediaType::Profile;
    uint32_t total = 0, received = 0;
    std::string bytes;
    std::vector<uint64_t> received_bits;
  };

  struct HeldPacket {
    PacketInfo info;
    BufferPtr buffer;
    std::vector<uint8_t> payload;
  };

  PacketError push_current(const PacketInfo &info, const uint8_t *payload, size_t size,
                           std::vector<Frame> *out);
  PacketError push_other_source(const PacketInfo &info, const uint8_t *payload, size_t size,
                                std::vector<Frame> *out);
  PacketError push_caps(const ParsedPacket &p);
  PacketError push_records(const PacketInfo &info, const ParsedPacket &p,
                           std::vector<Frame> *out);
  StreamPtr find_caps(uint8_t id) const;
  void emit_ready(std::vector<Frame> *out);
  void finish_oldest(std::vector<Frame> *out);
  void restart(std::vector<Frame> *out);

  Config config_;
  Counters counters_;
  SequenceTracker sequence_;
  bool have_ssrc_ = false;
  uint32_t ssrc_ = 0;
  std::vector<KnownCaps> known_caps_;
  CapsAssembly caps_assembly_;
  uint32_t candidate_ssrc_ = 0;
  std::vector<HeldPacket> candidate_; /* packets of candidate_ssrc_, in arrival order */
  std::deque<Frame> open_; /* sorted by frame number, oldest first */
  bool have_next_frame_ = false;
  uint32_t next_frame_ = 0;     /* every frame before this one is finished */
  bool frame_probation_ = false;
  uint32_t probation_frame_ = 0;
  bool pending_discont_ = false; /* a dropped/lost frame precedes the next emitted one */
};

/* Bitmaps of received units: how many of [first, first + count) are set; set them all. */
uint32_t count_marked(const std::vector<uint64_t> &bits, uint32_t first, uint32_t count);
void mark_range(std::vector<uint64_t> &bits, uint32_t first, uint32_t count);
/* Writes the "lost record" pattern (NaN fields, flags = kFlagLost) into every record whose bit
 * is clear. */
void fill_missing_records(Frame &frame);

}  // namespace laser3d::rtp
