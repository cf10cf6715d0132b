// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* A caps-string grammar for the fuzz targets (issue 18): fuzzer bytes pick productions, so the
 * inputs are caps strings close to what a sender writes (our media types, their field names,
 * GStreamer's type casts) with every hostile variant GStreamer's own parser would act on: other
 * types (GstCaps, structure, bitmask...), nested caps inside quoted strings, lists, ranges,
 * arrays, ';', out-of-range numbers, inf/nan, bad escapes, non-ASCII bytes. */
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace laser3d::fuzz {

class CapsGrammar {
 public:
  CapsGrammar(const uint8_t *data, size_t size) : p_(data), end_(data + size) {}

  std::string caps(int depth = 0) {
    std::string out = name();
    const unsigned fields = byte() % 14;
    for (unsigned i = 0; i < fields && !done(); ++i) {
      out += separator();
      out += key();
      out += pick({"=", "=", "=", " = ", "==", ""});
      out += value(depth);
    }
    if (byte() % 16 == 0) out += pick({";", "; ", ";video/x-raw", ",", " "});
    return out;
  }

 private:
  bool done() const { return p_ >= end_; }
  uint8_t byte() { return done() ? 0 : *p_++; }
  uint32_t word() {
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v = v << 8 | byte();
    return v;
  }
  template <size_t N>
  const char *pick(const char *const (&options)[N]) {
    return options[byte() % N];
  }

  std::string name() {
    switch (byte() % 8) {
      case 0: case 1: case 2: return "application/x-laser-profile";
      case 3: case 4: case 5: return "application/x-point-cloud";
      case 6: return pick({"video/x-raw", "application/x-laser-profilex", "\"1x\"", "",
                           "application/x-point-cloud;", "application/x-laser-profile "});
      default: return raw(byte() % 24);
    }
  }
  std::string separator() {
    return pick({", ", ", ", ", ", ",", ",  ", " ,", ";", ",\t"});
  }
  std::string key() {
    if (byte() % 8 == 0) return raw(byte() % 12);
    return pick({"version", "samples", "geometry", "width", "height", "undistorted", "framerate",
                 "center-x", "center-y", "radius-start", "radius-step", "angle-start",
                 "angle-step", "fx", "fy", "cx", "cy", "rectify-phi", "rectify-omega",
                 "organized", "frame", "points", "x", "note", "1a", "a b", "version"});
  }
  std::string type() {
    return pick({"", "", "(int)", "(int)", "(uint)", "(gint64)", "(int64)", "(boolean)", "(b)",
                 "(string)", "(s)", "(double)", "(d)", "(float)", "(fraction)", "(GstCaps)",
                 "(structure)", "(GstStructure)", "(bitmask)", "(GstFlagSet)", "(list)",
                 "(array)", "(buffer)", "(date)", "(GstDateTime)", "(tring)", "(int", "((int))",
                 "(guint64)", "(GValueArray)", "(GstTagList)", "(GstSample)", "()"});
  }
  std::string number() {
    switch (byte() % 12) {
      case 0: return pick({"0", "1", "-1", "720", "4194304", "4194305", "262144", "16", "1000"});
      case 1: return pick({"2147483647", "2147483648", "-2147483648", "-2147483649",
                           "4294967295", "4294967296", "9223372036854775807",
                           "9223372036854775808", "-9223372036854775808",
                           "99999999999999999999", "0x10", "010", "+5", "--1"});
      case 2: return pick({"1e308", "1e309", "-1e309", "inf", "-inf", "nan", "NaN", "0.5",
                           "-0.0", "1e-320", ".5", "5.", "1e", "0x1p3", "1.7976931348623157e308"});
      case 3: return pick({"30/1", "30000/1001", "1/0", "0/1", "-1/2", "1/-2", "2147483647/1",
                           "-2147483648/1", "1/2147483648", "/1", "1/"});
      case 4: return pick({"true", "false", "yes", "no", "t", "f", "TRUE", "maybe"});
      case 5: return pick({"polar", "rows", "columns", "camera", "scan", "diagonal"});
      case 6: return std::to_string(int32_t(word()));
      case 7: return std::to_string(word() % 5000000);
      case 8: return std::to_string(int32_t(word())) + "/" + std::to_string(word() % 100000);
      case 9: return std::to_string(double(int32_t(word())) / double(1 + (word() % 1000)));
      default: return std::to_string(byte());
    }
  }
  std::string value(int depth) {
    std::string t = type();
    switch (byte() % 10) {
      case 0: case 1: case 2: case 3: return t + number();
      case 4: return t + quoted(depth);
      case 5: return t + pick({"{", "[", "<"}) + number() + ", " + number() +
                     pick({"}", "]", ">", ""});
      case 6: return t + "{" + t + "{" + number() + "}}";
      case 7: return t + raw(byte() % 16);
      case 8: return t;
      default: return t + " " + number();
    }
  }
  /* A quoted string, often holding a nested caps string escaped as GStreamer would read it. */
  std::string quoted(int depth) {
    std::string inner = depth < 3 && byte() % 2 ? caps(depth + 1) : raw(byte() % 20);
    std::string out = "\"";
    const bool escape = byte() % 4 != 0;
    for (char c : inner) {
      if (escape && (c == '"' || c == '\\' || c == ',' || c == '=' || c == '{' || c == '}'))
        out += '\\';
      out += c;
    }
    if (byte() % 8) out += '"';
    return out;
  }
  /* Bytes from the input as they are: control, non-ASCII, quotes, backslashes. */
  std::string raw(size_t n) {
    std::string out;
    for (size_t i = 0; i < n && !done(); ++i) out += char(byte());
    return out;
  }

  const uint8_t *p_, *end_;
};

}  // namespace laser3d::fuzz
