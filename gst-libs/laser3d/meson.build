# The one shared library every element and tool links: media types, metas, camera model,
# calibration files, scene model and geometry. Nothing in it is written twice elsewhere.
laser3d_sources = files(
  'calib_file.cpp',
  'calibration.cpp',
  'camera_model.cpp',
  'cone_design.cpp',
  'cone_model.cpp',
  'gst_util.cpp',
  'line_calibration.cpp',
  'line_models.cpp',
  'media.cpp',
  'meta.cpp',
  'pipe_fit.cpp',
  'ply.cpp',
  'scene.cpp',
  'scene_params.cpp',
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
  'scene.h',
)

laser3d_lib = shared_library('laser3d',
  laser3d_sources,
  cpp_args : ['-DG_LOG_DOMAIN="laser3d"'],
  include_directories : [config_inc, include_directories('..')],
  dependencies : [gst_dep, gstbase_dep, gstvideo_dep, opencv_dep, eigen_dep, thread_dep],
  version : meson.project_version(),
  soversion : '0',
  install : true,
)
install_headers(laser3d_headers, subdir : 'laser3d')

laser3d_dep = declare_dependency(
  link_with : laser3d_lib,
  include_directories : include_directories('..'),
  dependencies : [gst_dep, gstbase_dep, gstvideo_dep, opencv_dep, eigen_dep, thread_dep],
)
