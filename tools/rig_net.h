// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laser3d-rig's network helpers (GIO): resolve a host, bind a UDP port, send one protocol
 * message, and the TCP file stream (FILE header + bytes). Every failure is a one-line error. */
#pragma once

#include <laser3d/core/rig_protocol.h>

#include <gio/gio.h>

#include <memory>

#include <string>
#include <vector>

namespace laser3d::rig {

struct GObjectDeleter {
  void operator()(gpointer p) const {
    if (p) g_object_unref(p);
  }
};
template <class T>
using GPtr = std::unique_ptr<T, GObjectDeleter>;

/* host:port as a socket address; nullptr and *error ("unknown host 'x'") when unresolvable. */
GPtr<GSocketAddress> resolve_address(const std::string &host, int port, std::string *error);
/* A UDP socket bound to 0.0.0.0:port (0: any free port); nullptr and *error when the port is in
 * use or cannot be bound. */
GPtr<GSocket> bind_udp(int port, std::string *error);
int local_port(GSocket *socket);
bool send_message(GSocket *socket, GSocketAddress *to, const RigMessage &message);

struct OutgoingFile {
  std::string name;
  std::vector<uint8_t> bytes;
};
/* Connects to host:port and sends each file as a FILE header then its bytes; false and *error
 * on failure. */
bool send_files(const std::string &host, int port, uint64_t id,
                const std::vector<OutgoingFile> &files, std::string *error);

}  // namespace laser3d::rig
