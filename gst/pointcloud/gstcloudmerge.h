// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* cloudmerge: point clouds of several cameras (one per request pad) -> one cloud per time step,
 * without duplicates where the cameras see the same surface (000 shortage 2: occlusion). */
#pragma once

#include <gst/base/gstaggregator.h>
#include <gst/gst.h>

G_BEGIN_DECLS

#define GST_TYPE_CLOUD_MERGE (gst_cloud_merge_get_type())
G_DECLARE_FINAL_TYPE(GstCloudMerge, gst_cloud_merge, GST, CLOUD_MERGE, GstAggregator)

GST_ELEMENT_REGISTER_DECLARE(cloudmerge);

G_END_DECLS
