#include "gst_util.h"

namespace laser3d {

std::string describe_caps_refusal(const char *what, const GstCaps *got, const GstCaps *accepted) {
  GCharPtr got_text(got ? gst_caps_to_string(got) : g_strdup("(none)"));
  GCharPtr accepted_text(accepted ? gst_caps_to_string(accepted) : g_strdup("(none)"));
  return std::string(what) + ": got " + got_text.get() + "; accepted: " + accepted_text.get();
}

}  // namespace laser3d
