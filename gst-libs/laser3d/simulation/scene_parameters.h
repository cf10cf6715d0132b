// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* gst-laser3d: the one definition of every scalar scene parameter.
 *
 * Each row names a SceneParams member once: its key (laserscenesrc's property name = the scene
 * file's key = the laserscene-truth structure's field), unit, range, default and a one-sentence
 * blurb. laserscenesrc installs its properties from this table, SceneParams::load_scene_file()
 * reads these keys, scene_params_to_structure() / scene_params_from_structure() write and read
 * these fields and SceneParams::validate() checks these ranges, so that no path can accept a
 * value another refuses. Lists (objects, plane poses), the camera pose and the enums are read by
 * each path on its own (they are not scalars). GStreamer-free: the GParamSpecs are made in the
 * element.
 */
#pragma once

#include "scene.h"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

namespace laser3d {

enum class SceneParameterType { Real, Int, UInt };

struct SceneParameter {
  const char *key;   /* property name = scene-file key = structure field */
  const char *nick;  /* short human name (the GParamSpec nick) */
  const char *unit;  /* "mm", "deg", "mm/s", "px", "DN" or "" (ratios, counts) */
  const char *blurb; /* one sentence, the unit in it */
  double minimum, maximum; /* closed range, the same in every path */
  double fallback;         /* the element's default (SceneParams::defaults may differ per kind) */
  /* laserscenesrc's extra value -1 = "the scene kind's default" (SceneParams::defaults and the
   * element's per-kind rule); never a value of SceneParams itself */
  bool has_automatic;
  SceneParameterType type;
  double *(*real)(SceneParams &);     /* type Real */
  int *(*integer)(SceneParams &);     /* type Int */
  uint32_t *(*uinteger)(SceneParams &); /* type UInt */

  double get(const SceneParams &p) const;
  /* Stores v (converted to the member's type); no range check. */
  void set(SceneParams &p, double v) const;
  /* The member's address in p and its size (tests check that the rows cover every member). */
  const void *address(SceneParams &p) const;
  size_t size() const;
  /* Whether the member lies inside [object, object + bytes) of p. */
  bool lies_in(SceneParams &p, const void *object, size_t bytes) const;
  bool in_range(double v) const { return v >= minimum && v <= maximum; }
  /* "must be in [lo, hi], got v" when v is out of range (or not an integer for Int/UInt). */
  std::optional<std::string> refusal(double v) const;
};

const SceneParameter *scene_parameters_begin();
const SceneParameter *scene_parameters_end();
size_t scene_parameter_count();
/* nullptr when `key` is not a table row */
const SceneParameter *find_scene_parameter(const std::string &key);

/* The rows as a range: for (const SceneParameter &row : scene_parameter_rows()) */
struct SceneParameterRows {
  const SceneParameter *begin() const { return scene_parameters_begin(); }
  const SceneParameter *end() const { return scene_parameters_end(); }
};
inline SceneParameterRows scene_parameter_rows() { return {}; }

}  // namespace laser3d
