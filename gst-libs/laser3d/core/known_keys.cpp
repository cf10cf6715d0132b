// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
#include "known_keys.h"

#include <algorithm>
#include <numeric>

namespace laser3d {

size_t edit_distance(const std::string &a, const std::string &b) {
  /* one row of the dynamic-programming table: row[j] = distance(a[0..i), b[0..j)) */
  std::vector<size_t> row(b.size() + 1);
  std::iota(row.begin(), row.end(), size_t(0));
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

std::string nearest_known_key(const std::string &key, const std::vector<std::string> &known) {
  std::string best;
  size_t best_distance = 0;
  for (const std::string &k : known) {
    const size_t d = edit_distance(key, k);
    if (best.empty() || d < best_distance) {
      best = k;
      best_distance = d;
    }
  }
  return best;
}

std::string unknown_key_message(const std::string &key, const std::vector<std::string> &known) {
  const std::string nearest = nearest_known_key(key, known);
  return nearest.empty() ? "unknown key" : "unknown key (nearest known key: '" + nearest + "')";
}

}  // namespace laser3d
