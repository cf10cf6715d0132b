// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: the message for a key a file format does not know.
 *
 * Every reader refuses unknown keys (a misspelt `axis_tilt_phi` must not silently leave the tilt
 * at its default): the message names the nearest known key by edit distance, e.g.
 *   sensor.yaml: key 'axis_tilt_phi': unknown key (nearest known key: 'axis_tilt_phi_deg')
 */
#pragma once

#include <string>
#include <vector>

namespace laser3d {

/* Levenshtein distance (insertions, deletions, substitutions; each costs 1). */
size_t edit_distance(const std::string &a, const std::string &b);

/* The known key nearest to `key` (the first of equals in `known`'s order); "" if none. */
std::string nearest_known_key(const std::string &key, const std::vector<std::string> &known);

/* "unknown key (nearest known key: 'k')", or "unknown key" when `known` is empty. */
std::string unknown_key_message(const std::string &key, const std::vector<std::string> &known);

}  // namespace laser3d
