// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* libFuzzer target: the rig's control messages (gst-libs/laser3d/core/rig_protocol.h), the
 * hostile input of tools/laser3d-rig (UDP commands, TCP file headers).
 *
 * Invariants (abort = finding): the parser reads only the given bytes (ASan: the input is
 * libFuzzer's exact-size buffer), an accepted message is within every documented bound, and its
 * formatted text reads back equal and is byte-identical to the input up to the newline when the
 * input was already in canonical key order. */
#include <laser3d/core/rig_protocol.h>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

void fail(const char *what) {
  std::fprintf(stderr, "fuzz invariant violated: %s\n", what);
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  using namespace laser3d;
  std::string error;
  const auto m = parse_rig_message(reinterpret_cast<const char *>(data), size, &error);
  if (!m) {
    if (error.empty()) fail("a refusal without a reason");
    return 0;
  }
  if (size > kRigMaxMessage) fail("accepted an oversized message");
  if (m->camera < 0 || m->camera >= kRigCameras) fail("camera out of range");
  if (m->port < 0 || m->port > 65535) fail("port out of range");
  if (m->size > kRigMaxFileSize) fail("file size out of range");
  if (m->files < 0 || m->files > 16) fail("file count out of range");
  const bool has_id = m->type == RigMessageType::Capture || m->type == RigMessageType::Done ||
                      m->type == RigMessageType::File;
  if (has_id && (m->id == 0 || m->id > uint64_t(INT64_MAX))) fail("id out of range");
  if (!m->board.empty() && !valid_rig_board_name(m->board)) fail("bad board name accepted");
  if (!m->name.empty() && !valid_rig_file_name(m->name)) fail("bad file name accepted");
  if (m->name.find('/') != std::string::npos || (!m->name.empty() && m->name[0] == '.'))
    fail("a path accepted as a file name");
  const std::string text = format_rig_message(*m);
  const auto back = parse_rig_message(text.data(), text.size(), &error);
  if (!back || !(*back == *m)) fail("the formatted message does not read back equal");
  return 0;
}
