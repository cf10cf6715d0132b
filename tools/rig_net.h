// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laser3d-rig's network helpers (GIO): resolve a host, bind a UDP port, send one protocol
 * message, and the TCP file stream (FILE header + bytes). Every failure is a one-line error. */
#pragma once

#include <laser3d/core/rig_protocol.h>

#include <gio/gio.h>
#include <gst/gst.h>
#include <gst/rtp/gstrtcpbuffer.h>

#include <functional>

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

/* The previews' RTCP (docs/rig.md "Previews"): reports every second instead of rtpbin's 5 s
 * minimum, so the host has a sender report (the capture-time mapping) within a second. */
inline constexpr GstClockTime kPreviewRtcpInterval = GST_SECOND;
void set_rtcp_interval(GstElement *rtpbin, GstClockTime interval);
/* Calls `f` on each packet of the RTCP compound buffer a pad probe sees (nothing when it is not
 * valid RTCP: the ports are open to anyone). */
void for_each_rtcp_packet(GstPadProbeInfo *info, const std::function<void(GstRTCPPacket *)> &f);
/* With ntp-time-source=clock-time, rtpbin (1.22) writes a sender report's NTP field as the
 * pipeline clock's time in NTP's 32.32 fixed point without the 1900 epoch (read off the SRs the
 * boards send): these convert between the two. */
inline guint64 ntp_format_of_clock(GstClockTime t) {
  return gst_util_uint64_scale(t, G_GUINT64_CONSTANT(1) << 32, GST_SECOND);
}
inline GstClockTime clock_from_ntp_format(guint64 ntp) {
  return gst_util_uint64_scale(ntp, GST_SECOND, G_GUINT64_CONSTANT(1) << 32);
}

/* An ERROR message as one line: its text and, in brackets, its debug text on one line (where
 * udpsrc says which port is in use). */
std::string error_line(GstMessage *error);
/* Sets `pipeline` PLAYING; false and one line on stderr (`who`: the program and role) when the
 * state change fails at once (a port in use, a missing device). */
bool start_playing(GstElement *pipeline, const char *who);

struct OutgoingFile {
  std::string name;
  std::vector<uint8_t> bytes;
};
/* Connects to host:port and sends each file as a FILE header then its bytes; false and *error
 * on failure. */
bool send_files(const std::string &host, int port, uint64_t id,
                const std::vector<OutgoingFile> &files, std::string *error);

}  // namespace laser3d::rig
