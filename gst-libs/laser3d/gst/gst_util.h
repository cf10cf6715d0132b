// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: small C++ helpers for writing GStreamer elements.
 *
 * - Owned<T>: unique_ptr for GStreamer/GLib reference-counted objects.
 * - construct_member/destroy_member: the GObject instance struct is allocated by GLib, so C++
 *   members with constructors are placement-constructed in instance_init and destroyed in
 *   finalize (one place instead of ad hoc new/delete in every element).
 * - LASER3D_POST_CALIBRATION_ERROR: a CalibrationError becomes one GST_ELEMENT_ERROR naming
 *   the file and the key.
 * - LASER3D_DEFINE_ENUM_TYPE: the GType of an enum property, registered once.
 */
#pragma once

#include <gst/gst.h>

#include <laser3d/core/calib_error.h>

#include <memory>
#include <new>
#include <string>
#include <utility>
#include <vector>

namespace laser3d {

struct GstObjectUnref {
  void operator()(gpointer p) const {
    if (p) gst_object_unref(p);
  }
};
struct GstMiniObjectUnref {
  void operator()(gpointer p) const {
    if (p) gst_mini_object_unref(GST_MINI_OBJECT_CAST(p));
  }
};
struct GstStructureFree {
  void operator()(GstStructure *s) const {
    if (s) gst_structure_free(s);
  }
};
struct GFreeDeleter {
  void operator()(gpointer p) const { g_free(p); }
};

using CapsPtr = std::unique_ptr<GstCaps, GstMiniObjectUnref>;
using BufferPtr = std::unique_ptr<GstBuffer, GstMiniObjectUnref>;
using MessagePtr = std::unique_ptr<GstMessage, GstMiniObjectUnref>;
using StructurePtr = std::unique_ptr<GstStructure, GstStructureFree>;
template <class T>
using ObjectPtr = std::unique_ptr<T, GstObjectUnref>;
using GCharPtr = std::unique_ptr<gchar, GFreeDeleter>;

template <class T, class... Args>
void construct_member(T *where, Args &&...args) {
  ::new (static_cast<void *>(where)) T(std::forward<Args>(args)...);
}
template <class T>
void destroy_member(T *where) {
  where->~T();
}

/* Property flags in C++ need a cast (GParamFlags is an enum). */
constexpr GParamFlags kParamReadWrite =
    GParamFlags(G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS);
constexpr GParamFlags kParamReadWriteReady =
    GParamFlags(G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY);
constexpr GParamFlags kParamReadWritePlaying =
    GParamFlags(G_PARAM_READWRITE | G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING);
constexpr GParamFlags kParamReadable = GParamFlags(G_PARAM_READABLE | G_PARAM_STATIC_STRINGS);

/* Copies a string property value out of a GValue ("" for NULL). */
inline std::string string_from_value(const GValue *value) {
  const gchar *s = g_value_get_string(value);
  return s ? std::string(s) : std::string();
}

/* A caps-negotiation failure message naming what is accepted, for GST_ELEMENT_ERROR or logs:
 * "<what>: got <caps>; accepted: <template caps>". */
std::string describe_caps_refusal(const char *what, const GstCaps *got, const GstCaps *accepted);

/* The synthetic video sources' (laserscenesrc, rigscenesrc) caps fixation: 640x480 GRAY8 at
 * `fps`, square pixels; the caller hands the result to its parent class's fixate. */
GstCaps *fixate_synthetic_video_caps(GstCaps *caps, int fps);
/* A source's negotiation failure as one error naming what downstream wants and what the
 * source's template accepts ("<element>: downstream accepts none of the output formats"). */
void post_source_negotiation_error(GstElement *source, GstPad *srcpad, const char *element);

/* Exact accept-caps answers that still fail with a clear message. An element's refusal function
 * returns "" for sink caps its set_caps takes, otherwise the one-line reason (naming what is
 * accepted); it must have no side effect, because it also answers ACCEPT_CAPS queries
 * (autoplugging and renegotiation ask them freely). The pad refuses a CAPS event whose
 * accept-caps answer is no before the element sees it; the probe that watch_caps_refusals()
 * adds on the sink pad runs first, and posts the reason as a CORE/NEGOTIATION error, so the
 * stream still stops with "not-negotiated", now with the reason on the bus. */
using CapsRefusalFn = std::string (*)(GstElement *element, GstCaps *caps);
void watch_caps_refusals(GstPad *sinkpad, CapsRefusalFn refusal);
/* What the probe does with a refusal, for a refusal found later (in set_caps): `why` as one
 * CORE/NEGOTIATION error, once for these caps on this pad however often they are sent again;
 * an empty `why` (accepted) forgets the caps refused last. */
void post_caps_refusal(GstElement *element, GstPad *sinkpad, GstCaps *caps, const std::string &why);

/* A GstStructure field holding a GstValueArray of doubles (element messages, truth structures:
 * gst_structure_to_string prints it as < 1, 2, 3 >, readable from any language binding). */
void set_structure_doubles(GstStructure *s, const char *field, const double *values, size_t count);
/* Reads such a field; false when it is missing, not an array, or holds a non-double. */
bool get_structure_doubles(const GstStructure *s, const char *field, std::vector<double> *out);

/* Runs fn() and turns any std::exception into `false` plus the message. For code paths called
 * from C (vfuncs) that must not let exceptions escape. */
template <class Fn>
bool catch_all(Fn &&fn, std::string *error) {
  try {
    fn();
    return true;
  } catch (const std::exception &e) {
    if (error) *error = e.what();
    return false;
  }
}

}  // namespace laser3d

/* GST_ELEMENT_ERROR for a CalibrationError: RESOURCE/NOT_FOUND for a missing file,
 * RESOURCE/SETTINGS otherwise; the one-line text names the file and the key. */
#define LASER3D_POST_CALIBRATION_ERROR(element, err)                                          \
  G_STMT_START {                                                                             \
    const laser3d::CalibrationError &laser3d_err_ = (err);                                    \
    if (laser3d_err_.kind() == laser3d::CalibrationError::Kind::FileNotFound) {               \
      GST_ELEMENT_ERROR(element, RESOURCE, NOT_FOUND, ("%s", laser3d_err_.what()),            \
                        ("file '%s'", laser3d_err_.file().c_str()));                          \
    } else {                                                                                  \
      GST_ELEMENT_ERROR(element, RESOURCE, SETTINGS, ("%s", laser3d_err_.what()),             \
                        ("file '%s', key '%s'", laser3d_err_.file().c_str(),                 \
                         laser3d_err_.key().c_str()));                                        \
    }                                                                                         \
  }                                                                                           \
  G_STMT_END

/* A GEnumValue table registered once as a GType (thread-safe), for enum properties:
 *   LASER3D_DEFINE_ENUM_TYPE(my_mode_get_type, "GstMyElementMode",
 *                            {int(Mode::A), "Description of a", "a"}, ...)
 * defines `static GType my_mode_get_type()`. */
#define LASER3D_DEFINE_ENUM_TYPE(func, name, ...)                                   \
  static GType func() {                                                             \
    static GType type = 0;                                                          \
    static const GEnumValue values[] = {__VA_ARGS__, {0, nullptr, nullptr}};        \
    if (g_once_init_enter(&type)) g_once_init_leave(&type, g_enum_register_static(name, values)); \
    return type;                                                                    \
  }
