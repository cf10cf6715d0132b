# The one shared library every element and tool links: media types, metas, camera model,
# calibration files, scene model and geometry. Nothing in it is written twice elsewhere.
laser3d_sources = files(
  'calib_file.cpp',
  'camera_model.cpp',
  'cone_model.cpp',
  'gst_util.cpp',
  'media.cpp',
  'meta.cpp',
  'ply.cpp',
)

laser3d_headers = files(
  'calib_file.h',
  'camera_model.h',
  'cone_model.h',
  'gst_util.h',
  'media.h',
  'meta.h',
  'ply.h',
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
