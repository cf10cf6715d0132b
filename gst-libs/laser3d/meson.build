# The one shared library every element and tool links: media types, metas, camera model,
# calibration files, scene model and geometry. Nothing in it is written twice elsewhere.
# Two layers, so a plugin that needs only the media types (rtppolar, and the fuzz build that
# compiles it with clang) does not build the sensor models:
#  - liblaser3d: media types, metas, camera model, calibration files, PLY (GStreamer, OpenCV core);
#  - liblaser3d-models: cone and line sensor models, pipe fit, design calculator, calibrations,
#    synthetic scenes (Eigen, OpenCV calib3d/imgproc), on top of liblaser3d.
laser3d_core_sources = files(
  'calib_file.cpp',
  'camera_model.cpp',
  'gst_util.cpp',
  'media.cpp',
  'meta.cpp',
  'ply.cpp',
  'rig_model.cpp',
)
laser3d_model_sources = files(
  'calibration.cpp',
  'cone_design.cpp',
  'cone_model.cpp',
  'line_calibration.cpp',
  'line_models.cpp',
  'pipe_fit.cpp',
  'rig_calibration.cpp',
  'rig_scene.cpp',
  'scene.cpp',
  'scene_params.cpp',
  'stereo_design.cpp',
)

laser3d_headers = files(
  'calib_file.h',
  'calibration.h',
  'camera_model.h',
  'cone_design.h',
  'cone_model.h',
  'gst_util.h',
  'line_calibration.h',
  'line_models.h',
  'media.h',
  'meta.h',
  'pipe_fit.h',
  'ply.h',
  'records.h',
  'rig_calibration.h',
  'rig_model.h',
  'rig_scene.h',
  'scene.h',
  'stereo_design.h',
)

laser3d_core_lib = shared_library('laser3d',
  laser3d_core_sources,
  cpp_args : ['-DG_LOG_DOMAIN="laser3d"'],
  include_directories : [config_inc, include_directories('..')],
  dependencies : [gst_dep, gstbase_dep, gstvideo_dep, opencv_dep, eigen_dep, thread_dep],
  version : meson.project_version(),
  soversion : '0',
  install : true,
)
laser3d_core_dep = declare_dependency(
  link_with : laser3d_core_lib,
  include_directories : include_directories('..'),
  dependencies : [gst_dep, gstbase_dep, gstvideo_dep, opencv_dep, eigen_dep, thread_dep],
)

laser3d_models_lib = shared_library('laser3d-models',
  laser3d_model_sources,
  cpp_args : ['-DG_LOG_DOMAIN="laser3d"'],
  include_directories : [config_inc, include_directories('..')],
  dependencies : [laser3d_core_dep],
  version : meson.project_version(),
  soversion : '0',
  install : true,
)
install_headers(laser3d_headers, subdir : 'laser3d')

# Everything (what elements, tools and tests use unless they need only the core).
laser3d_dep = declare_dependency(
  link_with : laser3d_models_lib,
  dependencies : [laser3d_core_dep],
)
