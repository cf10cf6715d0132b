// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* rtppolardepay: X-LASER3D RTP packets -> laser profiles and point clouds, loss-aware and
 * hostile-input-safe (docs/rtp-payload.md). */
#pragma once

#include <gst/gst.h>
#include <gst/rtp/gstrtpbasedepayload.h>

G_BEGIN_DECLS

#define GST_TYPE_RTP_POLAR_DEPAY (gst_rtp_polar_depay_get_type())
G_DECLARE_FINAL_TYPE(GstRtpPolarDepay, gst_rtp_polar_depay, GST, RTP_POLAR_DEPAY,
                     GstRTPBaseDepayload)

GST_ELEMENT_REGISTER_DECLARE(rtppolardepay);

G_END_DECLS
