/* gst-laser3d: the scene parameters as GstStructure fields: laserscenesrc's per-frame
 * `laserscene-truth` element message and its Laser3dSceneTruthMeta (fields documented in
 * docs/elements/laserscenesrc.md), and back, so that another element's test can rebuild the
 * exact scene of a frame (simulation/scene.h).
 */
#pragma once

#include <gst/gst.h>

#include <laser3d/simulation/scene.h>

namespace laser3d {

/* All parameters as fields of `s`. */
void scene_params_to_structure(const SceneParams &params, GstStructure *s);
/* Throws std::invalid_argument naming a missing or malformed field. */
SceneParams scene_params_from_structure(const GstStructure *s);

}  // namespace laser3d
