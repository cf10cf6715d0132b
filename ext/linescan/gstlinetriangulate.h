// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* linetriangulate: laser profiles of a line-laser scanner -> metric point clouds in the scan
 * frame (000 eq. 1-4 polynomial model, or camera + laser plane). */
#pragma once

#include <gst/base/gstbasetransform.h>
#include <gst/gst.h>

G_BEGIN_DECLS

#define GST_TYPE_LINE_TRIANGULATE (gst_line_triangulate_get_type())
G_DECLARE_FINAL_TYPE(GstLineTriangulate, gst_line_triangulate, GST, LINE_TRIANGULATE,
                     GstBaseTransform)

GST_ELEMENT_REGISTER_DECLARE(linetriangulate);

G_END_DECLS
