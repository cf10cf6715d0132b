// SPDX-License-Identifier: LGPL-2.1-or-later
/* multiviewstereo: timestamp-paired multi-baseline plane sweep over N synchronised views of a
 * calibrated rig (001 eq. 7-9) -> depth map (GRAY16_LE) + organized point cloud. */
#pragma once

#include <gst/base/gstaggregator.h>
#include <gst/gst.h>

G_BEGIN_DECLS

#define GST_TYPE_MULTIVIEW_STEREO_PAD (gst_multiview_stereo_pad_get_type())
G_DECLARE_FINAL_TYPE(GstMultiviewStereoPad, gst_multiview_stereo_pad, GST, MULTIVIEW_STEREO_PAD, GstAggregatorPad)

#define GST_TYPE_MULTIVIEW_STEREO (gst_multiview_stereo_get_type())
G_DECLARE_FINAL_TYPE(GstMultiviewStereo, gst_multiview_stereo, GST, MULTIVIEW_STEREO, GstAggregator)

GST_ELEMENT_REGISTER_DECLARE(multiviewstereo);

G_END_DECLS
