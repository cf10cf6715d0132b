// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* The input format shared by fuzz-rtppolardepay and fuzz-depacketizer: one option byte, then
 * chunks [control:1][length:2 big-endian][bytes]. A chunk with control bit 0x40 (and not 0x80,
 * raw RTP) is read by the caps grammar and becomes one or two in-band caps fragments (media
 * type, caps id and the split from its first byte); any other chunk is one payload as it is. */
#pragma once

#include "caps_grammar.h"
#include "polar_rtp_format.h"

#include <laser3d/gst/gst_util.h>
#include <laser3d/gst/media.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

namespace laser3d::fuzz {

/* The caps text of a valid 720-sample polar profile: what a well-behaved sender announces when
 * the input does not supply caps of its own. */
inline std::string valid_profile_caps_text() {
  ProfileInfo info;
  info.samples = 720;
  info.geometry = ProfileGeometry::Columns;
  info.image_width = 720;
  info.image_height = 256;
  CapsPtr media(info.to_caps());
  GCharPtr text(gst_caps_to_string(media.get()));
  return text.get();
}

struct Chunk {
  uint8_t control = 0;
  const uint8_t *bytes = nullptr;
  size_t length = 0;
};

class ChunkReader {
 public:
  ChunkReader(const uint8_t *data, size_t size) : data_(data), size_(size) {}
  bool next(Chunk *c) {
    if (pos_ + 3 > size_) return false;
    c->control = data_[pos_];
    c->length = std::min<size_t>(size_t(data_[pos_ + 1]) << 8 | data_[pos_ + 2], size_ - pos_ - 3);
    c->bytes = data_ + pos_ + 3;
    pos_ += 3 + c->length;
    return true;
  }

 private:
  const uint8_t *data_;
  size_t size_, pos_ = 1; /* after the option byte */
};

/* Our payload header (docs/rtp-payload.md 4.2) of a caps fragment, followed by its bytes. */
inline std::vector<uint8_t> caps_fragment(bool cloud, uint8_t caps_id, const std::string &text,
                                          size_t first, size_t count) {
  rtp::PayloadHeader h;
  h.media = cloud ? rtp::MediaType::Cloud : rtp::MediaType::Profile;
  h.kind = rtp::PacketKind::Caps;
  h.caps_id = caps_id;
  h.unit_size = 1;
  h.total = uint32_t(text.size());
  h.first = uint32_t(first);
  std::vector<uint8_t> v(rtp::kPayloadHeaderSize + count);
  rtp::write_header(h, v.data());
  std::memcpy(v.data() + rtp::kPayloadHeaderSize, text.data() + first, count);
  return v;
}

/* The payloads one chunk stands for (none: a grammar chunk that yields an empty string). */
inline std::vector<std::vector<uint8_t>> chunk_payloads(const Chunk &c) {
  std::vector<std::vector<uint8_t>> out;
  if (!(c.control & 0x80) && (c.control & 0x40) && c.length > 0) {
    const std::string text = CapsGrammar(c.bytes + 1, c.length - 1).caps();
    if (text.empty()) return out;
    const bool cloud = c.bytes[0] & 1;
    const uint8_t id = uint8_t(c.bytes[0] >> 1 & 7);
    const size_t split = c.bytes[0] & 0x80 ? text.size() / 2 : text.size();
    out.push_back(caps_fragment(cloud, id, text, 0, split));
    if (split < text.size()) out.push_back(caps_fragment(cloud, id, text, split, text.size() - split));
  } else {
    out.emplace_back(c.bytes, c.bytes + c.length);
  }
  return out;
}

}  // namespace laser3d::fuzz
