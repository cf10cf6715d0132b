#include "meta.h"

#include <cmath>

namespace laser3d {

void register_metas() {
  static gsize once = 0;
  if (g_once_init_enter(&once)) {
    /* No tags: the metas describe the data, not a property of it, so every transform that
     * copies metas keeps them. */
    static const gchar *no_tags[] = {nullptr};
    for (const char *name : {kPolarValidMeta, kPipeFitMeta, kSceneTruthMeta, kScanPositionMeta})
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
