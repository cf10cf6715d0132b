# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# Elements that need OpenCV or Eigen directly.
foreach plugin : ['laserpeak', 'laserscene', 'polarmap', 'triangulate', 'linescan', 'profileplot', 'multiviewstereo', 'pipereport']
  if get_option(plugin).allowed()
    subdir(plugin)
    # A plugin whose optional dependency is missing (auto) returns before defining its target.
    if is_variable(plugin + '_plugin')
      enabled_plugins += plugin
    endif
  endif
endforeach
