// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "gst_util.h"

namespace laser3d {

GstCaps *fixate_synthetic_video_caps(GstCaps *caps, int fps) {
  caps = gst_caps_make_writable(caps);
  GstStructure *s = gst_caps_get_structure(caps, 0);
  gst_structure_fixate_field_nearest_int(s, "width", 640);
  gst_structure_fixate_field_nearest_int(s, "height", 480);
  gst_structure_fixate_field_nearest_fraction(s, "framerate", fps, 1);
  gst_structure_fixate_field_string(s, "format", "GRAY8");
  if (gst_structure_has_field(s, "pixel-aspect-ratio"))
    gst_structure_fixate_field_nearest_fraction(s, "pixel-aspect-ratio", 1, 1);
  return caps;
}

void post_source_negotiation_error(GstElement *source, GstPad *srcpad, const char *element) {
  CapsPtr accepted(gst_pad_get_pad_template_caps(srcpad));
  CapsPtr wanted(gst_pad_peer_query_caps(srcpad, nullptr));
  const std::string why = describe_caps_refusal(
      (std::string(element) + ": downstream accepts none of the output formats").c_str(),
      wanted.get(), accepted.get());
  GST_ELEMENT_ERROR(source, CORE, NEGOTIATION, ("%s", why.c_str()), (nullptr));
}

std::string describe_caps_refusal(const char *what, const GstCaps *got, const GstCaps *accepted) {
  GCharPtr got_text(got ? gst_caps_to_string(got) : g_strdup("(none)"));
  GCharPtr accepted_text(accepted ? gst_caps_to_string(accepted) : g_strdup("(none)"));
  return std::string(what) + ": got " + got_text.get() + "; accepted: " + accepted_text.get();
}

void post_caps_refusal(GstElement *element, GstPad *sinkpad, GstCaps *caps, const std::string &why) {
  /* The refused caps stay sticky upstream and come again with every buffer: one error each. */
  static const GQuark refused_quark = g_quark_from_static_string("laser3d-refused-caps");
  auto *refused = static_cast<GstCaps *>(g_object_get_qdata(G_OBJECT(sinkpad), refused_quark));
  if (why.empty()) {
    g_object_set_qdata(G_OBJECT(sinkpad), refused_quark, nullptr);
  } else if (!refused || !gst_caps_is_equal(refused, caps)) {
    g_object_set_qdata_full(G_OBJECT(sinkpad), refused_quark, gst_caps_ref(caps),
                            reinterpret_cast<GDestroyNotify>(gst_mini_object_unref));
    GST_ELEMENT_ERROR(element, CORE, NEGOTIATION, ("%s", why.c_str()),
                      ("caps %" GST_PTR_FORMAT " refused by %s:%s", caps, GST_DEBUG_PAD_NAME(sinkpad)));
  }
}

static GstPadProbeReturn caps_refusal_probe(GstPad *pad, GstPadProbeInfo *info, gpointer data) {
  GstEvent *event = GST_PAD_PROBE_INFO_EVENT(info);
  if (!event || GST_EVENT_TYPE(event) != GST_EVENT_CAPS) return GST_PAD_PROBE_OK;
  GstCaps *caps = nullptr;
  gst_event_parse_caps(event, &caps);
  ObjectPtr<GstElement> element(gst_pad_get_parent_element(pad));
  if (!element || !caps) return GST_PAD_PROBE_OK;
  post_caps_refusal(element.get(), pad, caps, reinterpret_cast<CapsRefusalFn>(data)(element.get(), caps));
  return GST_PAD_PROBE_OK;  // the pad's own accept-caps check refuses the event
}

void watch_caps_refusals(GstPad *sinkpad, CapsRefusalFn refusal) {
  gst_pad_add_probe(sinkpad, GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM, caps_refusal_probe,
                    reinterpret_cast<gpointer>(refusal), nullptr);
}

void set_structure_doubles(GstStructure *s, const char *field, const double *values, size_t count) {
  GValue array = G_VALUE_INIT;
  gst_value_array_init(&array, guint(count));
  for (size_t i = 0; i < count; ++i) {
    GValue v = G_VALUE_INIT;
    g_value_init(&v, G_TYPE_DOUBLE);
    g_value_set_double(&v, values[i]);
    gst_value_array_append_and_take_value(&array, &v);
  }
  gst_structure_take_value(s, field, &array);
}

bool get_structure_doubles(const GstStructure *s, const char *field, std::vector<double> *out) {
  out->clear();
  const GValue *array = gst_structure_get_value(s, field);
  if (!array || !GST_VALUE_HOLDS_ARRAY(array)) return false;
  for (guint i = 0; i < gst_value_array_get_size(array); ++i) {
    const GValue *v = gst_value_array_get_value(array, i);
    if (!G_VALUE_HOLDS_DOUBLE(v)) return false;
    out->push_back(g_value_get_double(v));
  }
  return true;
}

}  // namespace laser3d
