// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* The caps strings that travel in-band and in the SDP are parsed here, not by
 * gst_caps_from_string: GStreamer's parser accepts any registered type, including nested
 * GstCaps/GstStructure values inside quoted strings, and 1.22 leaks on some malformed ones (one
 * 170-byte packet leaked ~224 B). A sender's media caps are one fixed structure of scalar
 * fields, so that is all this grammar has (docs/rtp-payload.md, "Caps strings"):
 *
 *   caps   := name { "," " "* field }
 *   name   := "application/x-laser-profile" | "application/x-point-cloud"
 *   field  := key " "* "=" " "* [ "(" type ")" ] value " "*
 *   key    := [A-Za-z][A-Za-z0-9_+./:-]*          (at most kMaxCapsFields, no repeats)
 *   type   := int | uint | int64 | boolean | string | double | float | fraction
 *   value  := decimal integer | decimal float | n/d | true|false|yes|no | token | "quoted"
 *
 * An untyped value is read as int, then double, fraction, boolean, string (GStreamer's order).
 * Printable ASCII only; every number is range-checked for its type and must be finite. */
#pragma once

#include <laser3d/gst/gst_util.h>

#include <string>

namespace laser3d::rtp {

inline constexpr size_t kMaxCapsFields = 64;

/* The caps, or nullptr and *why naming the first offending byte offset and the reason. */
CapsPtr parse_caps_text(const std::string &text, std::string *why = nullptr);

}  // namespace laser3d::rtp
