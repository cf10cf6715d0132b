// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: the five-camera rig's control messages (issue 10, docs/rig.md "Protocol").
 *
 * One message is one UDP datagram (or, for FILE, one header line on the TCP file stream) of
 * printable ASCII, at most kRigMaxMessage bytes:
 *
 *   L3DRIG/1 <TYPE> key=value key=value ...[\n]
 *
 *   HELLO   board=NAME camera=0..4 port=1..65535 ready=0|1
 *                                                     board -> host, every second: "I am here,
 *                                                     my commands go to this UDP port"; ready=1
 *                                                     once its camera runs on the shared clock
 *                                                     (only then is it sent captures)
 *   BASE    base=NS                                   host -> board: the pipeline base time (ns on
 *                                                     the host's network clock)
 *   CAPTURE id=ID t=NS                                host -> board: capture the frame at clock
 *                                                     time t (ns on the network clock)
 *   DONE    id=ID board=NAME camera=0..4 pts=NS late=0|1 files=N
 *                                                     board -> host: capture written and sent
 *   FILE    id=ID name=FILENAME size=BYTES            board -> host, TCP: the header of one file,
 *                                                     followed by exactly BYTES bytes
 *
 * Everything arriving is hostile: the parser takes (pointer, length), reads nothing outside it,
 * and refuses with a one-line reason anything that is not exactly one of the forms above: a
 * missing or repeated key, an unknown key, a key of another type, a number with a sign,
 * leading zeros beyond "0", more digits than fit in 64 bits, a name outside [A-Za-z0-9_-]
 * (file names: also '.', not first) or longer than its bound, a control character, a NUL, a
 * message over kRigMaxMessage bytes, two spaces in a row, a FILE size over its name's bound. IDs are 1..2^63-1; times are ns. */
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace laser3d {

inline constexpr size_t kRigMaxMessage = 512;
inline constexpr size_t kRigMaxBoardName = 32;
inline constexpr size_t kRigMaxFileName = 64;
/* The largest file a board sends (docs/rig.md "Files"): a frame of at most 4096 x 4096 (the
 * board's --size bound) in 16 bits, with the PGM header or PNG's framing (stored deflate blocks,
 * one filter byte a row, chunk headers: well under 1 MiB); a sidecar is at most 64 KiB. The host
 * streams a file into its temporary file in chunks, so a header's size is never allocated. */
inline constexpr uint64_t kRigMaxFrameBytes = 4096ull * 4096ull * 2ull;
inline constexpr uint64_t kRigMaxFileSize = kRigMaxFrameBytes + (1ull << 20);
inline constexpr uint64_t kRigMaxSidecarSize = 64ull << 10;
inline constexpr int kRigCameras = 5;

enum class RigMessageType { Hello, Base, Capture, Done, File };
const char *to_string(RigMessageType type);

struct RigMessage {
  RigMessageType type = RigMessageType::Hello;
  std::string board;  /* HELLO, DONE */
  int camera = 0;     /* HELLO, DONE: 0..4 */
  int port = 0;       /* HELLO: 1..65535 */
  bool ready = false; /* HELLO: capturing on the shared clock */
  uint64_t base = 0;  /* BASE */
  uint64_t id = 0;    /* CAPTURE, DONE, FILE: >= 1 */
  uint64_t t = 0;     /* CAPTURE */
  uint64_t pts = 0;   /* DONE: the captured frame's PTS on the shared clock */
  bool late = false;  /* DONE: T had passed when the command arrived */
  int files = 0;      /* DONE: files sent, 0..16 */
  std::string name;   /* FILE */
  uint64_t size = 0;  /* FILE: <= rig_max_file_size(name) */
  bool operator==(const RigMessage &o) const;
};

/* Parses one message; nullopt and *error (one line) when it is not one. */
std::optional<RigMessage> parse_rig_message(const char *data, size_t size, std::string *error);
/* The message's text (with the trailing newline); parse_rig_message reads it back equal. */
std::string format_rig_message(const RigMessage &message);

bool valid_rig_board_name(const std::string &name);
bool valid_rig_file_name(const std::string &name);
/* The bound of a FILE's size: kRigMaxSidecarSize for a .json name, else kRigMaxFileSize. */
uint64_t rig_max_file_size(const std::string &name);

}  // namespace laser3d
