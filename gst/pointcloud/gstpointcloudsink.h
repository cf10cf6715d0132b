// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* pointcloudsink: accumulates point clouds (or profiles, as CSV) and writes PLY/XYZ/CSV files
 * atomically at EOS, on stop and in periodic snapshots. */
#pragma once

#include <gst/base/gstbasesink.h>
#include <gst/gst.h>

G_BEGIN_DECLS

#define GST_TYPE_POINT_CLOUD_SINK (gst_point_cloud_sink_get_type())
G_DECLARE_FINAL_TYPE(GstPointCloudSink, gst_point_cloud_sink, GST, POINT_CLOUD_SINK, GstBaseSink)

GST_ELEMENT_REGISTER_DECLARE(pointcloudsink);

G_END_DECLS
