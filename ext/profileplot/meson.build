# profileplot: renders profiles and point clouds to video with OpenCV drawing.
profileplot_plugin = shared_library('gstprofileplot',
  'plugin.cpp',
  'gstprofileplot.cpp',
  'plot_render.cpp',
  cpp_args : ['-DHAVE_CONFIG_H'],
  include_directories : [config_inc],
  dependencies : [laser3d_gst_dep, gstbase_dep, gstvideo_dep, opencv_dep],
  install : true,
  install_dir : plugins_install_dir,
)
plugin_dirs += meson.current_build_dir()
plugin_targets += profileplot_plugin
