// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* polarmap: one fused undistortion + rectification + polar-unwrap LUT (002 III.B, chapter 4),
 * luma read in place from GRAY8, GRAY16_LE, YUY2, UYVY, I420 and NV12. */
#pragma once

#include <gst/gst.h>
#include <gst/video/gstvideofilter.h>

G_BEGIN_DECLS

#define GST_TYPE_POLAR_MAP (gst_polar_map_get_type())
G_DECLARE_FINAL_TYPE(GstPolarMap, gst_polar_map, GST, POLAR_MAP, GstVideoFilter)

GST_ELEMENT_REGISTER_DECLARE(polarmap);

G_END_DECLS
