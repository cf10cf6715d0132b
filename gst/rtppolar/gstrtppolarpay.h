// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* rtppolarpay: laser profiles and point clouds -> X-LASER3D RTP packets (docs/rtp-payload.md). */
#pragma once

#include <gst/gst.h>
#include <gst/rtp/gstrtpbasepayload.h>

G_BEGIN_DECLS

#define GST_TYPE_RTP_POLAR_PAY (gst_rtp_polar_pay_get_type())
G_DECLARE_FINAL_TYPE(GstRtpPolarPay, gst_rtp_polar_pay, GST, RTP_POLAR_PAY, GstRTPBasePayload)

GST_ELEMENT_REGISTER_DECLARE(rtppolarpay);

G_END_DECLS
