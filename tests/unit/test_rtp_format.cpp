// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* X-LASER3D wire format (gst/rtppolar/polar_rtp_format.*): header bytes at the offsets of
 * docs/rtp-payload.md, every parse refusal, sequence accounting, and the receiver's frame
 * reassembly under loss, reordering, duplication and hostile packets. Packets are built here
 * with write_header and hand-made bytes, independently of the payloader element. */
#include "caps_text.h"
#include "polar_rtp_format.h"

#include <laser3d/gst/media.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

using namespace laser3d;
using namespace laser3d::rtp;

namespace {

std::string profile_caps_string(int samples) {
  ProfileInfo info;
  info.samples = samples;
  info.geometry = ProfileGeometry::Polar;
  info.image_width = samples;
  info.image_height = 256;
  info.fps_n = 30;
  info.polar = PolarGrid{320.25, 241.125, 12.5, 0.5, -90, 360.0 / samples};
  CapsPtr caps(info.to_caps());
  GCharPtr text(gst_caps_to_string(caps.get()));
  return text.get();
}

StreamPtr profile_stream(int samples) {
  return describe_stream_string(profile_caps_string(samples), kDefaultMaxSamples);
}

std::vector<uint8_t> random_records(size_t count, size_t record, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<uint8_t> bytes(count * record);
  for (auto &b : bytes) b = uint8_t(rng());
  return bytes;
}

/* One packet as the payloader would build it (header + units). */
struct Packet {
  PacketInfo info;
  std::vector<uint8_t> payload;
};

std::vector<Packet> packetize(const std::vector<uint8_t> &records, MediaType media,
                              uint8_t caps_id, uint32_t frame, uint32_t per_packet,
                              uint16_t *seq, uint64_t pts) {
  const uint16_t rs = record_size(media);
  const uint32_t total = uint32_t(records.size() / rs);
  std::vector<Packet> out;
  uint32_t first = 0;
  do {
    const uint32_t n = std::min(per_packet, total - first);
    PayloadHeader h;
    h.media = media;
    h.caps_id = caps_id;
    h.unit_size = rs;
    h.frame = frame;
    h.total = total;
    h.first = first;
    h.pts = pts;
    h.duration = 33333333;
    Packet p;
    p.payload.resize(kPayloadHeaderSize + size_t(n) * rs);
    write_header(h, p.payload.data());
    if (n)
      std::memcpy(p.payload.data() + kPayloadHeaderSize, records.data() + size_t(first) * rs,
                  size_t(n) * rs);
    p.info.ssrc = 0x1234;
    p.info.seq = (*seq)++;
    p.info.rtp_timestamp = uint32_t(pts / 100000 * 9);
    p.info.marker = first + n == total;
    out.push_back(std::move(p));
    first += n;
  } while (first < total);
  return out;
}

std::vector<Packet> caps_packets(const std::string &caps, MediaType media, uint8_t id,
                                 uint32_t chunk, uint16_t *seq) {
  std::vector<Packet> out;
  for (size_t off = 0; off < caps.size(); off += chunk) {
    const size_t n = std::min<size_t>(chunk, caps.size() - off);
    PayloadHeader h;
    h.media = media;
    h.kind = PacketKind::Caps;
    h.caps_id = id;
    h.unit_size = 1;
    h.total = uint32_t(caps.size());
    h.first = uint32_t(off);
    Packet p;
    p.payload.resize(kPayloadHeaderSize + n);
    write_header(h, p.payload.data());
    std::memcpy(p.payload.data() + kPayloadHeaderSize, caps.data() + off, n);
    p.info.ssrc = 0x1234;
    p.info.seq = (*seq)++;
    out.push_back(std::move(p));
  }
  return out;
}

std::vector<Frame> feed(Depacketizer &d, const std::vector<Packet> &packets) {
  std::vector<Frame> frames;
  for (const Packet &p : packets) d.push(p.info, p.payload.data(), p.payload.size(), &frames);
  return frames;
}

bool is_lost_profile_record(const uint8_t *r) {
  ProfileSample s;
  std::memcpy(&s, r, sizeof s);
  return std::isnan(s.position) && std::isnan(s.strength) && std::isnan(s.width) &&
         s.flags == kFlagLost;
}

}  // namespace

TEST(RtpFormat, HeaderBytesAreBigEndianAtTheDocumentedOffsets) {
  PayloadHeader h;
  h.media = MediaType::Cloud;
  h.kind = PacketKind::Caps;
  h.caps_id = 0xA5;
  h.unit_size = 1;
  h.frame = 0x01020304;
  h.total = 0x00000500;
  h.first = 0x00000140;
  h.flags = kHdrDiscont | kHdrDtsIsPts;
  h.pts = 0x1122334455667788ull;
  h.duration = 33333333;
  uint8_t b[kPayloadHeaderSize];
  write_header(h, b);
  /* V=1 (001), MT=2 (10), K=1 -> 0b001'10'1'00 */
  EXPECT_EQ(b[0], 0x34);
  EXPECT_EQ(b[1], 0xA5);
  EXPECT_EQ(b[2], 0x00);
  EXPECT_EQ(b[3], 0x01);
  EXPECT_EQ(b[4], 0x01);
  EXPECT_EQ(b[7], 0x04);
  EXPECT_EQ(b[10], 0x05);
  EXPECT_EQ(b[14], 0x01);
  EXPECT_EQ(b[15], 0x40);
  EXPECT_EQ(b[16], 0x80);
  EXPECT_EQ(b[17], 0x01);
  EXPECT_EQ(b[18], 0x00);
  EXPECT_EQ(b[19], 0x00);
  EXPECT_EQ(b[20], 0x11);
  EXPECT_EQ(b[27], 0x88);
  EXPECT_EQ(b[28], 0x00);
  EXPECT_EQ(b[35], uint8_t(33333333 & 0xff));

  std::vector<uint8_t> payload(b, b + sizeof b);
  payload.resize(kPayloadHeaderSize + 0x10, 'x');
  ParsedPacket p;
  ASSERT_EQ(parse_packet(payload.data(), payload.size(), &p), PacketError::None);
  EXPECT_EQ(p.header.media, MediaType::Cloud);
  EXPECT_EQ(p.header.kind, PacketKind::Caps);
  EXPECT_EQ(p.header.caps_id, 0xA5);
  EXPECT_EQ(p.header.frame, 0x01020304u);
  EXPECT_EQ(p.header.total, 0x500u);
  EXPECT_EQ(p.header.first, 0x140u);
  EXPECT_EQ(p.header.flags, h.flags);
  EXPECT_EQ(p.header.pts, h.pts);
  EXPECT_EQ(p.header.duration, h.duration);
  EXPECT_EQ(p.count, 0x10u);
  EXPECT_EQ(p.units, payload.data() + kPayloadHeaderSize);
}

TEST(RtpFormat, ParseRefusesEveryMalformedShape) {
  auto make = [](MediaType media, uint16_t unit, uint32_t total, uint32_t first, size_t units) {
    PayloadHeader h;
    h.media = media;
    h.unit_size = unit;
    h.total = total;
    h.first = first;
    std::vector<uint8_t> v(kPayloadHeaderSize + units * unit);
    write_header(h, v.data());
    return v;
  };
  ParsedPacket p;
  auto good = make(MediaType::Profile, 16, 10, 0, 10);
  ASSERT_EQ(parse_packet(good.data(), good.size(), &p), PacketError::None);
  EXPECT_EQ(parse_packet(good.data(), kPayloadHeaderSize - 1, &p), PacketError::Truncated);
  EXPECT_EQ(parse_packet(good.data(), 0, &p), PacketError::Truncated);
  EXPECT_EQ(parse_packet(nullptr, 100, &p), PacketError::Truncated);
  auto v = good;
  v[0] = uint8_t((2 << 5) | (v[0] & 0x1f));
  EXPECT_EQ(parse_packet(v.data(), v.size(), &p), PacketError::BadVersion);
  v = good;
  v[0] = uint8_t((v[0] & ~0x18) | (3 << 3));
  EXPECT_EQ(parse_packet(v.data(), v.size(), &p), PacketError::BadMediaType);
  v = good;
  v[0] = uint8_t(v[0] & ~0x18);
  EXPECT_EQ(parse_packet(v.data(), v.size(), &p), PacketError::BadMediaType);
  auto wrong_size = make(MediaType::Profile, 20, 10, 0, 1);
  EXPECT_EQ(parse_packet(wrong_size.data(), wrong_size.size(), &p), PacketError::BadUnitSize);
  auto cloud_as_16 = make(MediaType::Cloud, 16, 10, 0, 1);
  EXPECT_EQ(parse_packet(cloud_as_16.data(), cloud_as_16.size(), &p), PacketError::BadUnitSize);
  EXPECT_EQ(parse_packet(good.data(), good.size() - 3, &p), PacketError::PartialUnit);
  auto empty = make(MediaType::Profile, 16, 10, 0, 0);
  EXPECT_EQ(parse_packet(empty.data(), empty.size(), &p), PacketError::Empty);
  auto empty_frame = make(MediaType::Cloud, 20, 0, 0, 0);
  EXPECT_EQ(parse_packet(empty_frame.data(), empty_frame.size(), &p), PacketError::None);
  auto beyond = make(MediaType::Profile, 16, 10, 5, 6);
  EXPECT_EQ(parse_packet(beyond.data(), beyond.size(), &p), PacketError::RangeBeyondFrame);
  auto wrap = make(MediaType::Profile, 16, 10, 0xFFFFFFFFu, 2);
  EXPECT_EQ(parse_packet(wrap.data(), wrap.size(), &p), PacketError::RangeBeyondFrame);

  PayloadHeader caps;
  caps.kind = PacketKind::Caps;
  caps.unit_size = 1;
  caps.total = uint32_t(kMaxCapsBytes + 1);
  std::vector<uint8_t> c(kPayloadHeaderSize + 8);
  write_header(caps, c.data());
  EXPECT_EQ(parse_packet(c.data(), c.size(), &p), PacketError::CapsTooLarge);
  caps.unit_size = 16;
  caps.total = 8;
  write_header(caps, c.data());
  EXPECT_EQ(parse_packet(c.data(), c.size(), &p), PacketError::BadUnitSize);
}

TEST(RtpFormat, RecordsPerPacketFillTheMtu) {
  EXPECT_EQ(records_per_packet(1400, 16), (1400u - 48u) / 16u);
  EXPECT_EQ(records_per_packet(1400, 20), (1400u - 48u) / 20u);
  EXPECT_EQ(records_per_packet(9000, 16), (9000u - 48u) / 16u);
  EXPECT_EQ(records_per_packet(min_mtu(16), 16), 1u);
  EXPECT_EQ(records_per_packet(min_mtu(16) - 1, 16), 0u);
  EXPECT_EQ(min_mtu(20), 68u);
}

TEST(RtpFormat, FlagsSurviveTheWire) {
  GstBuffer *b = gst_buffer_new();
  GST_BUFFER_FLAG_SET(b, GST_BUFFER_FLAG_DISCONT | GST_BUFFER_FLAG_GAP | GST_BUFFER_FLAG_DELTA_UNIT);
  GST_BUFFER_PTS(b) = 5;
  GST_BUFFER_DTS(b) = 5;
  const uint16_t wire = header_flags_from_buffer(b);
  EXPECT_EQ(wire, kHdrDiscont | kHdrGap | kHdrDeltaUnit | kHdrDtsIsPts);
  EXPECT_EQ(unsigned(buffer_flags_from_header(wire)),
            unsigned(GST_BUFFER_FLAG_DISCONT | GST_BUFFER_FLAG_GAP | GST_BUFFER_FLAG_DELTA_UNIT));
  gst_buffer_unref(b);
}

TEST(RtpFormat, CapsStringsFromTheNetworkAreValidated) {
  const std::string good = profile_caps_string(720);
  StreamPtr s = describe_stream_string(good, kDefaultMaxSamples);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->media, MediaType::Profile);
  EXPECT_EQ(s->record_size, 16);
  EXPECT_TRUE(s->fixed_count);
  EXPECT_EQ(s->records, 720u);
  std::string why;
  EXPECT_FALSE(describe_stream_string(good, 719, &why));
  EXPECT_NE(why.find("max-samples"), std::string::npos) << why;
  /* lists, ranges, arrays, nesting, other types: never reach any caps parser */
  for (const char *hostile : {
           "application/x-laser-profile, samples=(int){{{{1}}}}",
           "application/x-point-cloud, version=(int)1, organized=(boolean)false, frame={(tring)camera}",
           "application/x-laser-profile, samples=(int)[1, 8]",
           "application/x-laser-profile, samples=(int)<1, 8>",
           "application/x-laser-profile, a=((((int)1",
           "video/x-raw\n", "video/x-raw, format=GRAY8", "not caps at all ((",
           "\"1x\", a=(int)1", "application/x-laser-profilex, a=(int)1",
       }) {
    EXPECT_FALSE(describe_stream_string(hostile, kDefaultMaxSamples, &why)) << hostile;
    EXPECT_NE(why.find("caps string, byte "), std::string::npos) << why;
  }
  EXPECT_FALSE(describe_stream_string(std::string(kMaxCapsBytes + 1, 'a'), kDefaultMaxSamples));
  EXPECT_FALSE(describe_stream_string(good + "; \"1x\"", kDefaultMaxSamples, &why));
  EXPECT_NE(why.find("no lists, ranges or ';'"), std::string::npos) << why;
  /* a ';' inside a quoted string value is data, not a second structure */
  EXPECT_TRUE(describe_stream_string(good + ", note=(string)\"a\\\"; b\"", kDefaultMaxSamples, &why))
      << why;
  /* base64 for the SDP */
  auto round = decode_caps_from_sdp(encode_caps_for_sdp(good).c_str());
  ASSERT_TRUE(round);
  EXPECT_EQ(*round, good);
  EXPECT_FALSE(decode_caps_from_sdp(""));
  EXPECT_FALSE(decode_caps_from_sdp(nullptr));
}

/* The caps grammar (caps_text.h) against GStreamer's own serialiser: every caps string our
 * elements send parses back to equal caps, and everything outside the grammar is refused with the
 * byte offset of the fault. */
TEST(RtpFormat, CapsGrammarReadsWhatTheElementsSend) {
  ProfileInfo polar;
  polar.samples = 720;
  polar.geometry = ProfileGeometry::Polar;
  polar.image_width = 640;
  polar.image_height = 480;
  polar.fps_n = 30000;
  polar.fps_d = 1001;
  polar.undistorted = true;
  polar.polar = PolarGrid{320.25, 241.125, 12.5, 0.1, -90, 0.5};
  polar.intrinsics = Intrinsics{612.5, 611.0, 319.5, 239.5};
  polar.rectify_phi_deg = 1e-7;
  polar.rectify_omega_deg = -3.25;
  CloudInfo cloud;
  cloud.organized = true;
  cloud.points = 4194304;
  cloud.frame = CloudFrame::Scan;
  cloud.fps_n = 60;
  CloudInfo loose;
  for (GstCaps *raw : {polar.to_caps(), cloud.to_caps(), loose.to_caps()}) {
    CapsPtr caps(raw);
    GCharPtr text(gst_caps_to_string(caps.get()));
    std::string why;
    CapsPtr back = parse_caps_text(text.get(), &why);
    ASSERT_TRUE(back) << text.get() << ": " << why;
    EXPECT_TRUE(gst_caps_is_equal(back.get(), caps.get())) << text.get();
  }
  /* every whitelisted type, typed and untyped, with its limits */
  std::string why;
  CapsPtr all = parse_caps_text(
      "application/x-laser-profile, version=(int)-2147483648, samples=(uint)4294967295, "
      "geometry=(gint64)-9223372036854775808, width=(boolean)yes, height=(string)\"q\\\"uote\", "
      "undistorted=(double)-1.5e300, framerate=(float)0.25, center-x=(fraction)-30000/1001, "
      "center-y=7, radius-start=2.5, radius-step=25/2, angle-start=false, angle-step=camera, "
      "fx=\"x, y\"",
      &why);
  ASSERT_TRUE(all) << why;
  const GstStructure *s = gst_caps_get_structure(all.get(), 0);
  int i = 0, n = 0, d = 0;
  guint u = 0;
  gint64 i64 = 0;
  gboolean b = FALSE;
  double r = 0;
  float fl = 0;
  EXPECT_TRUE(gst_structure_get_int(s, "version", &i) && i == INT32_MIN);
  EXPECT_TRUE(gst_structure_get_uint(s, "samples", &u) && u == UINT32_MAX);
  EXPECT_TRUE(gst_structure_get_int64(s, "geometry", &i64) && i64 == INT64_MIN);
  EXPECT_TRUE(gst_structure_get_boolean(s, "width", &b) && b);
  EXPECT_STREQ(gst_structure_get_string(s, "height"), "q\"uote");
  EXPECT_TRUE(gst_structure_get_double(s, "undistorted", &r) && r == -1.5e300);
  EXPECT_TRUE(gst_structure_get(s, "framerate", G_TYPE_FLOAT, &fl, nullptr) && fl == 0.25f);
  EXPECT_TRUE(gst_structure_get_fraction(s, "center-x", &n, &d) && n == -30000 && d == 1001);
  EXPECT_TRUE(gst_structure_get_int(s, "center-y", &i) && i == 7);
  EXPECT_TRUE(gst_structure_get_double(s, "radius-start", &r) && r == 2.5);
  EXPECT_TRUE(gst_structure_get_fraction(s, "radius-step", &n, &d) && n == 25 && d == 2);
  EXPECT_TRUE(gst_structure_get_boolean(s, "angle-start", &b) && !b);
  EXPECT_STREQ(gst_structure_get_string(s, "angle-step"), "camera");
  EXPECT_STREQ(gst_structure_get_string(s, "fx"), "x, y");
  struct Refusal {
    const char *text;
    const char *reason;
  };
  const std::string p = "application/x-laser-profile, ";
  for (const Refusal &bad : std::initializer_list<Refusal>{
           /* issue 18: a quoted value with a type cast reached GStreamer's nested-caps parser */
           {"application/x-point-cloud, version=(int)1, organized=(boolean)false, "
            "frame=(string)camera, framerate=(GstCaps)\"foo/bar\\, a\\=\\{(tring)camera\\}\"",
            "byte 102: type (GstCaps) is not one of"},
           {"fx=(structure)\"s, b=(int)1;\"", "type (structure)"},
           {"fx=(GstStructure)\"s\"", "type (GstStructure)"},
           {"fx=(bitmask)0x3", "type (bitmask)"},
           {"fx=(int)2147483648", "fx out of range"},
           {"fx=(int)-2147483649", "fx out of range"},
           {"fx=(uint)-1", "fx out of range"},
           {"fx=(gint64)9223372036854775808", "fx out of range"},
           {"fx=(int)99999999999999999999", "fx out of range"},
           {"fx=(int)0x10", "fx out of range"},
           {"fx=(double)inf", "fx out of range"},
           {"fx=(double)nan", "fx out of range"},
           {"fx=(double)1e999", "fx out of range"},
           {"fx=(float)1e39", "fx out of range"},
           {"fx=(fraction)1/0", "fx out of range"},
           {"fx=(fraction)1/-2", "fx out of range"},
           {"fx=(boolean)maybe", "fx out of range"},
           {"fx=(int)\"5\"", "quoted value for a non-string"},
           {"fx=(string)\"open", "unterminated"},
           {"fx=(string)\"\\101\"", "unsupported escape"},
           {"fx=(int)1, fx=(int)2", "given twice"},
           {"1a=(int)1", "must start with a letter"},
           {"fx=", "a value is expected"},
           {"fx(int)1", "'=' expected"},
           {"fx=(int", "type (int"},
           {"fx=(int)1 fy=(int)2", "',' expected"},
           {"fx=(int)1,", "must start with a letter"},
       }) {
    const std::string text = std::strncmp(bad.text, "application/", 12) ? p + bad.text : bad.text;
    EXPECT_FALSE(parse_caps_text(text, &why)) << text;
    EXPECT_NE(why.find(bad.reason), std::string::npos) << text << " -> " << why;
  }
  std::string many = "application/x-point-cloud";
  for (size_t k = 0; k <= kMaxCapsFields; ++k) {
    many += ", f" + std::to_string(k) + "=1";
    g_quark_from_string(("f" + std::to_string(k)).c_str()); /* known names: no budget spent */
  }
  EXPECT_FALSE(parse_caps_text(many, &why));
  EXPECT_NE(why.find("more than 64 fields"), std::string::npos) << why;
  EXPECT_FALSE(parse_caps_text(p + "fx=\"\xc3\xa9\"", &why));
  EXPECT_NE(why.find("non-ASCII"), std::string::npos) << why;
}

/* Field names our media types do not define travel (docs/rtp-payload.md goal 1), but each new
 * one becomes a GQuark that GLib never frees: a process takes at most 64 new names, then refuses
 * them before GStreamer sees them; names it knows, and our own fields, always pass. */
TEST(RtpFormat, NewFieldNamesFromTheNetworkAreBounded) {
  const std::string p = std::string(kProfileMediaType) + ", ";
  std::string why;
  int accepted = 0;
  for (int k = 0; k < 100; ++k) {
    const std::string name = "zz-sender-invented-" + std::to_string(k);
    if (parse_caps_text(p + name + "=(int)1", &why)) {
      ++accepted;
      continue;
    }
    EXPECT_NE(why.find("already took 64 field names"), std::string::npos) << why;
    EXPECT_EQ(g_quark_try_string(name.c_str()), GQuark(0)) << name << " became a quark";
  }
  EXPECT_LE(accepted, 64);
  EXPECT_GE(accepted, 40) << "room for a deployment's own fields (other tests took a few)";
  /* once the budget is spent: names that are quarks already, our fields, the first names */
  EXPECT_TRUE(parse_caps_text(p + "zz-sender-invented-0=7, version=(int)1, samples=720", &why))
      << why;
  g_quark_from_static_string("zz-known-to-this-process");
  EXPECT_TRUE(parse_caps_text(p + "zz-known-to-this-process=1/1", &why)) << why;
  EXPECT_FALSE(parse_caps_text(p + std::string(65, 'q') + "=1", &why));
  EXPECT_NE(why.find("longer than 64"), std::string::npos) << why;
}

TEST(RtpFormat, SequenceTrackerCountsGapsReorderDuplicatesAndWraps) {
  SequenceTracker t;
  uint32_t gap = 0;
  using V = SequenceTracker::Verdict;
  EXPECT_EQ(t.observe(65530, &gap), V::First);
  EXPECT_EQ(t.observe(65531, &gap), V::InOrder);
  EXPECT_EQ(gap, 0u);
  EXPECT_EQ(t.observe(65534, &gap), V::InOrder); /* 65532, 65533 missing */
  EXPECT_EQ(gap, 2u);
  EXPECT_EQ(t.observe(65532, &gap), V::Recovered);
  EXPECT_EQ(t.observe(65532, &gap), V::Duplicate);
  EXPECT_EQ(t.observe(1, &gap), V::InOrder); /* wrap: 65535, 0 missing */
  EXPECT_EQ(gap, 2u);
  EXPECT_EQ(t.observe(0, &gap), V::Recovered);
  EXPECT_EQ(t.observe(1, &gap), V::Duplicate);
  EXPECT_EQ(t.observe(65529, &gap), V::Early); /* before the first one seen */
  /* a jump is accepted only when the next packet confirms it */
  EXPECT_EQ(t.observe(30000, &gap), V::Jump);
  EXPECT_EQ(t.observe(2, &gap), V::InOrder);
  EXPECT_EQ(t.observe(40000, &gap), V::Jump);
  EXPECT_EQ(t.observe(40001, &gap), V::Restart);
  EXPECT_EQ(t.observe(40002, &gap), V::InOrder);
  EXPECT_EQ(gap, 0u);
}

TEST(RtpFormat, BitmapsMarkAndCountRanges) {
  std::vector<uint64_t> bits(3, 0);
  mark_range(bits, 60, 10);
  EXPECT_EQ(count_marked(bits, 0, 192), 10u);
  EXPECT_EQ(count_marked(bits, 59, 2), 1u);
  EXPECT_EQ(count_marked(bits, 69, 2), 1u);
  EXPECT_EQ(bits[0], ~uint64_t(0) << 60);
  EXPECT_EQ(bits[1], uint64_t(0x3f));
  mark_range(bits, 64, 128);
  EXPECT_EQ(count_marked(bits, 0, 192), 4u + 128u);
}

class Reassembly : public ::testing::Test {
 protected:
  void SetUp() override {
    stream = profile_stream(720);
    ASSERT_TRUE(stream);
    d.set_out_of_band_caps(7, stream);
  }
  /* `frames` frames of 720 records, 84 records per packet (mtu 1400): 9 packets each. */
  std::vector<std::vector<Packet>> make_frames(int frames) {
    std::vector<std::vector<Packet>> out;
    for (int f = 0; f < frames; ++f) {
      records.push_back(random_records(720, 16, 100 + f));
      out.push_back(packetize(records.back(), MediaType::Profile, 7, f, 84, &seq,
                              uint64_t(f) * 33333333));
    }
    return out;
  }
  StreamPtr stream;
  Depacketizer d;
  uint16_t seq = 65000; /* wraps during the tests */
  std::vector<std::vector<uint8_t>> records;
};

TEST_F(Reassembly, CompleteFramesAreBitExactAndInOrder) {
  auto frames = make_frames(20);
  std::vector<Packet> all;
  for (auto &f : frames) all.insert(all.end(), f.begin(), f.end());
  auto out = feed(d, all);
  ASSERT_EQ(out.size(), 20u);
  for (size_t i = 0; i < out.size(); ++i) {
    EXPECT_EQ(out[i].number, i);
    EXPECT_FALSE(out[i].filled);
    EXPECT_FALSE(out[i].discont);
    EXPECT_EQ(out[i].pts, uint64_t(i) * 33333333);
    EXPECT_EQ(out[i].records, records[i]);
  }
  const Counters &c = d.counters();
  EXPECT_EQ(c.frames, 20u);
  EXPECT_EQ(c.packets, 180u);
  EXPECT_EQ(c.packets_lost + c.packets_malformed + c.packets_duplicated + c.frames_incomplete, 0u);
}

TEST_F(Reassembly, FillSetsExactlyTheLostRangeToNaN) {
  auto frames = make_frames(3);
  std::vector<Packet> all;
  for (size_t f = 0; f < frames.size(); ++f)
    for (size_t k = 0; k < frames[f].size(); ++k)
      if (!(f == 1 && k == 4)) all.push_back(frames[f][k]); /* records 336..419 of frame 1 */
  auto out = feed(d, all);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_TRUE(out[1].filled);
  for (int i = 0; i < 720; ++i) {
    const uint8_t *got = out[1].records.data() + i * 16;
    if (i >= 336 && i < 420)
      EXPECT_TRUE(is_lost_profile_record(got)) << i;
    else
      EXPECT_EQ(std::memcmp(got, records[1].data() + i * 16, 16), 0) << i;
  }
  EXPECT_EQ(out[0].records, records[0]);
  EXPECT_EQ(out[2].records, records[2]);
  EXPECT_EQ(d.counters().packets_lost, 1u);
  EXPECT_EQ(d.counters().frames_incomplete, 1u);
  EXPECT_EQ(d.counters().frames, 3u);
}

TEST_F(Reassembly, DropModeNeverEmitsAPartialFrame) {
  d.configure({kDefaultMaxSamples, false});
  auto frames = make_frames(4);
  std::vector<Packet> all;
  for (size_t f = 0; f < frames.size(); ++f)
    for (size_t k = 0; k < frames[f].size(); ++k)
      if (!(f == 1 && k == 8) && !(f == 2 && k == 0)) all.push_back(frames[f][k]);
  auto out = feed(d, all);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].number, 0u);
  EXPECT_EQ(out[1].number, 3u);
  EXPECT_TRUE(out[1].discont);
  EXPECT_EQ(out[1].records, records[3]);
  EXPECT_EQ(d.counters().frames_incomplete, 2u);
  EXPECT_EQ(d.counters().packets_lost, 2u);
}

TEST_F(Reassembly, ReorderingWithinAndAcrossFramesIsRepaired) {
  auto frames = make_frames(3);
  std::vector<Packet> all;
  for (auto &f : frames) all.insert(all.end(), f.begin(), f.end());
  std::swap(all[2], all[6]);   /* inside frame 0 */
  std::swap(all[8], all[10]);  /* last of frame 0 after the 2nd of frame 1 */
  std::swap(all[17], all[18]); /* frame boundary */
  auto out = feed(d, all);
  ASSERT_EQ(out.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(out[i].number, uint32_t(i));
    EXPECT_FALSE(out[i].filled);
    EXPECT_EQ(out[i].records, records[i]);
  }
  EXPECT_EQ(d.counters().packets_lost, 0u);
    /* 4 (2<->6: 3, 4, 5, 2 fill a gap), 2 (9, 8), 1 (17) */
  EXPECT_EQ(d.counters().packets_reordered, 7u);
}

TEST_F(Reassembly, DuplicatesAreCountedNotMerged) {
  auto frames = make_frames(2);
  std::vector<Packet> all = frames[0];
  all.insert(all.begin() + 3, frames[0][1]); /* same sequence number again */
  Packet twin = frames[0][2];
  twin.info.seq = 64990; /* same records, a sequence number before the stream's first */
  all.insert(all.begin() + 5, twin);
  all.insert(all.end(), frames[1].begin(), frames[1].end());
  auto out = feed(d, all);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].records, records[0]);
  /* one by sequence number, one by the records it covers */
  EXPECT_EQ(d.counters().packets_duplicated, 2u);
  EXPECT_EQ(d.counters().packets_malformed, 0u);
}

TEST_F(Reassembly, LatePacketOfAFinishedFrameIsCountedNotMerged) {
  auto frames = make_frames(4);
  std::vector<Packet> all;
  Packet straggler = frames[0][3];
  for (size_t f = 0; f < frames.size(); ++f)
    for (size_t k = 0; k < frames[f].size(); ++k)
      if (!(f == 0 && k == 3)) all.push_back(frames[f][k]);
  all.push_back(straggler); /* after frames 1..3 completed */
  auto out = feed(d, all);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_TRUE(out[0].filled);
  EXPECT_EQ(d.counters().packets_late, 1u);
  EXPECT_EQ(d.counters().packets_lost, 0u); /* it did arrive, just too late */
  EXPECT_EQ(d.counters().packets_reordered, 1u);
}

TEST_F(Reassembly, WholeLostFramesAreCounted) {
  auto frames = make_frames(6);
  std::vector<Packet> all;
  for (size_t f = 0; f < frames.size(); ++f)
    if (f != 2 && f != 3) all.insert(all.end(), frames[f].begin(), frames[f].end());
  auto out = feed(d, all);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_EQ(out[2].number, 4u);
  EXPECT_TRUE(out[2].discont);
  EXPECT_EQ(d.counters().frames_lost, 2u);
  EXPECT_EQ(d.counters().packets_lost, 18u);
}

TEST_F(Reassembly, InBandCapsAreAssembledFromFragments) {
  Depacketizer late;
  auto frames = make_frames(2);
  const std::string caps = stream->caps_string;
  std::vector<Packet> all = frames[0]; /* before any caps: skipped */
  auto cp = caps_packets(caps, MediaType::Profile, 7, 40, &seq);
  ASSERT_GT(cp.size(), 5u);
  std::swap(cp[1], cp[3]); /* fragments may arrive reordered too */
  for (auto &p : cp) p.info.seq = 0;
  all.insert(all.end(), cp.begin(), cp.end());
  all.insert(all.end(), frames[1].begin(), frames[1].end());
  /* renumber the whole stream in arrival order (the swap above is not an RTP reorder here) */
  uint16_t s = 10;
  for (auto &p : all) p.info.seq = s++;
  auto out = feed(late, all);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].number, 1u);
  EXPECT_EQ(out[0].records, records[1]);
  EXPECT_EQ(out[0].stream->caps_string, caps);
  EXPECT_EQ(late.counters().packets_no_caps, 9u);
  EXPECT_EQ(late.counters().caps_received, 1u);
}

TEST_F(Reassembly, HostilePacketsAreCountedAndSkipped) {
  auto frames = make_frames(1);
  Depacketizer::Config small{1000, true};
  d.configure(small);
  auto push = [&](Packet p) {
    std::vector<Frame> out;
    p.info.seq = seq++;
    const PacketError e = d.push(p.info, p.payload.data(), p.payload.size(), &out);
    EXPECT_TRUE(out.empty());
    return e;
  };
  Packet base = frames[0][0];
  auto with_header = [&](auto edit) {
    Packet p = base;
    ParsedPacket parsed;
    EXPECT_EQ(parse_packet(p.payload.data(), p.payload.size(), &parsed), PacketError::None);
    PayloadHeader h = parsed.header;
    edit(h, p);
    write_header(h, p.payload.data());
    return p;
  };
  Packet truncated = base;
  truncated.payload.resize(20);
  EXPECT_EQ(push(truncated), PacketError::Truncated);
  Packet zero = base;
  zero.payload.clear();
  EXPECT_EQ(push(zero), PacketError::Truncated);
  EXPECT_EQ(push(with_header([](PayloadHeader &h, Packet &) { h.first = 700; })),
            PacketError::RangeBeyondFrame);
  /* a count over max-samples (1000 here) never allocates: refused before any frame exists */
  EXPECT_EQ(push(with_header([](PayloadHeader &h, Packet &) { h.total = 0xFFFFFFF0u; })),
            PacketError::OverMaxSamples);
  EXPECT_EQ(push(with_header([](PayloadHeader &h, Packet &) { h.total = 721; })),
            PacketError::CapsMismatch);
  EXPECT_EQ(push(with_header([](PayloadHeader &h, Packet &) { h.media = MediaType::Cloud; h.unit_size = 20; })),
            PacketError::PartialUnit);
  EXPECT_EQ(push(with_header([](PayloadHeader &h, Packet &) { h.unit_size = 20; })),
            PacketError::BadUnitSize);
  const uint64_t malformed_before_caps = d.counters().packets_malformed;
  EXPECT_EQ(push(with_header([](PayloadHeader &h, Packet &) { h.caps_id = 8; })), PacketError::None);
  EXPECT_EQ(d.counters().packets_no_caps, 1u);
  EXPECT_EQ(d.counters().packets_malformed, malformed_before_caps);
  /* inconsistent with the frame's first packet */
  EXPECT_EQ(push(base), PacketError::None);
  Packet other_pts = frames[0][1];
  {
    ParsedPacket parsed;
    parse_packet(other_pts.payload.data(), other_pts.payload.size(), &parsed);
    PayloadHeader h = parsed.header;
    h.pts += 1;
    write_header(h, other_pts.payload.data());
  }
  EXPECT_EQ(push(other_pts), PacketError::Inconsistent);
  /* overlapping another packet's records partly */
  Packet overlap = frames[0][1];
  {
    ParsedPacket parsed;
    parse_packet(overlap.payload.data(), overlap.payload.size(), &parsed);
    PayloadHeader h = parsed.header;
    h.first = 40;
    write_header(h, overlap.payload.data());
  }
  EXPECT_EQ(push(overlap), PacketError::OverlapsReceived);
  /* marker on a packet that does not end the frame */
  Packet marked = frames[0][1];
  marked.info.marker = true;
  EXPECT_EQ(push(marked), PacketError::Inconsistent);
  EXPECT_EQ(d.counters().packets_malformed, malformed_before_caps + 3);
  /* bad in-band caps: counted once when assembled */
  auto bad = caps_packets("application/x-laser-profile, version=(int)1", MediaType::Profile, 9,
                          100, &seq);
  for (auto &p : bad) push(p);
  EXPECT_EQ(d.counters().packets_malformed, malformed_before_caps + 4);
  /* the stream still decodes afterwards */
  std::vector<Frame> out;
  for (size_t k = 1; k < frames[0].size(); ++k) {
    Packet p = frames[0][k];
    p.info.seq = seq++;
    d.push(p.info, p.payload.data(), p.payload.size(), &out);
  }
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].records, records[0]);
}

TEST_F(Reassembly, ANewSenderRestartsTheStream) {
  auto frames = make_frames(2);
  std::vector<Packet> all = frames[0];
  /* frame 1 cut short: 5 of its 9 packets, 420 of 720 records (over min_received) */
  all.insert(all.end(), frames[1].begin(), frames[1].begin() + 5);
  std::vector<uint8_t> fresh = random_records(720, 16, 999);
  uint16_t other_seq = 17;
  auto restarted = packetize(fresh, MediaType::Profile, 7, 0, 84, &other_seq, 0);
  for (auto &p : restarted) p.info.ssrc = 0xBEEF;
  all.insert(all.end(), restarted.begin(), restarted.end());
  auto out = feed(d, all);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].records, records[0]);
  EXPECT_TRUE(out[1].filled); /* the old sender's last frame, finished at the switch */
  EXPECT_EQ(out[2].number, 0u);
  EXPECT_EQ(out[2].records, fresh); /* the packets held while on probation were replayed */
  EXPECT_EQ(d.counters().packets_other_source, 0u);
}

/* Issue 18 item 6: only valid packets count towards a new sender, and only when nothing from
 * the current one comes between them. */
TEST_F(Reassembly, StrayOrInterleavedSourcesNeverRestartTheStream) {
  auto frames = make_frames(3);
  std::vector<Packet> all(frames[0].begin(), frames[0].begin() + 3);
  for (int k = 0; k < 10; ++k) { /* truncated packets with new SSRCs */
    Packet t = frames[0][3];
    t.payload.resize(20);
    t.info.ssrc = 0x9000 + uint32_t(k % 2);
    all.push_back(t);
  }
  all.insert(all.end(), frames[0].begin() + 3, frames[0].end());
  /* a second, valid sender interleaved packet by packet with the first */
  std::vector<uint8_t> other = random_records(720, 16, 4242);
  uint16_t other_seq = 3;
  auto intruder = packetize(other, MediaType::Profile, 7, 1, 84, &other_seq, 33333333);
  for (size_t k = 0; k < frames[1].size(); ++k) {
    intruder[k].info.ssrc = 0xBAD;
    all.push_back(intruder[k]);
    all.push_back(frames[1][k]);
  }
  all.insert(all.end(), frames[2].begin(), frames[2].end());
  auto out = feed(d, all);
  ASSERT_EQ(out.size(), 3u);
  for (size_t f = 0; f < 3; ++f) {
    EXPECT_EQ(out[f].number, f);
    EXPECT_FALSE(out[f].filled);
    EXPECT_EQ(out[f].records, records[f]);
  }
  EXPECT_EQ(d.counters().packets_malformed, 10u);
  EXPECT_EQ(d.counters().packets_other_source, frames[1].size());
}

/* Issue 18 item 6: the SDP's caps for an id are the authority; in-band caps cannot replace
 * them, and they survive a new sender (in-band ones do not). */
TEST_F(Reassembly, InBandCapsNeverReplaceTheSdpCaps) {
  auto frames = make_frames(1);
  std::vector<Packet> all = caps_packets(profile_caps_string(360), MediaType::Profile, 7, 500, &seq);
  all.insert(all.end(), frames[0].begin(), frames[0].end());
  auto out = feed(d, all);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].records, records[0]);
  EXPECT_EQ(out[0].stream->records, 720u);
  EXPECT_EQ(d.counters().packets_malformed, 1u);
  EXPECT_EQ(d.counters().caps_received, 0u);
  /* a new sender (SSRC 0xBEEF) still decodes under the SDP's caps id 7 */
  std::vector<uint8_t> fresh = random_records(720, 16, 77);
  uint16_t other_seq = 500;
  auto restarted = packetize(fresh, MediaType::Profile, 7, 0, 84, &other_seq, 0);
  for (auto &p : restarted) p.info.ssrc = 0xBEEF;
  out = feed(d, restarted);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].records, fresh);
}

/* Issue 18 item 5: one packet announcing a large frame is not amplified into a frame of NaN. */
TEST_F(Reassembly, FillDropsFramesBelowMinReceived) {
  CloudInfo ci;
  ci.organized = false;
  CapsPtr caps(ci.to_caps());
  d.set_out_of_band_caps(3, describe_stream(caps.get()));
  auto one_packet = [&](uint32_t frame, uint32_t received) {
    std::vector<uint8_t> r = random_records(received, 20, frame);
    auto p = packetize(r, MediaType::Cloud, 3, frame, received, &seq, frame * 1000);
    ParsedPacket parsed;
    parse_packet(p[0].payload.data(), p[0].payload.size(), &parsed);
    PayloadHeader h = parsed.header;
    h.total = kDefaultMaxSamples; /* announces 262144 points, carries `received` */
    write_header(h, p[0].payload.data());
    p[0].info.marker = false;
    return p[0];
  };
  std::vector<Packet> all;
  for (uint32_t f = 0; f < 50; ++f) all.push_back(one_packet(f, 67));
  auto out = feed(d, all);
  d.drain(&out);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(d.counters().frames_sparse, 50u);
  EXPECT_EQ(d.counters().frames_incomplete, 50u);
  /* the threshold is the fraction of records received: exactly half passes */
  Depacketizer half;
  half.set_out_of_band_caps(3, describe_stream(caps.get()));
  Depacketizer::Config config;
  config.min_received = 67.0 / double(kDefaultMaxSamples);
  half.configure(config);
  out = feed(half, {one_packet(100, 67), one_packet(101, 66)});
  half.drain(&out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].number, 100u);
  EXPECT_TRUE(out[0].filled);
  EXPECT_EQ(half.counters().frames_sparse, 1u);
}

TEST_F(Reassembly, EmptyUnorganizedCloudIsAFrame) {
  CloudInfo ci;
  ci.organized = false;
  CapsPtr caps(ci.to_caps());
  StreamPtr cloud = describe_stream(caps.get());
  ASSERT_TRUE(cloud);
  EXPECT_FALSE(cloud->fixed_count);
  d.set_out_of_band_caps(3, cloud);
  std::vector<uint8_t> none;
  auto p = packetize(none, MediaType::Cloud, 3, 0, 67, &seq, 0);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_TRUE(p[0].info.marker);
  auto out = feed(d, p);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_TRUE(out[0].records.empty());
}
