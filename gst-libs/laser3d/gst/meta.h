/* gst-laser3d: per-buffer side data that stays inside one process.
 *
 * Everything here is a GstCustomMeta (a named GstStructure, GStreamer >= 1.20), so it is
 * copied with the buffer and printed by debug logs. Nothing here crosses RTP: data that must
 * reach the host is part of the media types (media.h).
 *
 *  - polar valid rows (polarmap -> laserpeak): for each output column the first and last row
 *    whose samples lie inside the source image; the rest hold `outside-value`.
 *  - pipe fit (conetriangulate -> profileplot): the same structure as the `pipe-fit` message.
 *  - scene truth (laserscenesrc -> tests): the exact scene of the frame.
 *  - scan position (an encoder reader -> linetriangulate): the belt position of the frame.
 */
#pragma once

#include <gst/gst.h>

#include <laser3d/core/records.h>

#include <cstdint>
#include <optional>
#include <vector>

namespace laser3d {

inline constexpr const char *kPolarValidMeta = "Laser3dPolarValidMeta";
inline constexpr const char *kPipeFitMeta = "Laser3dPipeFitMeta";
inline constexpr const char *kSceneTruthMeta = "Laser3dSceneTruthMeta";
inline constexpr const char *kScanPositionMeta = "Laser3dScanPositionMeta";

/* Registers the custom metas; idempotent and thread-safe. Call from every plugin_init. */
void register_metas();

/* Adds a custom meta and returns its structure (owned by the meta, writable while the buffer
 * is writable). The structure's name is the meta's name. */
GstStructure *add_structure_meta(GstBuffer *buffer, const char *meta_name);
/* The structure of a custom meta, or nullptr. Borrowed: valid while the buffer lives. */
const GstStructure *find_structure_meta(GstBuffer *buffer, const char *meta_name);

/* Shares `ranges` (one ColumnRange per column, an immutable GBytes) with the buffer. */
void attach_polar_valid_ranges(GstBuffer *buffer, GBytes *ranges);
/* Borrowed GBytes of ColumnRange, or nullptr when the buffer carries none. */
GBytes *find_polar_valid_ranges(GstBuffer *buffer);
GBytes *make_column_ranges(const std::vector<ColumnRange> &ranges);

/* Encoder positions: upstream (an encoder-reading source or an application) attaches the belt
 * position of each frame as a GstCustomMeta named "Laser3dScanPositionMeta" whose structure
 * holds `position-mm` (double, mm, any zero). linetriangulate position-source=meta uses
 * position - position of the first buffer as the travel. */
void attach_scan_position(GstBuffer *buffer, double position_mm);
std::optional<double> find_scan_position(GstBuffer *buffer);

}  // namespace laser3d
