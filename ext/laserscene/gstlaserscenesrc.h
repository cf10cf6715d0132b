/* laserscenesrc: a synthetic camera rendering laser scenes (cone in a pipe, line over objects on
 * a conveyor, calibration planes) with their exact ground truth (laser3d/simulation/scene.h). */
#pragma once

#include <gst/base/gstpushsrc.h>
#include <gst/gst.h>

G_BEGIN_DECLS

#define GST_TYPE_LASER_SCENE_SRC (gst_laser_scene_src_get_type())
G_DECLARE_FINAL_TYPE(GstLaserSceneSrc, gst_laser_scene_src, GST, LASER_SCENE_SRC, GstPushSrc)

GST_ELEMENT_REGISTER_DECLARE(laserscenesrc);

G_END_DECLS
