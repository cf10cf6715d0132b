// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* The rig's control messages (core/rig_protocol.h): every form reads back equal, and every kind
 * of hostile input (truncation, repetition, unknown or missing keys, overflow, signs, leading
 * zeros, out-of-range values, control bytes, oversize, path-like names) is refused with a reason,
 * reading nothing outside the given bytes. */
#include <laser3d/core/rig_protocol.h>

#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <string>
#include <vector>

using namespace laser3d;

namespace {

std::optional<RigMessage> parse(const std::string &text, std::string *why = nullptr) {
  /* a heap copy of exactly the bytes, so ASan sees any read past the end */
  std::unique_ptr<char[]> copy(new char[text.size() ? text.size() : 1]);
  std::memcpy(copy.get(), text.data(), text.size());
  std::string error;
  auto m = parse_rig_message(copy.get(), text.size(), &error);
  if (why) *why = error;
  if (!m) {
    EXPECT_FALSE(error.empty()) << "a refusal says why: " << text;
  }
  return m;
}

}  // namespace

TEST(RigProtocol, EveryFormReadsBackEqual) {
  std::vector<RigMessage> messages(5);
  messages[0].type = RigMessageType::Hello;
  messages[0].board = "board-3_b";
  messages[0].camera = 3;
  messages[0].port = 65535;
  messages[0].ready = true;
  messages[1].type = RigMessageType::Base;
  messages[1].base = 18446744073709551615ull;
  messages[2].type = RigMessageType::Capture;
  messages[2].id = 9223372036854775807ull;
  messages[2].t = 0;
  messages[3].type = RigMessageType::Done;
  messages[3].id = 7;
  messages[3].board = "c";
  messages[3].camera = 4;
  messages[3].pts = 123456789;
  messages[3].late = true;
  messages[3].files = 2;
  messages[4].type = RigMessageType::File;
  messages[4].id = 1;
  messages[4].name = "cam0.pgm";
  messages[4].size = kRigMaxFileSize;
  for (const RigMessage &m : messages) {
    const std::string text = format_rig_message(m);
    SCOPED_TRACE(text);
    const auto back = parse(text);
    ASSERT_TRUE(back.has_value());
    EXPECT_TRUE(*back == m);
    /* without the newline too */
    const auto bare = parse(text.substr(0, text.size() - 1));
    ASSERT_TRUE(bare.has_value());
    EXPECT_TRUE(*bare == m);
  }
  const auto capture = parse("L3DRIG/1 CAPTURE t=5000000000 id=42");
  ASSERT_TRUE(capture.has_value()) << "keys in any order";
  EXPECT_EQ(capture->id, 42u);
  EXPECT_EQ(capture->t, 5000000000u);
}

TEST(RigProtocol, HostileInputIsRefused) {
  const char *const refused[] = {
      "",
      "\n",
      "L3DRIG/1",
      "L3DRIG/1 ",
      "L3DRIG/2 CAPTURE id=1 t=2",
      "l3drig/1 CAPTURE id=1 t=2",
      "L3DRIG/1 SHOOT id=1 t=2",
      "L3DRIG/1 CAPTURE",
      "L3DRIG/1 CAPTURE ",
      "L3DRIG/1 CAPTURE id=1",
      "L3DRIG/1 CAPTURE id=1 t=2 ",
      "L3DRIG/1 CAPTURE id=1  t=2",
      "L3DRIG/1 CAPTURE id=1 id=1 t=2",
      "L3DRIG/1 CAPTURE id=1 t=2 t=3",
      "L3DRIG/1 CAPTURE id=1 t=2 extra=3",
      "L3DRIG/1 CAPTURE id=1 t=2 port=3",
      "L3DRIG/1 CAPTURE id= t=2",
      "L3DRIG/1 CAPTURE =1 t=2",
      "L3DRIG/1 CAPTURE id t=2",
      "L3DRIG/1 CAPTURE id=0 t=2",
      "L3DRIG/1 CAPTURE id=-1 t=2",
      "L3DRIG/1 CAPTURE id=+1 t=2",
      "L3DRIG/1 CAPTURE id=01 t=2",
      "L3DRIG/1 CAPTURE id=1 t=0x10",
      "L3DRIG/1 CAPTURE id=1 t=1e9",
      "L3DRIG/1 CAPTURE id=9223372036854775808 t=2",
      "L3DRIG/1 CAPTURE id=1 t=18446744073709551616",
      "L3DRIG/1 CAPTURE id=1 t=99999999999999999999",
      "L3DRIG/1 CAPTURE id=1 t=2\n\n",
      "L3DRIG/1 CAPTURE id=1 t=2\r\n",
      "L3DRIG/1 CAPTURE id=1\tt=2",
      "L3DRIG/1 HELLO board=a camera=5 port=1 ready=1",
      "L3DRIG/1 HELLO board=a camera=0 port=1",
      "L3DRIG/1 HELLO board=a camera=0 port=1 ready=2",
      "L3DRIG/1 HELLO board=a camera=0 port=0 ready=0",
      "L3DRIG/1 HELLO board=a camera=0 port=65536 ready=0",
      "L3DRIG/1 HELLO board= camera=0 port=1 ready=0",
      "L3DRIG/1 HELLO board=a/b camera=0 port=1 ready=0",
      "L3DRIG/1 HELLO board=a.b camera=0 port=1 ready=0",
      "L3DRIG/1 HELLO board=aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa camera=0 port=1 ready=0",
      "L3DRIG/1 DONE id=1 board=a camera=0 pts=1 late=2 files=1",
      "L3DRIG/1 DONE id=1 board=a camera=0 pts=1 late=0 files=17",
      "L3DRIG/1 FILE id=1 name=../x size=1",
      "L3DRIG/1 FILE id=1 name=.hidden size=1",
      "L3DRIG/1 FILE id=1 name=a/b size=1",
      "L3DRIG/1 FILE id=1 name=a size=34603009",       /* kRigMaxFileSize + 1 */
      "L3DRIG/1 FILE id=1 name=cam0.json size=65537",  /* a sidecar over 64 KiB */
      "L3DRIG/1 FILE id=1 name=a size=268435456",
      "L3DRIG/1 BASE base=1 id=2",
      "L3DRIG/1 BASE\xff base=1",
  };
  for (const char *text : refused) {
    SCOPED_TRACE(text);
    EXPECT_FALSE(parse(text).has_value());
  }
  /* a NUL inside */
  EXPECT_FALSE(parse(std::string("L3DRIG/1 CAPTURE id=1\0 t=2", 26)).has_value());
  /* oversize, even if well formed up to there */
  std::string why;
  const std::string big = "L3DRIG/1 CAPTURE id=1 t=2" + std::string(600, ' ');
  EXPECT_FALSE(parse(big, &why).has_value());
  EXPECT_NE(why.find("at most 512"), std::string::npos) << why;
  /* every truncation of a valid message is refused (the last key goes missing or empty) */
  const std::string valid = "L3DRIG/1 DONE id=12 board=b1 camera=2 pts=987654321 late=1 files=2\n";
  for (size_t n = 0; n + 2 < valid.size(); ++n) EXPECT_FALSE(parse(valid.substr(0, n)).has_value()) << n;
  EXPECT_TRUE(parse(valid).has_value());
  EXPECT_TRUE(parse(valid.substr(0, valid.size() - 1)).has_value());
}

TEST(RigProtocol, FileSizesAreBoundedByTheirKind) {
  /* the host streams a file in chunks, but the header's size is still bounded by the largest
   * file a board sends: a 4096 x 4096 16-bit frame (+ framing), a sidecar of 64 KiB */
  EXPECT_EQ(rig_max_file_size("cam0.pgm"), kRigMaxFrameBytes + (1u << 20));
  EXPECT_EQ(rig_max_file_size("cam0.png"), kRigMaxFileSize);
  EXPECT_EQ(rig_max_file_size("cam0.json"), 65536u);
  std::string error;
  const std::string sidecar = "L3DRIG/1 FILE id=3 name=cam0.json size=65536";
  EXPECT_TRUE(parse_rig_message(sidecar.data(), sidecar.size(), &error).has_value()) << error;
  const std::string frame = "L3DRIG/1 FILE id=3 name=cam0.pgm size=34603008";
  EXPECT_TRUE(parse_rig_message(frame.data(), frame.size(), &error).has_value()) << error;
  const std::string over = "L3DRIG/1 FILE id=3 name=cam0.pgm size=34603009";
  EXPECT_FALSE(parse_rig_message(over.data(), over.size(), &error).has_value());
  EXPECT_NE(error.find("at most 34603008"), std::string::npos) << error;
}
