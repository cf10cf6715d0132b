// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* heightmap: point clouds of a scan -> a 16-bit range image (GRAY16) on a regular grid. */
#pragma once

#include <gst/gst.h>

G_BEGIN_DECLS

#define GST_TYPE_HEIGHT_MAP (gst_height_map_get_type())
G_DECLARE_FINAL_TYPE(GstHeightMap, gst_height_map, GST, HEIGHT_MAP, GstElement)

GST_ELEMENT_REGISTER_DECLARE(heightmap);

G_END_DECLS
