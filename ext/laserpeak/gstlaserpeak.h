// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* laserpeak: sub-pixel laser stripe detection (video/x-raw GRAY8/GRAY16_LE ->
 * application/x-laser-profile), one sample per image column, row or polar angle. */
#pragma once

#include <gst/base/gstbasetransform.h>
#include <gst/gst.h>

G_BEGIN_DECLS

#define GST_TYPE_LASER_PEAK (gst_laser_peak_get_type())
G_DECLARE_FINAL_TYPE(GstLaserPeak, gst_laser_peak, GST, LASER_PEAK, GstBaseTransform)

GST_ELEMENT_REGISTER_DECLARE(laserpeak);

G_END_DECLS
