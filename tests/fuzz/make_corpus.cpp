// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* Writes the seed corpus of the fuzz targets (tests/fuzz/corpus/<target>/): real packet streams
 * made by rtppolarpay, in each target's input format. Run once after a format change:
 *   build-fuzz/tests/fuzz/fuzz-make-corpus tests/fuzz/corpus */
#include "fuzz_common.h"

#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>

#include <gst/check/gstharness.h>
#include <gst/rtp/gstrtpbuffer.h>

#include <cstdio>
#include <cstring>
#include <utility>
#include <string>
#include <vector>

using namespace laser3d;

namespace {

void write(const std::string &path, const std::vector<uint8_t> &bytes) {
  FILE *f = std::fopen(path.c_str(), "wb");
  if (!f || std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size()) fuzz::fail(path.c_str());
  std::fclose(f);
}

std::vector<uint8_t> records(size_t n, size_t size, unsigned seed) {
  std::vector<uint8_t> v(n * size);
  for (size_t i = 0; i < v.size(); ++i) v[i] = uint8_t((i * 131 + seed * 17) ^ (i >> 7));
  return v;
}

/* Payloads `frames` frames and returns the payloads (without RTP headers). */
std::vector<std::vector<uint8_t>> payloads(GstCaps *caps, size_t n, size_t size, int frames,
                                           guint mtu) {
  GstHarness *h = gst_harness_new("rtppolarpay");
  g_object_set(h->element, "mtu", mtu, nullptr);
  gst_harness_set_src_caps(h, caps);
  for (int f = 0; f < frames; ++f) {
    auto r = records(n, size, unsigned(f));
    GstBuffer *b = gst_buffer_new_allocate(nullptr, r.size(), nullptr);
    gst_buffer_fill(b, 0, r.data(), r.size());
    GST_BUFFER_PTS(b) = GstClockTime(f) * 33333333;
    gst_harness_push(h, b);
  }
  std::vector<std::vector<uint8_t>> out;
  while (GstBuffer *p = gst_harness_try_pull(h)) {
    GstRTPBuffer rtp = GST_RTP_BUFFER_INIT;
    gst_rtp_buffer_map(p, GST_MAP_READ, &rtp);
    auto *d = static_cast<const uint8_t *>(gst_rtp_buffer_get_payload(&rtp));
    std::vector<uint8_t> v(d, d + gst_rtp_buffer_get_payload_len(&rtp));
    v.insert(v.begin(), gst_rtp_buffer_get_marker(&rtp) ? 1 : 0); /* control byte */
    gst_rtp_buffer_unmap(&rtp);
    gst_buffer_unref(p);
    out.push_back(std::move(v));
  }
  gst_harness_teardown(h);
  return out;
}

/* The depay target's format: option byte, then [control][len:2][payload]. */
std::vector<uint8_t> stream(uint8_t options, const std::vector<std::vector<uint8_t>> &packets) {
  std::vector<uint8_t> s{options};
  for (const auto &p : packets) {
    const size_t len = p.size() - 1;
    s.push_back(p[0]);
    s.push_back(uint8_t(len >> 8));
    s.push_back(uint8_t(len));
    s.insert(s.end(), p.begin() + 1, p.end());
  }
  return s;
}

}  // namespace

int main(int argc, char **argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <corpus dir>\n", argv[0]);
    return 2;
  }
  fuzz::init_gstreamer();
  const std::string dir = argv[1];
  ProfileInfo profile;
  profile.samples = 720;
  profile.geometry = ProfileGeometry::Columns;
  profile.image_width = 720;
  profile.image_height = 256;
  CloudInfo cloud;
  cloud.points = 100;

  /* fuzz-rtppolardepay and fuzz-depacketizer read the same input format */
  auto write_depay = [&](const std::string &name, const std::vector<uint8_t> &bytes) {
    write(dir + "/rtppolardepay/" + name, bytes);
    write(dir + "/depacketizer/" + name, bytes);
  };
  auto p = payloads(profile.to_caps(), 720, 16, 3, 1400);
  write_depay("profile-inband-3-frames", stream(0x01, p));
  /* SDP caps option, first caps packet and one record packet missing, one duplicated */
  auto q = p;
  q.erase(q.begin() + 3);
  q.erase(q.begin());
  q.insert(q.begin() + 5, q[4]);
  q[5][0] |= 2; /* sequence step 0: a duplicate */
  write_depay("profile-sdp-loss-dup", stream(0x03, q));
  auto c = payloads(cloud.to_caps(), 100, 20, 2, 200);
  std::swap(c[3], c[4]);
  c[3][0] |= 6; /* step +3 then -1: reordered */
  c[4][0] |= 4;
  write_depay("cloud-mtu200-reordered", stream(0x00, c));
  CloudInfo loose;
  loose.organized = false;
  write_depay("cloud-unorganized-small-max", stream(0x04, payloads(loose.to_caps(), 7, 20, 2, 68)));
  /* roundtrip seeds: [mtu:2][flags][records] */
  auto r = records(720, 16, 3);
  std::vector<uint8_t> rt{0x05, 0x14, 0x00};
  rt.insert(rt.end(), r.begin(), r.end());
  write(dir + "/rtppolar_roundtrip/profile-720-mtu1400", rt);
  auto rc = records(33, 20, 4);
  std::vector<uint8_t> rc_seed{0x00, 0x84, 0x01};
  rc_seed.insert(rc_seed.end(), rc.begin(), rc.end());
  write(dir + "/rtppolar_roundtrip/cloud-33-mtu200", rc_seed);
  std::vector<uint8_t> empty{0x00, 0x00, 0x03};
  write(dir + "/rtppolar_roundtrip/cloud-unorganized-empty", empty);
  /* caps grammar seeds: option 1 (raw text) with the strings the payloader sends */
  profile.geometry = ProfileGeometry::Polar;
  profile.polar = PolarGrid{320.25, 241.125, 12.5, 0.5, -90, 0.5};
  profile.intrinsics = Intrinsics{612.5, 611.0, 319.5, 239.5};
  profile.fps_n = 30;
  cloud.fps_n = 30;
  const std::pair<const char *, GstCaps *> texts[] = {{"profile-polar", profile.to_caps()},
                                                      {"cloud-organized", cloud.to_caps()},
                                                      {"cloud-unorganized", loose.to_caps()}};
  for (const auto &[name, caps] : texts) {
    GCharPtr text(gst_caps_to_string(caps));
    gst_caps_unref(caps);
    std::vector<uint8_t> seed{0x01};
    seed.insert(seed.end(), text.get(), text.get() + std::strlen(text.get()));
    write(dir + "/caps_text/" + name, seed);
  }
  return 0;
}
