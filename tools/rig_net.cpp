// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "rig_net.h"

#include <algorithm>
#include <cstdio>

namespace laser3d::rig {

namespace {

std::string take_error(GError *e) {
  std::string s = e ? e->message : "unknown error";
  if (e) g_error_free(e);
  return s;
}

}  // namespace

GPtr<GSocketAddress> resolve_address(const std::string &host, int port, std::string *error) {
  if (port < 1 || port > 65535) {
    *error = "port " + std::to_string(port) + " out of 1..65535";
    return nullptr;
  }
  GInetAddress *literal = g_inet_address_new_from_string(host.c_str());
  if (literal) {
    GSocketAddress *a = g_inet_socket_address_new(literal, guint16(port));
    g_object_unref(literal);
    return GPtr<GSocketAddress>(a);
  }
  GResolver *resolver = g_resolver_get_default();
  GError *e = nullptr;
  GList *list = g_resolver_lookup_by_name(resolver, host.c_str(), nullptr, &e);
  g_object_unref(resolver);
  if (!list) {
    *error = "unknown host '" + host + "': " + take_error(e);
    return nullptr;
  }
  GSocketAddress *a = g_inet_socket_address_new(G_INET_ADDRESS(list->data), guint16(port));
  g_resolver_free_addresses(list);
  return GPtr<GSocketAddress>(a);
}

GPtr<GSocket> bind_udp(int port, std::string *error) {
  GError *e = nullptr;
  GPtr<GSocket> socket(
      g_socket_new(G_SOCKET_FAMILY_IPV4, G_SOCKET_TYPE_DATAGRAM, G_SOCKET_PROTOCOL_UDP, &e));
  if (!socket) {
    *error = "cannot create a UDP socket: " + take_error(e);
    return nullptr;
  }
  GInetAddress *any = g_inet_address_new_any(G_SOCKET_FAMILY_IPV4);
  GSocketAddress *address = g_inet_socket_address_new(any, guint16(port));
  g_object_unref(any);
  const gboolean bound = g_socket_bind(socket.get(), address, FALSE, &e);
  g_object_unref(address);
  if (!bound) {
    *error = "UDP port " + std::to_string(port) + ": " + take_error(e);
    return nullptr;
  }
  g_socket_set_blocking(socket.get(), FALSE);
  return socket;
}

int local_port(GSocket *socket) {
  GSocketAddress *a = g_socket_get_local_address(socket, nullptr);
  if (!a) return 0;
  const int port = g_inet_socket_address_get_port(G_INET_SOCKET_ADDRESS(a));
  g_object_unref(a);
  return port;
}

bool send_message(GSocket *socket, GSocketAddress *to, const RigMessage &message) {
  const std::string text = format_rig_message(message);
  return g_socket_send_to(socket, to, text.data(), text.size(), nullptr, nullptr) ==
         gssize(text.size());
}

std::string error_line(GstMessage *error) {
  GError *e = nullptr;
  gchar *debug = nullptr;
  gst_message_parse_error(error, &e, &debug);
  std::string line = e ? e->message : "error";
  if (debug) {
    std::string d = debug; /* "file.c(line): function (): /element/path:\nreason" */
    std::replace(d.begin(), d.end(), '\n', ' ');
    const size_t prefix = d.find(" (): ");
    if (prefix != std::string::npos) d = d.substr(prefix + 5);
    line += " (" + d + ")";
  }
  if (e) g_error_free(e);
  g_free(debug);
  return line;
}

bool start_playing(GstElement *pipeline, const char *who) {
  if (gst_element_set_state(pipeline, GST_STATE_PLAYING) != GST_STATE_CHANGE_FAILURE) return true;
  GstBus *bus = gst_element_get_bus(pipeline);
  GstMessage *m = gst_bus_pop_filtered(bus, GST_MESSAGE_ERROR);
  std::fprintf(stderr, "%s: %s\n", who, m ? error_line(m).c_str() : "cannot start the pipeline");
  if (m) gst_message_unref(m);
  gst_object_unref(bus);
  return false;
}

void for_each_rtcp_packet(GstPadProbeInfo *info, const std::function<void(GstRTCPPacket *)> &f) {
  GstBuffer *buffer = GST_PAD_PROBE_INFO_BUFFER(info);
  if (!buffer || !gst_rtcp_buffer_validate_reduced(buffer)) return;
  GstRTCPBuffer rtcp = GST_RTCP_BUFFER_INIT;
  if (!gst_rtcp_buffer_map(buffer, GST_MAP_READ, &rtcp)) return;
  GstRTCPPacket packet;
  for (gboolean more = gst_rtcp_buffer_get_first_packet(&rtcp, &packet); more;
       more = gst_rtcp_packet_move_to_next(&packet))
    f(&packet);
  gst_rtcp_buffer_unmap(&rtcp);
}

void set_rtcp_interval(GstElement *rtpbin, GstClockTime interval) {
  GObject *session = nullptr;
  g_signal_emit_by_name(rtpbin, "get-internal-session", 0u, &session);
  if (!session) return;
  g_object_set(session, "rtcp-min-interval", guint64(interval), nullptr);
  g_object_unref(session);
}

bool send_files(const std::string &host, int port, uint64_t id,
                const std::vector<OutgoingFile> &files, std::string *error) {
  GPtr<GSocketAddress> address = resolve_address(host, port, error);
  if (!address) return false;
  GPtr<GSocketClient> client(g_socket_client_new());
  g_socket_client_set_timeout(client.get(), 5);
  /* a rig's boards talk to the host directly: no proxy look-up (GIO's resolver may load modules
   * and block for seconds) */
  g_socket_client_set_enable_proxy(client.get(), FALSE);
  GError *e = nullptr;
  GPtr<GSocketConnection> connection(
      g_socket_client_connect(client.get(), G_SOCKET_CONNECTABLE(address.get()), nullptr, &e));
  if (!connection) {
    *error = "file stream to " + host + ":" + std::to_string(port) + ": " + take_error(e);
    return false;
  }
  GOutputStream *out = g_io_stream_get_output_stream(G_IO_STREAM(connection.get()));
  for (const OutgoingFile &f : files) {
    RigMessage header;
    header.type = RigMessageType::File;
    header.id = id;
    header.name = f.name;
    header.size = f.bytes.size();
    const std::string text = format_rig_message(header);
    if (!g_output_stream_write_all(out, text.data(), text.size(), nullptr, nullptr, &e) ||
        !g_output_stream_write_all(out, f.bytes.data(), f.bytes.size(), nullptr, nullptr, &e)) {
      *error = "file stream: " + take_error(e);
      return false;
    }
  }
  if (!g_io_stream_close(G_IO_STREAM(connection.get()), nullptr, &e)) {
    *error = "file stream: " + take_error(e);
    return false;
  }
  return true;
}

}  // namespace laser3d::rig
