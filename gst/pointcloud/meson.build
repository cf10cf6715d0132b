pointcloud_plugin = shared_library('gstlaser3dcloud',
  'plugin.cpp',
  'gstpointcloudsink.cpp',
  'gstheightmap.cpp',
  'gstcloudmerge.cpp',
  cpp_args : ['-DHAVE_CONFIG_H'],
  include_directories : [config_inc],
  dependencies : [laser3d_gst_dep, laser3d_calibration_dep, gstbase_dep],
  install : true,
  install_dir : plugins_install_dir,
)
plugin_dirs += meson.current_build_dir()
plugin_targets += pointcloud_plugin
