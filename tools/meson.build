# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# command-line tools

# The option parser every tool shares (help, missing values, unknown options, strict numbers).
tool_args = static_library('laser3d-tool-args', 'tool_args.cpp')

# Cone-laser pipe profiler (002): design calculator, calibration tools. The calibration tools
# run the project's own polarmap ! laserpeak chain (found on GST_PLUGIN_PATH at run time).
cone_design_tool = executable('laser3d-cone-design', 'laser3d-cone-design.cpp', 'stereo_design_command.cpp',
  link_with : tool_args,
  dependencies : [laser3d_dep], install : true)
cone_tool_util = static_library('laser3d-cone-tool-util', 'cone_tool_util.cpp',
  dependencies : [laser3d_dep, gstapp_dep, gstvideo_dep])
foreach tool : ['laser3d-calibrate-camera', 'laser3d-mirror-align', 'laser3d-characterize-cone']
  executable(tool, tool + '.cpp', link_with : [cone_tool_util, tool_args],
    dependencies : [laser3d_dep, gstapp_dep, gstvideo_dep, opencv_dep], install : true)
endforeach

# Line-laser conveyor scanner (000): polynomial and laser-plane calibration, bud tops. They run
# the project's laserpeak (found on GST_PLUGIN_PATH at run time) on every frame.
line_tool_util = static_library('laser3d-line-tool-util', 'line_tool_util.cpp',
  link_with : cone_tool_util,
  dependencies : [laser3d_dep, gstapp_dep, gstvideo_dep, opencv_dep])
foreach tool : ['laser3d-calibrate-line-poly', 'laser3d-calibrate-laser-plane',
                 'laser3d-line-board-poses', 'laser3d-bud-tops']
  executable(tool, tool + '.cpp', link_with : [line_tool_util, cone_tool_util, tool_args],
    dependencies : [laser3d_dep, gstapp_dep, gstvideo_dep, opencv_dep], install : true)
endforeach

# The launcher of the streaming scripts: a gst-launch-1.0 that stops without losing recordings
# (SIGINT/SIGTERM -> EOS with a deadline, then a forced stop; one status line).
launcher_tool = executable('laser3d-launch', 'laser3d-launch.cpp', link_with : tool_args,
  dependencies : [gst_dep], install : true)
# Multi-camera rig (001): the synthetic rig's images (what the boards would write).
executable('laser3d-rig-scene', 'laser3d-rig-scene.cpp', link_with : tool_args,
  dependencies : [laser3d_dep, opencv_dep], install : true)
executable('laser3d-depth-view', 'laser3d-depth-view.cpp', link_with : tool_args,
  dependencies : [laser3d_dep, opencv_dep], install : true)
executable('laser3d-calibrate-rig', 'laser3d-calibrate-rig.cpp', link_with : tool_args,
  dependencies : [laser3d_dep, opencv_dep], install : true)
# The rig's capture side (001, issue 10): host and board roles on one network clock.
executable('laser3d-rig', 'laser3d-rig.cpp', 'rig_board.cpp', 'rig_host.cpp', 'rig_net.cpp',
  link_with : tool_args,
  dependencies : [laser3d_dep, gstapp_dep, gstvideo_dep, gstnet_dep, opencv_dep,
                  dependency('gstreamer-rtp-1.0', version : gst_req),
                  dependency('gio-2.0'), dependency('gio-unix-2.0')],
  install : true)
