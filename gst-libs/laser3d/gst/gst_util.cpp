#include "gst_util.h"

namespace laser3d {

std::string describe_caps_refusal(const char *what, const GstCaps *got, const GstCaps *accepted) {
  GCharPtr got_text(got ? gst_caps_to_string(got) : g_strdup("(none)"));
  GCharPtr accepted_text(accepted ? gst_caps_to_string(accepted) : g_strdup("(none)"));
  return std::string(what) + ": got " + got_text.get() + "; accepted: " + accepted_text.get();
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
