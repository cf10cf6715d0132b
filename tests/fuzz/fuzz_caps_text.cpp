// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* libFuzzer target: the receivers' caps grammar (gst/rtppolar/caps_text.h) alone, on caps
 * strings from the grammar of caps_grammar.h (option byte bit 0 clear) or on the raw bytes.
 *
 * Invariants (abort = finding): an accepted string gives one fixed structure named after one of
 * our media types whose fields are all of the whitelisted scalar types, and GStreamer's own
 * serialisation of it reads back, through the same grammar, to equal caps. */
#include "caps_grammar.h"
#include "caps_text.h"
#include "fuzz_common.h"

#include <laser3d/gst/media.h>

#include <string>

using namespace laser3d;

extern "C" int LLVMFuzzerInitialize(int *, char ***) {
  laser3d::fuzz::init_gstreamer();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  if (size < 1) return 0;
  const std::string text = data[0] & 1
                               ? std::string(reinterpret_cast<const char *>(data + 1), size - 1)
                               : laser3d::fuzz::CapsGrammar(data + 1, size - 1).caps();
  CapsPtr caps = rtp::parse_caps_text(text);
  if (!caps) return 0;
  if (gst_caps_get_size(caps.get()) != 1 || !gst_caps_is_fixed(caps.get()))
    laser3d::fuzz::fail("accepted caps are not one fixed structure");
  const GstStructure *s = gst_caps_get_structure(caps.get(), 0);
  if (!gst_structure_has_name(s, kProfileMediaType) && !gst_structure_has_name(s, kCloudMediaType))
    laser3d::fuzz::fail("accepted caps of another media type");
  for (int i = 0; i < gst_structure_n_fields(s); ++i) {
    const GType t = G_VALUE_TYPE(gst_structure_get_value(s, gst_structure_nth_field_name(s, i)));
    if (t != G_TYPE_INT && t != G_TYPE_UINT && t != G_TYPE_INT64 && t != G_TYPE_BOOLEAN &&
        t != G_TYPE_STRING && t != G_TYPE_DOUBLE && t != G_TYPE_FLOAT && t != GST_TYPE_FRACTION)
      laser3d::fuzz::fail("accepted a field of a type outside the whitelist");
  }
  GCharPtr serialised(gst_caps_to_string(caps.get()));
  std::string why;
  CapsPtr back = rtp::parse_caps_text(serialised.get(), &why);
  if (!back) {
    std::fprintf(stderr, "%s\n-> %s\n", serialised.get(), why.c_str());
    laser3d::fuzz::fail("GStreamer's serialisation of accepted caps is refused");
  }
  if (!gst_caps_is_equal(back.get(), caps.get()))
    laser3d::fuzz::fail("caps changed through serialisation");
  return 0;
}
