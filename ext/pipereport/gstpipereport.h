// SPDX-License-Identifier: LGPL-2.1-or-later
// Copyright (C) 2026 The gst-laser3d authors
/* pipereport: collects conetriangulate's rings over a run and writes the inspection report at
 * EOS (CSV per ring, defect list, deviation map, diameter/ovality plot, one HTML page). */
#pragma once

#include <gst/base/gstbasesink.h>
#include <gst/gst.h>

G_BEGIN_DECLS

#define GST_TYPE_PIPE_REPORT (gst_pipe_report_get_type())
G_DECLARE_FINAL_TYPE(GstPipeReport, gst_pipe_report, GST, PIPE_REPORT, GstBaseSink)

GST_ELEMENT_REGISTER_DECLARE(pipereport);

G_END_DECLS
