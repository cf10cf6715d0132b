// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "caps_text.h"

#include <laser3d/gst/media.h>

#include <cfloat>
#include <climits>
#include <cmath>
#include <cstring>
#include <cstdint>
#include <mutex>
#include <set>

namespace laser3d::rtp {

namespace {

enum class Type { Untyped, Int, UInt, Int64, Boolean, String, Double, Float, Fraction };

struct TypeName {
  const char *name;
  Type type;
};
/* GStreamer's own spellings (gst_structure_to_abbr, g_type_name) of the whitelisted types. */
constexpr TypeName kTypes[] = {
    {"int", Type::Int},         {"i", Type::Int},          {"uint", Type::UInt},
    {"u", Type::UInt},          {"int64", Type::Int64},    {"gint64", Type::Int64},
    {"boolean", Type::Boolean}, {"bool", Type::Boolean},   {"b", Type::Boolean},
    {"string", Type::String},   {"str", Type::String},     {"s", Type::String},
    {"double", Type::Double},   {"d", Type::Double},       {"float", Type::Float},
    {"f", Type::Float},         {"fraction", Type::Fraction},
};

bool is_token_char(char c) {
  return g_ascii_isalnum(c) || std::strchr("_+-./:", c) != nullptr;
}

/* A decimal integer with an optional sign, in [lo, hi] (compared exactly, in integers). */
bool to_integer(const std::string &t, int64_t lo, int64_t hi, int64_t *out) {
  size_t i = 0;
  const bool negative = !t.empty() && t[0] == '-';
  if (!t.empty() && (t[0] == '-' || t[0] == '+')) i = 1;
  if (i == t.size() || t.size() - i > 19) return false; /* 19 digits fit in uint64_t */
  uint64_t v = 0;
  for (; i < t.size(); ++i) {
    if (!g_ascii_isdigit(t[i])) return false;
    v = v * 10 + uint64_t(t[i] - '0');
  }
  if (negative) {
    const uint64_t most = lo < 0 ? uint64_t(-(lo + 1)) + 1 : 0;
    if (v > most) return false;
    *out = v == 0 ? 0 : -int64_t(v - 1) - 1;
  } else {
    if (hi < 0 || v > uint64_t(hi) || (lo > 0 && v < uint64_t(lo))) return false;
    *out = int64_t(v);
  }
  return true;
}

bool to_real(const std::string &t, double *out) {
  if (t.empty()) return false;
  for (char c : t)
    if (!g_ascii_isdigit(c) && !std::strchr(".eE+-", c)) return false; /* no inf, nan, hex */
  char *end = nullptr;
  const double v = g_ascii_strtod(t.c_str(), &end);
  if (end != t.c_str() + t.size() || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

bool to_boolean(const std::string &t, gboolean *out) {
  for (const char *yes : {"true", "yes", "t"}) {
    if (!g_ascii_strcasecmp(t.c_str(), yes)) {
      *out = TRUE;
      return true;
    }
  }
  for (const char *no : {"false", "no", "f"}) {
    if (!g_ascii_strcasecmp(t.c_str(), no)) {
      *out = FALSE;
      return true;
    }
  }
  return false;
}

bool to_fraction(const std::string &t, int *n, int *d) {
  const size_t slash = t.find('/');
  int64_t num = 0, den = 1;
  if (!to_integer(t.substr(0, slash), -INT_MAX, INT_MAX, &num)) return false;
  if (slash != std::string::npos && !to_integer(t.substr(slash + 1), 1, INT_MAX, &den))
    return false;
  *n = int(num);
  *d = int(den);
  return true;
}

/* Field names beyond our media types' (media.h is_caps_field) travel too (docs/rtp-payload.md,
 * goal 1), but GStreamer makes a GQuark of every field name and GLib never frees one: a sender
 * inventing names would grow the receiver's memory without bound (a fuzz campaign of 2.3 million
 * inputs made so many that GLib left its outgrown quark arrays behind, 48 KiB). So a name that
 * is not a quark yet is admitted only while the process has taken fewer than kMaxNewFieldNames
 * of them (a deployment's own extension fields are a handful), each at most kMaxFieldNameLength
 * long; names already known cost nothing and always pass. */
constexpr size_t kMaxNewFieldNames = 64;
constexpr size_t kMaxFieldNameLength = 64;

bool admit_field_name(const char *media_type, const std::string &key, std::string *refused) {
  if (is_caps_field(media_type, key)) return true;
  if (key.size() > kMaxFieldNameLength) {
    *refused = "field name " + key.substr(0, kMaxFieldNameLength) + "... longer than " +
               std::to_string(kMaxFieldNameLength) + " characters";
    return false;
  }
  if (g_quark_try_string(key.c_str()) != 0) return true;
  static std::mutex mutex;
  static std::set<std::string> admitted; /* names this process let become quarks */
  std::lock_guard<std::mutex> lock(mutex);
  if (admitted.count(key) || admitted.size() < kMaxNewFieldNames) {
    admitted.insert(key);
    return true;
  }
  *refused = "unknown field " + key + " for " + media_type + ": this process already took " +
             std::to_string(kMaxNewFieldNames) + " field names its media types do not define";
  return false;
}

class Parser {
 public:
  Parser(const std::string &text, std::string *why) : t_(text), why_(why) {}

  CapsPtr parse() {
    for (unsigned char c : t_)
      if (c < 0x20 || c > 0x7e) return fail(t_.find(char(c)), "a control or non-ASCII byte");
    const char *name = nullptr;
    for (const char *candidate : {kProfileMediaType, kCloudMediaType})
      if (t_.compare(0, std::strlen(candidate), candidate) == 0) name = candidate;
    pos_ = name ? std::strlen(name) : 0;
    if (!name || (pos_ < t_.size() && t_[pos_] != ','))
      return fail(0, std::string("does not start with ") + kProfileMediaType + " or " +
                         kCloudMediaType);
    structure_ = gst_structure_new_empty(name);
    std::set<std::string> keys;
    while (pos_ < t_.size()) {
      ++pos_; /* the ',' */
      skip_spaces();
      const size_t key_at = pos_;
      std::string key;
      if (pos_ < t_.size() && g_ascii_isalpha(t_[pos_]))
        while (pos_ < t_.size() && is_token_char(t_[pos_])) key += t_[pos_++];
      if (key.empty()) return fail(key_at, "a field name must start with a letter");
      std::string refused;
      if (!admit_field_name(name, key, &refused)) return fail(key_at, refused);
      if (!keys.insert(key).second) return fail(key_at, "field " + key + " given twice");
      if (keys.size() > kMaxCapsFields)
        return fail(key_at, "more than " + std::to_string(kMaxCapsFields) + " fields");
      skip_spaces();
      if (!eat('=')) return fail(pos_, "'=' expected after " + key);
      skip_spaces();
      if (!field(key)) return nullptr;
      skip_spaces();
      if (pos_ < t_.size() && t_[pos_] != ',')
        return fail(pos_, "',' expected after the value of " + key +
                              " (one structure of scalar fields: no lists, ranges or ';')");
    }
    CapsPtr caps(gst_caps_new_full(structure_, nullptr));
    structure_ = nullptr;
    return caps;
  }

  ~Parser() {
    if (structure_) gst_structure_free(structure_);
  }

 private:
  void skip_spaces() {
    while (pos_ < t_.size() && t_[pos_] == ' ') ++pos_;
  }
  bool eat(char c) {
    if (pos_ < t_.size() && t_[pos_] == c) return ++pos_, true;
    return false;
  }
  std::nullptr_t fail(size_t at, const std::string &what) {
    if (why_) *why_ = "caps string, byte " + std::to_string(at) + ": " + what;
    return nullptr;
  }

  bool read_type(Type *type) {
    *type = Type::Untyped;
    if (!eat('(')) return true;
    const size_t at = pos_;
    const size_t close = t_.find(')', pos_);
    const std::string name = t_.substr(pos_, close == std::string::npos ? close : close - pos_);
    for (const TypeName &k : kTypes) {
      if (close != std::string::npos && name == k.name) {
        *type = k.type;
        pos_ = close + 1;
        return true;
      }
    }
    fail(at, "type (" + name.substr(0, 32) +
                 ") is not one of int, uint, int64, boolean, string, double, float, fraction");
    return false;
  }

  /* A token, or a quoted string ("\c" is c; no octal escapes, no bytes outside ASCII). */
  bool read_value(std::string *value, bool *quoted) {
    *quoted = eat('"');
    if (!*quoted) {
      while (pos_ < t_.size() && is_token_char(t_[pos_])) *value += t_[pos_++];
      return true;
    }
    while (pos_ < t_.size() && t_[pos_] != '"') {
      if (t_[pos_] == '\\') {
        if (++pos_ == t_.size() || g_ascii_isdigit(t_[pos_]))
          return fail(pos_, "unsupported escape in a quoted string"), false;
      }
      *value += t_[pos_++];
    }
    if (!eat('"')) return fail(pos_, "unterminated quoted string"), false;
    return true;
  }

  bool field(const std::string &key) {
    Type type;
    if (!read_type(&type)) return false;
    skip_spaces();
    const size_t at = pos_;
    std::string v;
    bool quoted = false;
    if (!read_value(&v, &quoted)) return false;
    if (v.empty() && !quoted) return fail(at, "a value is expected for " + key), false;
    if (quoted && type != Type::String && type != Type::Untyped)
      return fail(at, "a quoted value for a non-string field " + key), false;
    if (!quoted && type == Type::Untyped) type = infer(v);
    if (quoted) type = Type::String;
    const char *k = key.c_str();
    int64_t i = 0;
    double r = 0;
    gboolean b = FALSE;
    int n = 0, d = 1;
    switch (type) {
      case Type::Int:
        if (!to_integer(v, INT_MIN, INT_MAX, &i)) break;
        gst_structure_set(structure_, k, G_TYPE_INT, int(i), nullptr);
        return true;
      case Type::UInt:
        if (!to_integer(v, 0, UINT_MAX, &i)) break;
        gst_structure_set(structure_, k, G_TYPE_UINT, guint(i), nullptr);
        return true;
      case Type::Int64:
        if (!to_integer(v, INT64_MIN, INT64_MAX, &i)) break;
        gst_structure_set(structure_, k, G_TYPE_INT64, gint64(i), nullptr);
        return true;
      case Type::Boolean:
        if (!to_boolean(v, &b)) break;
        gst_structure_set(structure_, k, G_TYPE_BOOLEAN, b, nullptr);
        return true;
      case Type::Double:
        if (!to_real(v, &r)) break;
        gst_structure_set(structure_, k, G_TYPE_DOUBLE, r, nullptr);
        return true;
      case Type::Float:
        if (!to_real(v, &r) || std::fabs(r) > FLT_MAX) break;
        gst_structure_set(structure_, k, G_TYPE_FLOAT, float(r), nullptr);
        return true;
      case Type::Fraction:
        if (!to_fraction(v, &n, &d)) break;
        gst_structure_set(structure_, k, GST_TYPE_FRACTION, n, d, nullptr);
        return true;
      case Type::String:
      case Type::Untyped:
        gst_structure_set(structure_, k, G_TYPE_STRING, v.c_str(), nullptr);
        return true;
    }
    return fail(at, "value of " + key + " out of range or not of its type"), false;
  }

  static Type infer(const std::string &v) {
    int64_t i;
    double r;
    int n, d;
    gboolean b;
    if (to_integer(v, INT_MIN, INT_MAX, &i)) return Type::Int;
    if (to_real(v, &r)) return Type::Double;
    if (to_fraction(v, &n, &d)) return Type::Fraction;
    if (to_boolean(v, &b)) return Type::Boolean;
    return Type::String;
  }

  const std::string &t_;
  std::string *why_;
  size_t pos_ = 0;
  GstStructure *structure_ = nullptr;
};

}  // namespace

CapsPtr parse_caps_text(const std::string &text, std::string *why) {
  return Parser(text, why).parse();
}

}  // namespace laser3d::rtp
