# The line-laser scanner of 000: linetriangulate and its private kernels.
linescan_kernels = static_library('linescan-kernels',
  'line_lut.cpp',
  include_directories : [config_inc],
  dependencies : [laser3d_geometry_dep],
  pic : true,
)
linescan_kernels_dep = declare_dependency(
  link_with : linescan_kernels,
  include_directories : include_directories('.'),
  dependencies : [laser3d_geometry_dep],
)

linescan_plugin = shared_library('gstlaser3dlinescan',
  'plugin.cpp',
  'gstlinetriangulate.cpp',
  cpp_args : ['-DHAVE_CONFIG_H'],
  include_directories : [config_inc],
  dependencies : [linescan_kernels_dep, laser3d_gst_dep, laser3d_calibration_dep, gstbase_dep],
  install : true,
  install_dir : plugins_install_dir,
)
plugin_dirs += meson.current_build_dir()
plugin_targets += linescan_plugin
