# Elements that need OpenCV or Eigen directly.
foreach plugin : ['laserscene', 'polarmap', 'triangulate', 'linescan', 'profileplot', 'multiviewstereo']
  if get_option('plugins').contains(plugin) and import('fs').exists(plugin / 'meson.build')
    subdir(plugin)
  endif
endforeach
