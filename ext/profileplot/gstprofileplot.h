// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* profileplot: renders laser profiles and point clouds to video (the host's live graph, 002's
 * "makegraph"): pipe cross-section with the fit, polar profile, line profile. */
#pragma once

#include <gst/base/gstbasetransform.h>
#include <gst/gst.h>

G_BEGIN_DECLS

#define GST_TYPE_PROFILE_PLOT (gst_profile_plot_get_type())
G_DECLARE_FINAL_TYPE(GstProfilePlot, gst_profile_plot, GST, PROFILE_PLOT, GstBaseTransform)

GST_ELEMENT_REGISTER_DECLARE(profileplot);

G_END_DECLS
