// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "meta.h"

#include <gst/video/video.h>

#include <cmath>

namespace laser3d {

namespace {

gboolean copy_field(GQuark field, const GValue *value, gpointer to) {
  gst_structure_id_set_value(static_cast<GstStructure *>(to), field, value);
  return TRUE;
}

/* The polar valid rows hold for exactly these pixels: kept by a whole-buffer copy (tee, queue,
 * videorate, a copy made writable), dropped by anything else (a scale, a flip or rotation, a
 * crop, a region copy) instead of describing rows that moved. */
gboolean transform_pixel_bound_meta(GstBuffer *transbuf, GstCustomMeta *meta, GstBuffer *,
                                    GQuark type, gpointer data, gpointer) {
  if (!GST_META_TRANSFORM_IS_COPY(type) || static_cast<GstMetaTransformCopy *>(data)->region)
    return FALSE;
  GstCustomMeta *copy = gst_buffer_add_custom_meta(
      transbuf, g_type_name(reinterpret_cast<GstMeta *>(meta)->info->type));
  if (!copy) return FALSE;
  gst_structure_foreach(gst_custom_meta_get_structure(meta), copy_field,
                        gst_custom_meta_get_structure(copy));
  return TRUE;
}

}  // namespace

void register_metas() {
  static gsize once = 0;
  if (g_once_init_enter(&once)) {
    /* The polar valid rows describe pixel positions: tagged as video data tied to the frame's
     * size and orientation, so elements that scale or flip drop them (their transform_meta
     * sees the tags; a transform other than a copy is refused below). The other metas describe
     * the scene or the measurement, not pixels: no tags, every transform that copies metas
     * keeps them. */
    static const gchar *pixel_tags[] = {GST_META_TAG_VIDEO_STR, GST_META_TAG_VIDEO_SIZE_STR,
                                        GST_META_TAG_VIDEO_ORIENTATION_STR, nullptr};
    static const gchar *no_tags[] = {nullptr};
    gst_meta_register_custom(kPolarValidMeta, pixel_tags, transform_pixel_bound_meta, nullptr,
                             nullptr);
    for (const char *name : {kPipeFitMeta, kSceneTruthMeta, kScanPositionMeta})
      gst_meta_register_custom(name, no_tags, nullptr, nullptr, nullptr);
    g_once_init_leave(&once, 1);
  }
}

GstStructure *add_structure_meta(GstBuffer *buffer, const char *meta_name) {
  register_metas();
  GstCustomMeta *meta = gst_buffer_add_custom_meta(buffer, meta_name);
  return meta ? gst_custom_meta_get_structure(meta) : nullptr;
}

const GstStructure *find_structure_meta(GstBuffer *buffer, const char *meta_name) {
  GstCustomMeta *meta = gst_buffer_get_custom_meta(buffer, meta_name);
  return meta ? gst_custom_meta_get_structure(meta) : nullptr;
}

void attach_polar_valid_ranges(GstBuffer *buffer, GBytes *ranges) {
  GstStructure *s = add_structure_meta(buffer, kPolarValidMeta);
  if (s) gst_structure_set(s, "ranges", G_TYPE_BYTES, ranges, nullptr);
}

GBytes *find_polar_valid_ranges(GstBuffer *buffer) {
  const GstStructure *s = find_structure_meta(buffer, kPolarValidMeta);
  if (!s) return nullptr;
  const GValue *v = gst_structure_get_value(s, "ranges");
  return (v && G_VALUE_HOLDS(v, G_TYPE_BYTES)) ? static_cast<GBytes *>(g_value_get_boxed(v))
                                                : nullptr;
}

GBytes *make_column_ranges(const std::vector<ColumnRange> &ranges) {
  return g_bytes_new(ranges.data(), ranges.size() * sizeof(ColumnRange));
}

void attach_scan_position(GstBuffer *buffer, double position_mm) {
  register_metas();
  GstCustomMeta *meta = gst_buffer_add_custom_meta(buffer, kScanPositionMeta);
  if (meta)
    gst_structure_set(gst_custom_meta_get_structure(meta), "position-mm", G_TYPE_DOUBLE,
                      position_mm, nullptr);
}

std::optional<double> find_scan_position(GstBuffer *buffer) {
  register_metas();
  const GstStructure *s = find_structure_meta(buffer, kScanPositionMeta);
  double position = 0;
  if (!s || !gst_structure_get_double(s, "position-mm", &position) || !std::isfinite(position))
    return std::nullopt;
  return position;
}

}  // namespace laser3d
