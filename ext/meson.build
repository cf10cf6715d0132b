# Elements that need OpenCV or Eigen directly.
foreach plugin : ['laserpeak', 'laserscene', 'polarmap', 'triangulate', 'linescan', 'profileplot']
  if get_option('plugins').contains(plugin) and import('fs').exists(plugin / 'meson.build')
    subdir(plugin)
  endif
endforeach
