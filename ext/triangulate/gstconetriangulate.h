// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* conetriangulate: polar cone-laser profiles -> metric points in the camera frame (002 eq. 1-17)
 * plus a robust pipe fit per ring (pipe-fit element message and Laser3dPipeFitMeta). */
#pragma once

#include <gst/base/gstbasetransform.h>
#include <gst/gst.h>

G_BEGIN_DECLS

#define GST_TYPE_CONE_TRIANGULATE (gst_cone_triangulate_get_type())
G_DECLARE_FINAL_TYPE(GstConeTriangulate, gst_cone_triangulate, GST, CONE_TRIANGULATE,
                     GstBaseTransform)

GST_ELEMENT_REGISTER_DECLARE(conetriangulate);

G_END_DECLS
