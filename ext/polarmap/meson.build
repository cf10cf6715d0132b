# polarmap: the element, and its kernels as a static library that the unit test and the
# benchmark link (polarmap_kernels_dep). polar_kernels.cpp depends on the C++ standard library
# only, so it also cross-compiles alone (docs/elements/polarmap.md, "aarch64").
polarmap_kernels_lib = static_library('polarmap-kernels',
  'polar_kernels.cpp',
  'polar_lut.cpp',
  include_directories : [config_inc],
  dependencies : [laser3d_geometry_dep, thread_dep],
  pic : true,
)
polarmap_kernels_dep = declare_dependency(
  link_with : polarmap_kernels_lib,
  include_directories : include_directories('.'),
  dependencies : [laser3d_geometry_dep, thread_dep],
)

polarmap_plugin = shared_library('gstpolarmap',
  'plugin.cpp',
  'gstpolarmap.cpp',
  cpp_args : ['-DHAVE_CONFIG_H'],
  include_directories : [config_inc],
  dependencies : [polarmap_kernels_dep, laser3d_gst_dep, laser3d_calibration_dep, gstbase_dep, gstvideo_dep],
  install : true,
  install_dir : plugins_install_dir,
)
plugin_dirs += meson.current_build_dir()
plugin_targets += polarmap_plugin
