// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* rigscenesrc: one camera of the synthetic five-camera rig of 001 (laser3d/simulation/
 * rig_scene.h), rendered at the buffer's time on the pipeline clock, free-running or triggered
 * for a commanded instant, with the exact depth of every pixel as truth. */
#pragma once

#include <gst/base/gstpushsrc.h>
#include <gst/gst.h>

G_BEGIN_DECLS

#define GST_TYPE_RIG_SCENE_SRC (gst_rig_scene_src_get_type())
G_DECLARE_FINAL_TYPE(GstRigSceneSrc, gst_rig_scene_src, GST, RIG_SCENE_SRC, GstPushSrc)

GST_ELEMENT_REGISTER_DECLARE(rigscenesrc);

G_END_DECLS
