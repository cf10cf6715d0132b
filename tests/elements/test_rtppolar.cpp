// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* rtppolarpay / rtppolardepay with GstHarness: bit-exact round trips of both media types over
 * MTUs 200..9000 and 1..8192 records (NaN payloads included, caps equal to the sender's),
 * packet sizes and record boundaries, deterministic loss/duplication/reordering with counters
 * checked against what was done, seeded identity drop-probability in a pipeline, hand-made
 * malformed packets, in-band caps for late joiners, SDP caps, caps changes, timestamps and
 * reference timestamp metas, errors and the stats message. The expected packet contents are
 * derived here from the documented byte offsets (docs/rtp-payload.md), not from the format
 * library. */
#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>

#include <gst/app/gstappsink.h>
#include <gst/app/gstappsrc.h>
#include <gst/check/gstharness.h>
#include <gst/rtp/gstrtpbasepayload.h>
#include <gst/rtp/gstrtpbuffer.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <random>
#include <set>

#include "test_util.h"

using namespace laser3d;

namespace {

constexpr size_t kRtpHeader = 12, kOurHeader = 36;
constexpr GstClockTime kFrameDuration = 33333333;

GstCaps *profile_caps(int samples, bool polar = true) {
  ProfileInfo info;
  info.samples = samples;
  info.geometry = polar ? ProfileGeometry::Polar : ProfileGeometry::Rows;
  info.image_width = polar ? samples : 640;
  info.image_height = polar ? 256 : samples;
  info.fps_n = 30000;
  info.fps_d = 1001;
  info.undistorted = true;
  if (polar) info.polar = PolarGrid{320.0 / 3.0, 241.125, 12.5, 1e-7 + 0.5, -90.0, 360.0 / samples};
  info.intrinsics = Intrinsics{375.5, 375.25, 319.5 + 1.0 / 7.0, 239.5};
  info.rectify_phi_deg = 0.3;
  info.rectify_omega_deg = -1.0 / 3.0;
  GstCaps *caps = info.to_caps();
  /* a field media.h does not know travels too */
  gst_caps_set_simple(caps, "laser-wavelength-nm", G_TYPE_DOUBLE, 650.5, "note", G_TYPE_STRING,
                      "pipe \"A\", run 3", nullptr);
  return caps;
}

GstCaps *cloud_caps(int points, bool organized = true) {
  CloudInfo info;
  info.organized = organized;
  info.points = organized ? points : 0;
  info.frame = CloudFrame::Scan;
  info.fps_n = 15;
  return info.to_caps();
}

/* Random bytes with NaNs of every kind (quiet, signalling, negative, with payload bits). */
std::vector<uint8_t> make_records(size_t count, size_t record, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<uint8_t> bytes(count * record);
  for (auto &b : bytes) b = uint8_t(rng());
  const uint32_t nans[] = {0x7fc00000u, 0x7f800001u, 0xffc12345u, 0x7fbfffffu, 0xff800000u};
  for (size_t i = 0; i < count; i += 3) {
    const uint32_t v = nans[(i / 3) % 5];
    std::memcpy(bytes.data() + i * record, &v, 4);
  }
  return bytes;
}

GstBuffer *buffer_of(const std::vector<uint8_t> &bytes, GstClockTime pts) {
  GstBuffer *b = gst_buffer_new_allocate(nullptr, bytes.size(), nullptr);
  if (!bytes.empty()) gst_buffer_fill(b, 0, bytes.data(), bytes.size());
  GST_BUFFER_PTS(b) = pts;
  GST_BUFFER_DTS(b) = pts;
  GST_BUFFER_DURATION(b) = kFrameDuration;
  return b;
}

std::vector<uint8_t> bytes_of(GstBuffer *b) {
  std::vector<uint8_t> v(gst_buffer_get_size(b));
  if (!v.empty()) gst_buffer_extract(b, 0, v.data(), v.size());
  return v;
}

std::vector<GstBuffer *> pull_all(GstHarness *h) {
  std::vector<GstBuffer *> out;
  while (GstBuffer *b = gst_harness_try_pull(h)) out.push_back(b);
  return out;
}

void unref_all(std::vector<GstBuffer *> &v) {
  for (GstBuffer *b : v) gst_buffer_unref(b);
  v.clear();
}

/* Our header read at the documented offsets (big-endian). */
struct Wire {
  unsigned version, media, kind, caps_id, unit;
  uint32_t frame, total, first;
  uint64_t pts;
  size_t units;
  bool marker;
  uint16_t seq;
};
uint32_t be32(const uint8_t *p) { return (uint32_t(p[0]) << 24) | (p[1] << 16) | (p[2] << 8) | p[3]; }
Wire read_wire(GstBuffer *packet) {
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  EXPECT_TRUE(gst_rtp_buffer_map(packet, GST_MAP_READ, &rtp));
  const auto *p = static_cast<const uint8_t *>(gst_rtp_buffer_get_payload(&rtp));
  const size_t len = gst_rtp_buffer_get_payload_len(&rtp);
  Wire w{};
  EXPECT_GE(len, kOurHeader);
  w.version = p[0] >> 5;
  w.media = (p[0] >> 3) & 3;
  w.kind = (p[0] >> 2) & 1;
  w.caps_id = p[1];
  w.unit = (p[2] << 8) | p[3];
  w.frame = be32(p + 4);
  w.total = be32(p + 8);
  w.first = be32(p + 12);
  w.pts = (uint64_t(be32(p + 20)) << 32) | be32(p + 24);
  w.units = w.unit ? (len - kOurHeader) / w.unit : 0;
  EXPECT_EQ(w.unit ? (len - kOurHeader) % w.unit : 0u, 0u) << "a unit split across packets";
  w.marker = gst_rtp_buffer_get_marker(&rtp);
  w.seq = gst_rtp_buffer_get_seq(&rtp);
  gst_rtp_buffer_unmap(&rtp);
  return w;
}

guint64 counter(GstElement *e, const char *name) {
  guint64 v = 0;
  g_object_get(e, name, &v, nullptr);
  return v;
}

GstCaps *plain_rtp_caps() {
  return gst_caps_from_string("application/x-rtp, media=(string)application, "
                              "clock-rate=(int)90000, encoding-name=(string)X-LASER3D, "
                              "payload=(int)96");
}

/* Payloads `frames` through rtppolarpay and returns the packets and the RTP caps. */
struct Payloaded {
  std::vector<GstBuffer *> packets;
  GstCaps *rtp_caps = nullptr;
  std::vector<std::vector<uint8_t>> frames;
  ~Payloaded() {
    unref_all(packets);
    if (rtp_caps) gst_caps_unref(rtp_caps);
  }
};

void payload_frames(Payloaded *out, GstCaps *media_caps, size_t records, size_t record_size,
                    int frames, guint mtu, int config_interval = 0, uint32_t seed = 1) {
  test::HarnessPtr h = gst_harness_new("rtppolarpay");
  g_object_set(h->element, "mtu", mtu, "config-interval", config_interval, nullptr);
  gst_harness_set_src_caps(h, media_caps);
  for (int f = 0; f < frames; ++f) {
    out->frames.push_back(make_records(records, record_size, seed + f));
    ASSERT_EQ(gst_harness_push(h, buffer_of(out->frames.back(), f * kFrameDuration)),
              GST_FLOW_OK);
  }
  out->packets = pull_all(h);
  out->rtp_caps = gst_pad_get_current_caps(h->sinkpad);
  h.reset();
}

struct Depayloaded {
  std::vector<GstBuffer *> frames;
  GstCaps *caps = nullptr;
  GstElement *element = nullptr;
  test::HarnessPtr h = nullptr;
  ~Depayloaded() {
    unref_all(frames);
    if (caps) gst_caps_unref(caps);
    if (h) h.reset();
  }
  guint64 count(const char *name) const { return counter(element, name); }
};

/* Pushes `packets` (refs taken) into rtppolardepay, then EOS. */
void depayload(Depayloaded *out, const std::vector<GstBuffer *> &packets, GstCaps *rtp_caps,
               const char *partial = "fill") {
  out->h = gst_harness_new("rtppolardepay");
  out->element = out->h->element;
  gst_util_set_object_arg(G_OBJECT(out->element), "partial", partial);
  gst_harness_set_src_caps(out->h, gst_caps_ref(rtp_caps));
  for (GstBuffer *p : packets) ASSERT_EQ(gst_harness_push(out->h, gst_buffer_ref(p)), GST_FLOW_OK);
  ASSERT_TRUE(gst_harness_push_event(out->h, gst_event_new_eos()));
  out->frames = pull_all(out->h);
  out->caps = gst_pad_get_current_caps(out->h->sinkpad);
}

GstClockTime sender_pts_of(GstBuffer *b) {
  CapsPtr ref(gst_caps_from_string("timestamp/x-laser3d-sender-pts"));
  GstReferenceTimestampMeta *m = gst_buffer_get_reference_timestamp_meta(b, ref.get());
  return m ? m->timestamp : GST_CLOCK_TIME_NONE;
}

bool is_lost(const uint8_t *record, size_t size) {
  float f[4];
  uint32_t flags;
  std::memcpy(f, record, size - 4);
  std::memcpy(&flags, record + size - 4, 4);
  for (size_t i = 0; i < (size - 4) / 4; ++i)
    if (!std::isnan(f[i])) return false;
  return flags == kFlagLost;
}

}  // namespace

/* ---------------------------------------------------------------- round trips */

struct RoundTripCase {
  bool cloud;
  int records;
  guint mtu;
};

class RoundTrip : public ::testing::TestWithParam<RoundTripCase> {};

TEST_P(RoundTrip, BitExactCapsEqualPacketsWithinMtu) {
  const RoundTripCase c = GetParam();
  const size_t rs = c.cloud ? sizeof(CloudPoint) : sizeof(ProfileSample);
  CapsPtr media(c.cloud ? cloud_caps(c.records) : profile_caps(c.records));
  Payloaded sent;
  payload_frames(&sent, gst_caps_ref(media.get()), c.records, rs, 3, c.mtu, 0,
                 uint32_t(c.records * 7 + c.mtu));
  ASSERT_FALSE(HasFatalFailure());
  const size_t per_packet = (c.mtu - kRtpHeader - kOurHeader) / rs;
  const size_t data_packets = (c.records + per_packet - 1) / per_packet;
  size_t caps_packets = 0, records_seen = 0;
  for (GstBuffer *p : sent.packets) {
    EXPECT_LE(gst_buffer_get_size(p), c.mtu);
    const Wire w = read_wire(p);
    EXPECT_EQ(w.version, 1u);
    EXPECT_EQ(w.media, c.cloud ? 2u : 1u);
    if (w.kind == 1) {
      caps_packets++;
      EXPECT_FALSE(w.marker);
      continue;
    }
    EXPECT_EQ(w.unit, rs);
    EXPECT_EQ(w.total, uint32_t(c.records));
    EXPECT_EQ(w.first, records_seen % c.records);
    EXPECT_EQ(w.marker, w.first + w.units == w.total);
    EXPECT_EQ(w.units, std::min(per_packet, size_t(c.records) - w.first));
    records_seen += w.units;
  }
  EXPECT_EQ(records_seen, size_t(3 * c.records));
  EXPECT_EQ(sent.packets.size(), 3 * data_packets + caps_packets);
  EXPECT_GE(caps_packets, 1u); /* config-interval=0: once, at the start */

  Depayloaded got;
  CapsPtr in_band_only(plain_rtp_caps());
  depayload(&got, sent.packets, in_band_only.get());
  ASSERT_EQ(got.frames.size(), 3u);
  ASSERT_TRUE(got.caps);
  EXPECT_TRUE(gst_caps_is_equal(got.caps, media.get()))
      << "sent " << GCharPtr(gst_caps_to_string(media.get())).get() << "\ngot  "
      << GCharPtr(gst_caps_to_string(got.caps)).get();
  for (int f = 0; f < 3; ++f) {
    EXPECT_EQ(bytes_of(got.frames[f]), sent.frames[f]) << "frame " << f;
    EXPECT_EQ(GST_BUFFER_PTS(got.frames[f]), f * kFrameDuration);
    EXPECT_EQ(GST_BUFFER_DURATION(got.frames[f]), kFrameDuration);
    EXPECT_EQ(sender_pts_of(got.frames[f]), f * kFrameDuration);
    EXPECT_FALSE(GST_BUFFER_FLAG_IS_SET(got.frames[f], GST_BUFFER_FLAG_CORRUPTED));
  }
  EXPECT_EQ(got.count("frames"), 3u);
  EXPECT_EQ(got.count("packets"), sent.packets.size());
  EXPECT_EQ(got.count("packets-lost") + got.count("packets-malformed") +
                got.count("frames-incomplete") + got.count("packets-no-caps"),
            0u);
}

INSTANTIATE_TEST_SUITE_P(
    MtuAndSizes, RoundTrip,
    ::testing::Values(RoundTripCase{false, 1, 200}, RoundTripCase{false, 7, 200},
                      RoundTripCase{false, 720, 200}, RoundTripCase{false, 8192, 200},
                      RoundTripCase{false, 720, 576}, RoundTripCase{false, 720, 1400},
                      RoundTripCase{false, 8192, 1400}, RoundTripCase{false, 1, 9000},
                      RoundTripCase{false, 8192, 9000}, RoundTripCase{true, 1, 200},
                      RoundTripCase{true, 720, 200}, RoundTripCase{true, 8192, 200},
                      RoundTripCase{true, 720, 1400}, RoundTripCase{true, 8192, 9000},
                      RoundTripCase{true, 5, 68}, RoundTripCase{false, 5, 64}),
    [](const ::testing::TestParamInfo<RoundTripCase> &i) {
      return std::string(i.param.cloud ? "cloud" : "profile") + "_" +
             std::to_string(i.param.records) + "_mtu" + std::to_string(i.param.mtu);
    });

TEST(RtpPolar, UnorganizedCloudsOfAnySizeIncludingEmpty) {
  CapsPtr media(cloud_caps(0, false));
  test::HarnessPtr h = gst_harness_new_parse("rtppolarpay mtu=400 ! rtppolardepay");
  gst_harness_set_src_caps(h, gst_caps_ref(media.get()));
  const size_t sizes[] = {0, 1, 19, 500, 0, 3000};
  std::vector<std::vector<uint8_t>> sent;
  for (size_t i = 0; i < G_N_ELEMENTS(sizes); ++i) {
    sent.push_back(make_records(sizes[i], 20, uint32_t(i)));
    ASSERT_EQ(gst_harness_push(h, buffer_of(sent.back(), i * kFrameDuration)), GST_FLOW_OK);
  }
  auto got = pull_all(h);
  ASSERT_EQ(got.size(), sent.size());
  for (size_t i = 0; i < got.size(); ++i) EXPECT_EQ(bytes_of(got[i]), sent[i]) << i;
  CapsPtr out(gst_pad_get_current_caps(h->sinkpad));
  EXPECT_TRUE(gst_caps_is_equal(out.get(), media.get()));
  unref_all(got);
  h.reset();
}

TEST(RtpPolar, BufferFlagsAndTimestampsCrossTheNetwork) {
  CapsPtr media(profile_caps(100));
  test::HarnessPtr pay = gst_harness_new("rtppolarpay");
  gst_harness_set_src_caps(pay, gst_caps_ref(media.get()));
  auto records = make_records(100, 16, 5);
  GstBuffer *in = buffer_of(records, 7 * GST_SECOND + 123);
  GST_BUFFER_DURATION(in) = 16666667;
  GST_BUFFER_FLAG_SET(in, GST_BUFFER_FLAG_DELTA_UNIT | GST_BUFFER_FLAG_GAP);
  ASSERT_EQ(gst_harness_push(pay, in), GST_FLOW_OK);
  auto packets = pull_all(pay);
  CapsPtr rtp_caps(gst_pad_get_current_caps(pay->sinkpad));
  pay.reset();
  /* the network/jitterbuffer re-stamps packets in the receiver's time */
  for (GstBuffer *&p : packets) {
    p = gst_buffer_make_writable(p);
    GST_BUFFER_PTS(p) = 42 * GST_SECOND;
    GST_BUFFER_DTS(p) = GST_CLOCK_TIME_NONE;
  }
  CapsPtr ntp(gst_caps_from_string("timestamp/x-ntp"));
  /* rtpjitterbuffer add-reference-timestamp-meta=true puts it on every packet */
  for (GstBuffer *p : packets)
    gst_buffer_add_reference_timestamp_meta(p, ntp.get(), 3900000000ull * GST_SECOND,
                                            GST_CLOCK_TIME_NONE);

  for (const char *mode : {"rtp", "sender"}) {
    test::HarnessPtr h = gst_harness_new("rtppolardepay");
    gst_util_set_object_arg(G_OBJECT(h->element), "timestamps", mode);
    gst_harness_set_src_caps(h, gst_caps_ref(rtp_caps.get()));
    for (GstBuffer *p : packets) ASSERT_EQ(gst_harness_push(h, gst_buffer_ref(p)), GST_FLOW_OK);
    GstBuffer *out = gst_harness_pull(h);
    ASSERT_TRUE(out);
    const bool sender = !std::strcmp(mode, "sender");
    EXPECT_EQ(GST_BUFFER_PTS(out), sender ? 7 * GST_SECOND + 123 : 42 * GST_SECOND) << mode;
    EXPECT_EQ(GST_BUFFER_DTS(out), GST_BUFFER_PTS(out)) << mode;
    EXPECT_EQ(GST_BUFFER_DURATION(out), GstClockTime(16666667));
    EXPECT_TRUE(GST_BUFFER_FLAG_IS_SET(out, GST_BUFFER_FLAG_DELTA_UNIT));
    EXPECT_TRUE(GST_BUFFER_FLAG_IS_SET(out, GST_BUFFER_FLAG_GAP));
    EXPECT_EQ(sender_pts_of(out), 7 * GST_SECOND + 123);
    GstReferenceTimestampMeta *m = gst_buffer_get_reference_timestamp_meta(out, ntp.get());
    ASSERT_TRUE(m) << "the x-ntp meta of the jitterbuffer is kept";
    EXPECT_EQ(m->timestamp, 3900000000ull * GST_SECOND);
    EXPECT_EQ(bytes_of(out), records);
    gst_buffer_unref(out);
    h.reset();
  }
  unref_all(packets);
}

/* ---------------------------------------------------------------- loss */

struct Impairment {
  std::vector<GstBuffer *> delivered; /* borrowed from the Payloaded packets */
  std::set<uint16_t> dropped;
  std::map<uint32_t, std::vector<std::pair<uint32_t, uint32_t>>> lost_ranges; /* frame -> [a,b) */
  size_t duplicates = 0, swaps = 0;
};

/* Seeded, deterministic: drop 5 %, duplicate 3 %, swap adjacent packets 5 %; never the caps
 * packets at the start nor the very last packet (trailing loss cannot be seen by seqnum). */
Impairment impair(const std::vector<GstBuffer *> &packets, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Impairment imp;
  for (size_t i = 0; i < packets.size(); ++i) {
    const Wire w = read_wire(packets[i]);
    if (w.kind == 0 && i + 1 < packets.size() && u(rng) < 0.05) {
      imp.dropped.insert(w.seq);
      imp.lost_ranges[w.frame].push_back({w.first, w.first + uint32_t(w.units)});
      continue;
    }
    imp.delivered.push_back(packets[i]);
    if (u(rng) < 0.03) {
      imp.delivered.push_back(packets[i]);
      imp.duplicates++;
    }
  }
  for (size_t i = 1; i + 1 < imp.delivered.size(); ++i) {
    if (read_wire(imp.delivered[i]).seq == read_wire(imp.delivered[i + 1]).seq) continue;
    if (read_wire(imp.delivered[i]).kind == 1) continue;
    if (u(rng) < 0.05) {
      std::swap(imp.delivered[i], imp.delivered[i + 1]);
      imp.swaps++;
      i += 2; /* keep swaps disjoint (and away from a duplicate of the swapped packet) */
    }
  }
  return imp;
}

TEST(RtpPolarLoss, FillNeverEmitsAWrongSampleAndCountsMatch) {
  CapsPtr media(profile_caps(720));
  Payloaded sent;
  payload_frames(&sent, gst_caps_ref(media.get()), 720, 16, 60, 1400);
  ASSERT_FALSE(HasFatalFailure());
  Impairment imp = impair(sent.packets, 2024);
  ASSERT_GT(imp.dropped.size(), 10u);
  ASSERT_GT(imp.duplicates, 5u);
  ASSERT_GT(imp.swaps, 5u);
  Depayloaded got;
  depayload(&got, imp.delivered, sent.rtp_caps, "fill");
  ASSERT_EQ(got.frames.size(), 60u);
  size_t lost_records = 0;
  for (size_t f = 0; f < 60; ++f) {
    GstBuffer *b = got.frames[f];
    ASSERT_EQ(sender_pts_of(b), f * kFrameDuration);
    const auto bytes = bytes_of(b);
    ASSERT_EQ(bytes.size(), 720u * 16);
    std::vector<bool> lost(720, false);
    const auto ranges = imp.lost_ranges.find(uint32_t(f));
    if (ranges != imp.lost_ranges.end())
      for (auto [a, e] : ranges->second)
        for (uint32_t i = a; i < e; ++i) lost[i] = true;
    for (size_t i = 0; i < 720; ++i) {
      if (lost[i]) {
        EXPECT_TRUE(is_lost(bytes.data() + i * 16, 16)) << f << ":" << i;
        lost_records++;
      } else {
        EXPECT_EQ(std::memcmp(bytes.data() + i * 16, sent.frames[f].data() + i * 16, 16), 0)
            << "wrong sample " << f << ":" << i;
      }
    }
    EXPECT_EQ(GST_BUFFER_FLAG_IS_SET(b, GST_BUFFER_FLAG_CORRUPTED),
              imp.lost_ranges.count(uint32_t(f)) > 0);
  }
  EXPECT_GT(lost_records, 0u);
  EXPECT_EQ(got.count("packets-lost"), imp.dropped.size());
  EXPECT_EQ(got.count("packets-duplicated"), imp.duplicates);
  EXPECT_EQ(got.count("packets-reordered"), imp.swaps);
  EXPECT_EQ(got.count("frames-incomplete"), imp.lost_ranges.size());
  EXPECT_EQ(got.count("frames"), 60u);
  EXPECT_EQ(got.count("packets-late") + got.count("packets-malformed"), 0u);
}

TEST(RtpPolarLoss, DropEmitsExactlyTheCompleteFrames) {
  CapsPtr media(cloud_caps(720));
  Payloaded sent;
  payload_frames(&sent, gst_caps_ref(media.get()), 720, 20, 60, 1000);
  ASSERT_FALSE(HasFatalFailure());
  Impairment imp = impair(sent.packets, 77);
  Depayloaded got;
  depayload(&got, imp.delivered, sent.rtp_caps, "drop");
  std::vector<size_t> expected;
  for (size_t f = 0; f < 60; ++f)
    if (!imp.lost_ranges.count(uint32_t(f))) expected.push_back(f);
  ASSERT_EQ(got.frames.size(), expected.size());
  ASSERT_LT(expected.size(), 60u);
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(sender_pts_of(got.frames[i]), expected[i] * kFrameDuration);
    EXPECT_EQ(bytes_of(got.frames[i]), sent.frames[expected[i]]);
    const bool after_gap = i > 0 ? expected[i] != expected[i - 1] + 1 : expected[0] != 0;
    /* DISCONT after every dropped frame (it may also follow a mere reordering: the base
     * class flags any sequence irregularity) */
    if (after_gap) {
      EXPECT_TRUE(GST_BUFFER_FLAG_IS_SET(got.frames[i], GST_BUFFER_FLAG_DISCONT)) << i;
    }
  }
  EXPECT_EQ(got.count("packets-lost"), imp.dropped.size());
  EXPECT_EQ(got.count("frames-incomplete"), imp.lost_ranges.size());
  EXPECT_EQ(got.count("frames"), expected.size());
}

/* The pipeline form: seeded identity drop-probability between the two elements. */
TEST(RtpPolarLoss, SeededIdentityDropProbabilityInAPipeline) {
  srand(11);
  g_random_set_seed(11);
  std::set<uint16_t> sent_seq, received_seq;
  std::vector<std::vector<uint8_t>> frames;
  std::vector<GstBuffer *> out;
  auto result = test::run_pipeline(
      "appsrc name=src format=time ! rtppolarpay mtu=600 seqnum-offset=1000 name=pay ! "
      "identity drop-probability=0.08 ! rtppolardepay name=depay partial=fill stats-interval=0 ! "
      "appsink name=sink sync=false",
      60, [&](GstElement *pipeline) {
        GstElement *src = gst_bin_get_by_name(GST_BIN(pipeline), "src");
        CapsPtr caps(cloud_caps(500));
        g_object_set(src, "caps", caps.get(), nullptr);
        for (int f = 0; f < 40; ++f) {
          frames.push_back(make_records(500, 20, 300 + f));
          gst_app_src_push_buffer(GST_APP_SRC(src), buffer_of(frames.back(), f * kFrameDuration));
        }
        gst_app_src_end_of_stream(GST_APP_SRC(src));
        gst_object_unref(src);
        /* the payloader pushes buffer lists, identity single buffers */
        auto probe = [](GstPad *, GstPadProbeInfo *info, gpointer data) {
          auto *set = static_cast<std::set<uint16_t> *>(data);
          auto add = [](GstBuffer **b, guint, gpointer d) -> gboolean {
            GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
            if (gst_rtp_buffer_map(*b, GST_MAP_READ, &rtp)) {
              static_cast<std::set<uint16_t> *>(d)->insert(gst_rtp_buffer_get_seq(&rtp));
              gst_rtp_buffer_unmap(&rtp);
            }
            return TRUE;
          };
          if (GST_PAD_PROBE_INFO_TYPE(info) & GST_PAD_PROBE_TYPE_BUFFER_LIST) {
            gst_buffer_list_foreach(GST_PAD_PROBE_INFO_BUFFER_LIST(info), add, set);
          } else {
            GstBuffer *b = GST_PAD_PROBE_INFO_BUFFER(info);
            add(&b, 0, set);
          }
          return GST_PAD_PROBE_OK;
        };
        for (auto [name, set] : {std::pair{"pay", &sent_seq}, std::pair{"depay", &received_seq}}) {
          GstElement *e = gst_bin_get_by_name(GST_BIN(pipeline), name);
          GstPad *pad = gst_element_get_static_pad(e, !std::strcmp(name, "pay") ? "src" : "sink");
          gst_pad_add_probe(pad, GstPadProbeType(GST_PAD_PROBE_TYPE_BUFFER | GST_PAD_PROBE_TYPE_BUFFER_LIST), probe, set, nullptr);
          gst_object_unref(pad);
          gst_object_unref(e);
        }
        GstElement *sink = gst_bin_get_by_name(GST_BIN(pipeline), "sink");
        g_object_set(sink, "emit-signals", TRUE, nullptr);
        g_signal_connect(sink, "new-sample", G_CALLBACK(+[](GstElement *s, gpointer data) {
                           GstSample *sample = gst_app_sink_pull_sample(GST_APP_SINK(s));
                           static_cast<std::vector<GstBuffer *> *>(data)->push_back(
                               gst_buffer_ref(gst_sample_get_buffer(sample)));
                           gst_sample_unref(sample);
                           return GST_FLOW_OK;
                         }),
                         &out);
        gst_object_unref(sink);
      });
  ASSERT_TRUE(result.eos) << result.error_text;
  ASSERT_GT(sent_seq.size(), 500u);
  ASSERT_LT(received_seq.size(), sent_seq.size());
  /* trailing drops are invisible to sequence numbers: count only up to the last received */
  const uint16_t last = *received_seq.rbegin();
  size_t visible = 0;
  for (uint16_t s : sent_seq) visible += s <= last && !received_seq.count(s);
  auto stats = result.structures("rtppolardepay-stats");
  ASSERT_FALSE(stats.empty());
  guint64 lost = 0, frames_pushed = 0;
  gboolean eos = FALSE;
  gst_structure_get_uint64(stats.back(), "packets-lost", &lost);
  gst_structure_get_uint64(stats.back(), "frames", &frames_pushed);
  gst_structure_get_boolean(stats.back(), "eos", &eos);
  EXPECT_TRUE(eos);
  EXPECT_EQ(lost, visible);
  EXPECT_EQ(frames_pushed, out.size());
  for (GstBuffer *b : out) {
    const GstClockTime pts = sender_pts_of(b);
    ASSERT_TRUE(GST_CLOCK_TIME_IS_VALID(pts));
    const size_t f = size_t(pts / kFrameDuration);
    ASSERT_LT(f, frames.size());
    const auto bytes = bytes_of(b);
    ASSERT_EQ(bytes.size(), frames[f].size());
    for (size_t i = 0; i < 500; ++i) {
      if (!is_lost(bytes.data() + i * 20, 20)) {
        EXPECT_EQ(std::memcmp(bytes.data() + i * 20, frames[f].data() + i * 20, 20), 0) << f;
      }
    }
  }
  unref_all(out);
}

/* ---------------------------------------------------------------- hostile input */

namespace {
GstBuffer *rtp_packet(uint16_t seq, bool marker, const std::vector<uint8_t> &payload) {
  GstBuffer *b = gst_rtp_buffer_new_allocate(guint(payload.size()), 0, 0);
  GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
  gst_rtp_buffer_map(b, GST_MAP_WRITE, &rtp);
  gst_rtp_buffer_set_payload_type(&rtp, 96);
  gst_rtp_buffer_set_seq(&rtp, seq);
  gst_rtp_buffer_set_ssrc(&rtp, 77);
  gst_rtp_buffer_set_timestamp(&rtp, 9000);
  gst_rtp_buffer_set_marker(&rtp, marker);
  if (!payload.empty()) std::memcpy(gst_rtp_buffer_get_payload(&rtp), payload.data(), payload.size());
  gst_rtp_buffer_unmap(&rtp);
  GST_BUFFER_PTS(b) = 0;
  return b;
}
/* A header written byte by byte from the documented layout. */
std::vector<uint8_t> header(unsigned media, unsigned kind, unsigned caps_id, unsigned unit,
                            uint32_t frame, uint32_t total, uint32_t first, size_t units) {
  std::vector<uint8_t> v(kOurHeader + units * unit, 0x5a);
  v[0] = uint8_t((1 << 5) | (media << 3) | (kind << 2));
  v[1] = uint8_t(caps_id);
  v[2] = uint8_t(unit >> 8);
  v[3] = uint8_t(unit);
  for (int i = 0; i < 4; ++i) {
    v[4 + i] = uint8_t(frame >> (24 - 8 * i));
    v[8 + i] = uint8_t(total >> (24 - 8 * i));
    v[12 + i] = uint8_t(first >> (24 - 8 * i));
  }
  for (int i = 16; i < 36; ++i) v[i] = 0;
  return v;
}
}  // namespace

TEST(RtpPolarHostile, MalformedPacketsAreCountedAndSkipped) {
  CapsPtr media(profile_caps(100));
  Payloaded sent;
  payload_frames(&sent, gst_caps_ref(media.get()), 100, 16, 1, 1400);
  ASSERT_FALSE(HasFatalFailure());
  test::HarnessPtr h = gst_harness_new("rtppolardepay");
  g_object_set(h->element, "max-samples", 1000u, nullptr);
  gst_harness_set_src_caps(h, gst_caps_ref(sent.rtp_caps)); /* caps id 1 from the "SDP" */
  GstBus *bus = gst_bus_new();
  gst_element_set_bus(h->element, bus);
  uint16_t seq = 100;
  struct Bad {
    const char *what;
    std::vector<uint8_t> payload;
    bool marker;
  };
  auto truncated = header(1, 0, 1, 16, 0, 100, 0, 0);
  truncated.resize(20);
  std::vector<Bad> bad = {
      {"truncated header", truncated, true},
      {"zero-length payload", {}, true},
      {"fragment beyond the frame", header(1, 0, 1, 16, 0, 100, 90, 20), true},
      {"sample count over max-samples", header(1, 0, 1, 16, 0, 5000, 0, 10), false},
      {"huge total", header(1, 0, 1, 16, 0, 0xFFFFFFFFu, 0, 10), false},
      {"total disagrees with the caps", header(1, 0, 1, 16, 0, 101, 0, 10), false},
      {"record size mismatch", header(1, 0, 1, 20, 0, 100, 0, 10), false},
      {"cloud records under profile caps", header(2, 0, 1, 20, 0, 100, 0, 10), false},
      {"partial record", [] { auto v = header(1, 0, 1, 16, 0, 100, 0, 10); v.resize(v.size() - 5); return v; }(), false},
      {"version 2", [] { auto v = header(1, 0, 1, 16, 0, 100, 0, 10); v[0] = uint8_t(v[0] | 0x40); return v; }(), false},
      {"caps fragment over 16 KiB", header(1, 1, 1, 1, 0, 20000, 0, 10), false},
      {"marker on a middle packet", header(1, 0, 1, 16, 0, 100, 0, 10), true},
  };
  for (const Bad &b : bad) {
    ASSERT_EQ(gst_harness_push(h, rtp_packet(seq++, b.marker, b.payload)), GST_FLOW_OK) << b.what;
  }
  EXPECT_EQ(counter(h->element, "packets-malformed"), bad.size());
  /* mismatched caps id: unknown, skipped, counted apart */
  ASSERT_EQ(gst_harness_push(h, rtp_packet(seq++, true, header(1, 0, 9, 16, 0, 100, 0, 100))),
            GST_FLOW_OK);
  EXPECT_EQ(counter(h->element, "packets-no-caps"), 1u);
  EXPECT_EQ(gst_harness_buffers_received(h), 0u);
  /* a genuine frame afterwards decodes */
  for (GstBuffer *p : sent.packets) {
    GstBuffer *copy = gst_buffer_copy_deep(p);
    GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
    gst_rtp_buffer_map(copy, GST_MAP_WRITE, &rtp);
    gst_rtp_buffer_set_seq(&rtp, seq++);
    gst_rtp_buffer_set_ssrc(&rtp, 77);
    gst_rtp_buffer_unmap(&rtp);
    ASSERT_EQ(gst_harness_push(h, copy), GST_FLOW_OK);
  }
  GstBuffer *out = gst_harness_try_pull(h);
  ASSERT_TRUE(out);
  EXPECT_EQ(bytes_of(out), sent.frames[0]);
  gst_buffer_unref(out);
  ASSERT_TRUE(gst_harness_push_event(h, gst_event_new_eos()));
  GstMessage *msg = gst_bus_pop_filtered(bus, GST_MESSAGE_ELEMENT);
  bool saw_final = false;
  while (msg) {
    const GstStructure *s = gst_message_get_structure(msg);
    gboolean eos = FALSE;
    if (gst_structure_has_name(s, "rtppolardepay-stats") &&
        gst_structure_get_boolean(s, "eos", &eos) && eos) {
      guint64 malformed = 0, frames = 0;
      gst_structure_get_uint64(s, "packets-malformed", &malformed);
      gst_structure_get_uint64(s, "frames", &frames);
      EXPECT_EQ(malformed, bad.size());
      EXPECT_EQ(frames, 1u);
      saw_final = true;
    }
    gst_message_unref(msg);
    msg = gst_bus_pop_filtered(bus, GST_MESSAGE_ELEMENT);
  }
  EXPECT_TRUE(saw_final);
  gst_element_set_bus(h->element, nullptr);
  gst_object_unref(bus);
  h.reset();
}

TEST(RtpPolarHostile, UnusableSdpCapsFailNegotiationWithAClearMessage) {
  test::HarnessPtr h = gst_harness_new("rtppolardepay");
  GstBus *bus = gst_bus_new();
  gst_element_set_bus(h->element, bus);
  GstCaps *caps = plain_rtp_caps();
  gst_caps_set_simple(caps, "caps", G_TYPE_STRING, "dmlkZW8veC1yYXc=", "capsid", G_TYPE_STRING,
                      "1", nullptr); /* base64("video/x-raw") */
  gst_harness_set_src_caps(h, caps);
  GstMessage *msg = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR);
  ASSERT_TRUE(msg);
  GError *err = nullptr;
  gst_message_parse_error(msg, &err, nullptr);
  EXPECT_NE(std::string(err->message).find("'caps' field"), std::string::npos) << err->message;
  g_error_free(err);
  gst_message_unref(msg);
  gst_element_set_bus(h->element, nullptr);
  gst_object_unref(bus);
  h.reset();
}

/* Issue 18 item 1: a typed, quoted value reached GStreamer's nested-caps parser, which leaked
 * ~224 B per 170-byte packet. The caps grammar refuses the type; under LeakSanitizer
 * (./setup.sh sanitize) any leak of these 2000 packets fails the test at exit. */
const char kNestedCapsAttack[] =
    "application/x-point-cloud, version=(int)1, organized=(boolean)false, frame=(string)camera, "
    "x=(GstCaps)\"foo/bar\\, a\\=\\{(tring)camera\\}\"";

TEST(RtpPolarHostile, TypedNestedCapsInBandAreRefusedWithoutLeaking) {
  test::HarnessPtr h = gst_harness_new("rtppolardepay");
  gst_harness_set_src_caps(h, plain_rtp_caps());
  const std::string text = kNestedCapsAttack;
  uint16_t seq = 1;
  constexpr int kPackets = 2000;
  for (int i = 0; i < kPackets; ++i) {
    auto p = header(2, 1, 4, 1, 0, uint32_t(text.size()), 0, text.size());
    std::memcpy(p.data() + kOurHeader, text.data(), text.size());
    ASSERT_EQ(gst_harness_push(h, rtp_packet(seq++, true, p)), GST_FLOW_OK);
  }
  EXPECT_EQ(counter(h->element, "packets-malformed"), guint64(kPackets));
  EXPECT_EQ(gst_harness_buffers_received(h), 0u);
  h.reset();
}

TEST(RtpPolarHostile, TypedNestedCapsInTheSdpFailNegotiationNamingTheType) {
  test::HarnessPtr h = gst_harness_new("rtppolardepay");
  GstBus *bus = gst_bus_new();
  gst_element_set_bus(h->element, bus);
  GstCaps *caps = plain_rtp_caps();
  GCharPtr b64(g_base64_encode(reinterpret_cast<const guchar *>(kNestedCapsAttack),
                               sizeof kNestedCapsAttack - 1));
  gst_caps_set_simple(caps, "caps", G_TYPE_STRING, b64.get(), "capsid", G_TYPE_STRING, "1",
                      nullptr);
  gst_harness_set_src_caps(h, caps);
  GstMessage *msg = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR);
  ASSERT_TRUE(msg);
  GError *err = nullptr;
  gst_message_parse_error(msg, &err, nullptr);
  EXPECT_NE(std::string(err->message).find("type (GstCaps) is not one of int"), std::string::npos)
      << err->message;
  g_error_free(err);
  gst_message_unref(msg);
  gst_element_set_bus(h->element, nullptr);
  gst_object_unref(bus);
  h.reset();
}

/* ---------------------------------------------------------------- caps signalling */

TEST(RtpPolarCaps, LateJoinerDecodesAfterThePeriodicCaps) {
  CapsPtr media(profile_caps(300));
  test::HarnessPtr pay = gst_harness_new("rtppolarpay");
  g_object_set(pay->element, "config-interval", 1, nullptr);
  gst_harness_set_src_caps(pay, gst_caps_ref(media.get()));
  std::vector<std::vector<uint8_t>> frames;
  for (int f = 0; f < 35; ++f) { /* 100 ms apart: caps at 0 s, 1 s, 2 s, 3 s */
    frames.push_back(make_records(300, 16, 50 + f));
    ASSERT_EQ(gst_harness_push(pay, buffer_of(frames.back(), f * GST_SECOND / 10)), GST_FLOW_OK);
  }
  auto packets = pull_all(pay);
  pay.reset();
  size_t caps_sends = 0;
  for (size_t i = 0; i < packets.size(); ++i)
    if (read_wire(packets[i]).kind == 1 && read_wire(packets[i]).first == 0) caps_sends++;
  EXPECT_EQ(caps_sends, 4u);
  /* the receiver starts after the first caps and frame 0-2 */
  std::vector<GstBuffer *> late;
  size_t skipped_records = 0;
  for (GstBuffer *p : packets) {
    const Wire w = read_wire(p);
    if (w.frame < 3) continue;
    late.push_back(p);
    if (w.kind == 0 && w.frame < 10) skipped_records++;
  }
  Depayloaded got;
  CapsPtr rtp(plain_rtp_caps());
  depayload(&got, late, rtp.get());
  ASSERT_EQ(got.frames.size(), 25u); /* frames 10..34 */
  EXPECT_TRUE(gst_caps_is_equal(got.caps, media.get()));
  for (size_t i = 0; i < 25; ++i) EXPECT_EQ(bytes_of(got.frames[i]), frames[10 + i]);
  EXPECT_EQ(got.count("packets-no-caps"), skipped_records);
  unref_all(packets);
}

TEST(RtpPolarCaps, SdpCapsAloneAreEnough) {
  CapsPtr media(cloud_caps(64));
  Payloaded sent;
  payload_frames(&sent, gst_caps_ref(media.get()), 64, 20, 4, 1400, 0);
  ASSERT_FALSE(HasFatalFailure());
  std::vector<GstBuffer *> no_in_band;
  for (GstBuffer *p : sent.packets)
    if (read_wire(p).kind == 0) no_in_band.push_back(p);
  ASSERT_LT(no_in_band.size(), sent.packets.size());
  const GstStructure *s = gst_caps_get_structure(sent.rtp_caps, 0);
  EXPECT_STREQ(gst_structure_get_string(s, "encoding-name"), "X-LASER3D");
  EXPECT_STREQ(gst_structure_get_string(s, "capsid"), "1");
  ASSERT_TRUE(gst_structure_get_string(s, "caps"));
  Depayloaded got;
  depayload(&got, no_in_band, sent.rtp_caps);
  ASSERT_EQ(got.frames.size(), 4u);
  EXPECT_TRUE(gst_caps_is_equal(got.caps, media.get()));
  for (size_t i = 0; i < 4; ++i) EXPECT_EQ(bytes_of(got.frames[i]), sent.frames[i]);
}

TEST(RtpPolarCaps, CapsChangesMidStreamReachTheReceiver) {
  CapsPtr a(profile_caps(720)), b(profile_caps(360, false));
  test::HarnessPtr h = gst_harness_new_parse("rtppolarpay ! rtppolardepay");
  gst_harness_set_src_caps(h, gst_caps_ref(a.get()));
  auto ra = make_records(720, 16, 1), rb = make_records(360, 16, 2);
  ASSERT_EQ(gst_harness_push(h, buffer_of(ra, 0)), GST_FLOW_OK);
  GstBuffer *out = gst_harness_pull(h);
  CapsPtr got_a(gst_pad_get_current_caps(h->sinkpad));
  EXPECT_TRUE(gst_caps_is_equal(got_a.get(), a.get()));
  EXPECT_EQ(bytes_of(out), ra);
  gst_buffer_unref(out);
  gst_harness_set_src_caps(h, gst_caps_ref(b.get()));
  ASSERT_EQ(gst_harness_push(h, buffer_of(rb, kFrameDuration)), GST_FLOW_OK);
  out = gst_harness_pull(h);
  CapsPtr got_b(gst_pad_get_current_caps(h->sinkpad));
  EXPECT_TRUE(gst_caps_is_equal(got_b.get(), b.get()));
  EXPECT_EQ(bytes_of(out), rb);
  gst_buffer_unref(out);
  h.reset();
}

/* ---------------------------------------------------------------- errors */

namespace {
std::string first_error(GstHarness *h, GstBus *bus) {
  (void)h;
  GstMessage *msg = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR);
  if (!msg) return "";
  GError *err = nullptr;
  gst_message_parse_error(msg, &err, nullptr);
  std::string text = err->message;
  g_error_free(err);
  gst_message_unref(msg);
  return text;
}
}  // namespace

TEST(RtpPolarErrors, BufferSizeDisagreeingWithTheCapsIsAnError) {
  test::HarnessPtr h = gst_harness_new("rtppolarpay");
  GstBus *bus = gst_bus_new();
  gst_element_set_bus(h->element, bus);
  gst_harness_set_src_caps(h, profile_caps(10));
  EXPECT_EQ(gst_harness_push(h, buffer_of(make_records(9, 16, 1), 0)), GST_FLOW_ERROR);
  EXPECT_NE(first_error(h, bus).find("does not match the caps"), std::string::npos);
  std::vector<uint8_t> odd(161, 0);
  EXPECT_EQ(gst_harness_push(h, buffer_of(odd, 0)), GST_FLOW_ERROR);
  gst_element_set_bus(h->element, nullptr);
  gst_object_unref(bus);
  h.reset();
}

/* Issue 18 item 6: the payloader refuses caps the receivers would refuse (over 16 KiB, or
 * outside the caps grammar) at negotiation, naming why, instead of sending an undecodable stream. */
TEST(RtpPolarErrors, CapsNoReceiverAcceptsAreRefusedByThePayloader) {
  struct Case {
    std::string extra;
    const char *reason;
  };
  for (const Case &c : {Case{"note=(string)" + std::string(17000, 'a'), "receivers accept at most 16384"},
                        Case{"mask=(bitmask)0x3", "type (bitmask) is not one of"}}) {
    test::HarnessPtr h = gst_harness_new("rtppolarpay");
    GstBus *bus = gst_bus_new();
    gst_element_set_bus(h->element, bus);
    GstCaps *caps = profile_caps(10);
    GCharPtr text(gst_caps_to_string(caps));
    gst_caps_unref(caps);
    gst_harness_set_src_caps(h, gst_caps_from_string((std::string(text.get()) + ", " + c.extra).c_str()));
    EXPECT_EQ(gst_harness_push(h, buffer_of(make_records(10, 16, 1), 0)), GST_FLOW_NOT_NEGOTIATED);
    const std::string error = first_error(h, bus);
    EXPECT_NE(error.find(c.reason), std::string::npos) << error;
    EXPECT_NE(error.find("rtppolarpay: caps rtppolardepay cannot receive"), std::string::npos) << error;
    gst_element_set_bus(h->element, nullptr);
    gst_object_unref(bus);
    h.reset();
  }
}

TEST(RtpPolarErrors, MtuTooSmallForOneRecordIsAnError) {
  test::HarnessPtr h = gst_harness_new("rtppolarpay");
  GstBus *bus = gst_bus_new();
  gst_element_set_bus(h->element, bus);
  g_object_set(h->element, "mtu", 67u, nullptr);
  gst_harness_set_src_caps(h, cloud_caps(10));
  EXPECT_EQ(gst_harness_push(h, buffer_of(make_records(10, 20, 1), 0)), GST_FLOW_ERROR);
  const std::string text = first_error(h, bus);
  EXPECT_NE(text.find("mtu=67 is too small"), std::string::npos) << text;
  EXPECT_NE(text.find("mtu >= 68"), std::string::npos) << text;
  gst_element_set_bus(h->element, nullptr);
  gst_object_unref(bus);
  h.reset();
}

/* Issue 15: the mtu range starts at the least that carries a packet (48 header bytes + one
 * 16-byte profile sample; the round trip profile_5_mtu64 above works at it), not at
 * GstRTPBasePayload's 28; other payloaders keep theirs. */
TEST(RtpPolarErrors, MtuRangeStartsAtTheLeastThatWorks) {
  GstElement *pay = gst_element_factory_make("rtppolarpay", nullptr);
  ASSERT_TRUE(pay);
  GParamSpec *spec = g_object_class_find_property(G_OBJECT_GET_CLASS(pay), "mtu");
  ASSERT_TRUE(G_IS_PARAM_SPEC_UINT(spec));
  EXPECT_EQ(G_PARAM_SPEC_UINT(spec)->minimum, 64u);
  EXPECT_EQ(G_PARAM_SPEC_UINT(spec)->default_value, 1400u);
  g_object_set(pay, "mtu", 64u, nullptr);
  guint mtu = 0;
  g_object_get(pay, "mtu", &mtu, nullptr);
  EXPECT_EQ(mtu, 64u);
  EXPECT_EQ(GST_RTP_BASE_PAYLOAD_MTU(pay), 64u) << "the base class's field, which it reads";
  gst_object_unref(pay);
  GstElement *other = gst_element_factory_make("rtpgstpay", nullptr);
  if (other) {
    GParamSpec *base = g_object_class_find_property(G_OBJECT_GET_CLASS(other), "mtu");
    EXPECT_EQ(G_PARAM_SPEC_UINT(base)->minimum, 28u) << "GstRTPBasePayload's own range untouched";
    gst_object_unref(other);
  }
}

TEST(RtpPolarErrors, NonLaserCapsAreRefusedAtLinkTime) {
  GstElement *pay = gst_element_factory_make("rtppolarpay", nullptr);
  ASSERT_TRUE(pay);
  GstPad *sink = gst_element_get_static_pad(pay, "sink");
  CapsPtr video(gst_caps_from_string("video/x-raw, format=GRAY8, width=8, height=8"));
  EXPECT_FALSE(gst_pad_query_accept_caps(sink, video.get()));
  CapsPtr profile(profile_caps(720));
  EXPECT_TRUE(gst_pad_query_accept_caps(sink, profile.get()));
  gst_object_unref(sink);
  gst_object_unref(pay);
}
