# Elements that need only GStreamer (and the laser3d library).
foreach plugin : ['rtppolar', 'pointcloud']
  if get_option('plugins').contains(plugin) and import('fs').exists(plugin / 'meson.build')
    subdir(plugin)
  endif
endforeach
