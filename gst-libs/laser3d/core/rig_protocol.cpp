// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "rig_protocol.h"

#include <cstring>
#include <string_view>

namespace laser3d {

namespace {

constexpr std::string_view kMagic = "L3DRIG/1 ";

struct Field {
  const char *key;
  bool seen = false;
  std::string_view value;
};

bool name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-';
}

/* Decimal, no sign, no leading zero (except "0"), at most 20 digits, no overflow. */
bool parse_u64(std::string_view s, uint64_t *out) {
  if (s.empty() || s.size() > 20 || (s.size() > 1 && s[0] == '0')) return false;
  uint64_t v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    const uint64_t d = uint64_t(c - '0');
    if (v > (UINT64_MAX - d) / 10) return false;
    v = v * 10 + d;
  }
  *out = v;
  return true;
}

bool parse_bounded(std::string_view s, uint64_t lo, uint64_t hi, uint64_t *out) {
  return parse_u64(s, out) && *out >= lo && *out <= hi;
}

const char *const *keys_of(RigMessageType type) {
  static const char *const hello[] = {"board", "camera", "port", "ready", nullptr};
  static const char *const base[] = {"base", nullptr};
  static const char *const capture[] = {"id", "t", nullptr};
  static const char *const done[] = {"id", "board", "camera", "pts", "late", "files", nullptr};
  static const char *const file[] = {"id", "name", "size", nullptr};
  switch (type) {
    case RigMessageType::Hello: return hello;
    case RigMessageType::Base: return base;
    case RigMessageType::Capture: return capture;
    case RigMessageType::Done: return done;
    case RigMessageType::File: return file;
  }
  return hello;
}

bool fail(std::string *error, const std::string &why) {
  if (error) *error = why;
  return false;
}

/* Splits "k=v k=v" into the type's fields: each key once, no other key. */
bool read_fields(std::string_view rest, RigMessageType type, Field *fields, size_t count,
                 std::string *error) {
  while (!rest.empty()) {
    const size_t space = rest.find(' ');
    const std::string_view token = rest.substr(0, space);
    rest = space == std::string_view::npos ? std::string_view() : rest.substr(space + 1);
    if (token.empty()) return fail(error, "empty field (two spaces, or a trailing space)");
    if (space != std::string_view::npos && rest.empty())
      return fail(error, "trailing space");
    const size_t eq = token.find('=');
    if (eq == std::string_view::npos || eq == 0) return fail(error, "field without key=value");
    const std::string_view key = token.substr(0, eq);
    Field *field = nullptr;
    for (size_t i = 0; i < count; ++i)
      if (key == fields[i].key) field = &fields[i];
    if (!field)
      return fail(error, "unknown key '" + std::string(key.substr(0, 16)) + "' in " +
                             to_string(type));
    if (field->seen) return fail(error, "key '" + std::string(key) + "' repeated");
    field->seen = true;
    field->value = token.substr(eq + 1);
  }
  for (size_t i = 0; i < count; ++i)
    if (!fields[i].seen)
      return fail(error, std::string("missing key '") + fields[i].key + "' in " + to_string(type));
  return true;
}

/* The typed values of the fields; false and *error naming the key when one is out of form. */
bool read_values(RigMessage &m, const Field *fields, size_t count, std::string *error) {
  uint64_t v = 0;
  for (size_t i = 0; i < count; ++i) {
    const std::string key = fields[i].key;
    const std::string_view s = fields[i].value;
    bool ok = true;
    if (key == "board") {
      m.board = std::string(s);
      ok = valid_rig_board_name(m.board);
    } else if (key == "name") {
      m.name = std::string(s);
      ok = valid_rig_file_name(m.name);
    } else if (key == "camera") {
      ok = parse_bounded(s, 0, kRigCameras - 1, &v);
      m.camera = int(v);
    } else if (key == "port") {
      ok = parse_bounded(s, 1, 65535, &v);
      m.port = int(v);
    } else if (key == "files") {
      ok = parse_bounded(s, 0, 16, &v);
      m.files = int(v);
    } else if (key == "late") {
      ok = parse_bounded(s, 0, 1, &v);
      m.late = v == 1;
    } else if (key == "ready") {
      ok = parse_bounded(s, 0, 1, &v);
      m.ready = v == 1;
    } else if (key == "id") {
      ok = parse_bounded(s, 1, uint64_t(INT64_MAX), &m.id);
    } else if (key == "size") {
      ok = parse_u64(s, &m.size); /* bounded by the name's kind below */
    } else if (key == "base") {
      ok = parse_u64(s, &m.base);
    } else if (key == "t") {
      ok = parse_u64(s, &m.t);
    } else if (key == "pts") {
      ok = parse_u64(s, &m.pts);
    }
    if (!ok) return fail(error, "bad value for '" + key + "'");
  }
  if (m.type == RigMessageType::File && m.size > rig_max_file_size(m.name))
    return fail(error, "file " + m.name + " of " + std::to_string(m.size) + " bytes (at most " +
                           std::to_string(rig_max_file_size(m.name)) + ")");
  return true;
}

}  // namespace

const char *to_string(RigMessageType type) {
  switch (type) {
    case RigMessageType::Hello: return "HELLO";
    case RigMessageType::Base: return "BASE";
    case RigMessageType::Capture: return "CAPTURE";
    case RigMessageType::Done: return "DONE";
    case RigMessageType::File: return "FILE";
  }
  return "?";
}

bool valid_rig_board_name(const std::string &name) {
  if (name.empty() || name.size() > kRigMaxBoardName) return false;
  for (char c : name)
    if (!name_char(c)) return false;
  return true;
}

bool valid_rig_file_name(const std::string &name) {
  if (name.empty() || name.size() > kRigMaxFileName || name[0] == '.') return false;
  for (char c : name)
    if (!name_char(c) && c != '.') return false;
  return true;
}

uint64_t rig_max_file_size(const std::string &name) {
  const size_t n = name.size();
  return n >= 5 && name.compare(n - 5, 5, ".json") == 0 ? kRigMaxSidecarSize : kRigMaxFileSize;
}

bool RigMessage::operator==(const RigMessage &o) const {
  return type == o.type && board == o.board && camera == o.camera && port == o.port &&
         ready == o.ready &&
         base == o.base && id == o.id && t == o.t && pts == o.pts && late == o.late &&
         files == o.files && name == o.name && size == o.size;
}

std::optional<RigMessage> parse_rig_message(const char *data, size_t size, std::string *error) {
  if (!data || size == 0) return fail(error, "empty message"), std::nullopt;
  if (size > kRigMaxMessage)
    return fail(error, "message of " + std::to_string(size) + " bytes (at most " +
                           std::to_string(kRigMaxMessage) + ")"),
           std::nullopt;
  std::string_view text(data, size);
  if (text.back() == '\n') text.remove_suffix(1);
  for (char c : text)
    if (c < 0x20 || c > 0x7e) return fail(error, "control or non-ASCII byte"), std::nullopt;
  if (text.substr(0, kMagic.size()) != kMagic)
    return fail(error, "not an L3DRIG/1 message"), std::nullopt;
  text.remove_prefix(kMagic.size());
  const size_t space = text.find(' ');
  const std::string_view word = text.substr(0, space);
  const std::string_view rest =
      space == std::string_view::npos ? std::string_view() : text.substr(space + 1);
  RigMessage m;
  bool known = false;
  for (RigMessageType type : {RigMessageType::Hello, RigMessageType::Base,
                              RigMessageType::Capture, RigMessageType::Done, RigMessageType::File})
    if (word == to_string(type)) {
      m.type = type;
      known = true;
    }
  if (!known) return fail(error, "unknown message type"), std::nullopt;
  if (space != std::string_view::npos && rest.empty())
    return fail(error, "trailing space"), std::nullopt;
  Field fields[8];
  size_t count = 0;
  for (const char *const *key = keys_of(m.type); *key; ++key) fields[count++].key = *key;
  if (!read_fields(rest, m.type, fields, count, error)) return std::nullopt;
  if (!read_values(m, fields, count, error)) return std::nullopt;
  return m;
}

std::string format_rig_message(const RigMessage &m) {
  std::string s(kMagic);
  s += to_string(m.type);
  auto add = [&s](const char *key, const std::string &value) {
    s += ' ';
    s += key;
    s += '=';
    s += value;
  };
  switch (m.type) {
    case RigMessageType::Hello:
      add("board", m.board);
      add("camera", std::to_string(m.camera));
      add("port", std::to_string(m.port));
      add("ready", m.ready ? "1" : "0");
      break;
    case RigMessageType::Base: add("base", std::to_string(m.base)); break;
    case RigMessageType::Capture:
      add("id", std::to_string(m.id));
      add("t", std::to_string(m.t));
      break;
    case RigMessageType::Done:
      add("id", std::to_string(m.id));
      add("board", m.board);
      add("camera", std::to_string(m.camera));
      add("pts", std::to_string(m.pts));
      add("late", m.late ? "1" : "0");
      add("files", std::to_string(m.files));
      break;
    case RigMessageType::File:
      add("id", std::to_string(m.id));
      add("name", m.name);
      add("size", std::to_string(m.size));
      break;
  }
  s += '\n';
  return s;
}

}  // namespace laser3d
