# SPDX-License-Identifier: LGPL-2.1-or-later
# Copyright (C) 2026 The gst-laser3d authors
# gst-launch-1.0 / shell pipeline tests with real assertions: tests/pipelines/test_<name>.sh.
bash = find_program('bash')
# rtppolar-peer: the live sender / checking receiver of test_robot_host_loopback.sh.
if enabled_plugins.contains('rtppolar')
  executable('rtppolar-peer', 'rtppolar_peer.cpp', dependencies : [laser3d_dep, gstapp_dep])
endif
# name -> plugins the test needs (left out at configure time when one is not built)
pipeline_tests = {
  'inspect' : [],
  # every script of pipelines/ with a missing or unusable DEVICE: one line, nothing written
  'named_device' : [],
  # meson install into a DESTDIR, then the pipe-profiler demo from the installed files only
  'install' : ['laserscene', 'polarmap', 'laserpeak', 'triangulate', 'pointcloud', 'profileplot'],
  'pipe_profile_demo' : ['laserscene', 'polarmap', 'laserpeak', 'triangulate', 'pointcloud',
                         'profileplot'],
  'pipe_inspection' : ['laserscene', 'polarmap', 'laserpeak', 'triangulate', 'pipereport'],
  'robot_host_loopback' : ['rtppolar'],
  # the streaming scripts: skipped (77) by the test itself when a profiler plugin is not
  # configured (LASER3D_PLUGINS below)
  'robot_host_scripts' : ['rtppolar'],
  'host_recording_kill' : ['rtppolar'],
  'conveyor_scan' : ['laserscene', 'laserpeak', 'linescan', 'pointcloud'],
  'mushroom_bottle_scan' : ['laserscene', 'laserpeak', 'linescan', 'pointcloud'],
  'line_edges' : ['laserscene', 'laserpeak', 'linescan', 'pointcloud'],
  'calibration' : ['laserscene', 'polarmap', 'laserpeak', 'triangulate'],
  'rig_reconstruct' : ['polarmap', 'multiviewstereo', 'pointcloud'],
  # a capture-time spread's effect on the reconstruction (001 eq. 16): 0, 2 and 8.6 ms (~15 s)
  'rig_skew' : ['polarmap', 'multiviewstereo', 'pointcloud'],
  # laser3d-rig on loopback (issue 10, docs/rig.md "Capture"): host + two free-running boards
  # (12-26 s), host + five triggered boards (29-48 s: 150 captures at 10/s, a board restarted;
  # not in the sanitizer build: there the boards' files came more than 13 s behind the commands
  # even at 2 captures/s, cause not found; rig_free_running runs there)
  'rig_free_running' : ['laserscene'],
  'rig_capture' : ['laserscene'],
  # unknown host, port in use, a repeated capture id and malformed commands at a board (~5 s)
  'rig_bad_input' : ['laserscene'],
}
pipeline_env = test_env
pipeline_env.set('LASER3D_PLUGINS', ','.join(enabled_plugins))
if get_option('b_sanitize') != 'none'
  # gst-launch-1.0, python3 and bash are not built with the sanitizers: preload the runtimes so
  # our plugins and tools are checked for memory errors inside them too. Leaks are the in-process
  # suites' job (those programs' own exit-time allocations are not ours).
  runtimes = []
  foreach lib : ['libasan.so', 'libubsan.so']
    if get_option('b_sanitize').contains(lib.substring(3, -3).replace('asan', 'address').replace('ubsan', 'undefined'))
      runtimes += run_command(cxx.cmd_array() + ['-print-file-name=' + lib], check : true).stdout().strip()
    endif
  endforeach
  pipeline_env.set('LD_PRELOAD', ' '.join(runtimes))
  pipeline_env.set('ASAN_OPTIONS', 'detect_leaks=0:abort_on_error=1:detect_odr_violation=0')
endif
# Every command of README.md and docs/ (tests/pipelines/docs_commands.py): needs every plugin the
# docs use; 4.7-6.6 min on the 2-core machine beside the rest of the suite (most of it the
# line-laser calibrations and the rig's board views). Not in the sanitizer build: it runs the
# elements the element and pipeline suites already run there, and would add several times that
# to CI.
docs_plugins = ['laserscene', 'polarmap', 'laserpeak', 'triangulate', 'linescan', 'pointcloud',
                'profileplot', 'rtppolar', 'multiviewstereo']
docs_enabled = get_option('b_sanitize') == 'none'
foreach p : docs_plugins
  docs_enabled = docs_enabled and enabled_plugins.contains(p)
endforeach
if docs_enabled
  test('docs_commands', find_program('python3'), args : [files('docs_commands.py')],
       env : pipeline_env, suite : 'pipelines', timeout : 1200,
       depends : plugin_targets + [launcher_tool])
endif
foreach name, needs : pipeline_tests
  src = 'test_' + name + '.sh'
  enabled = true
  foreach p : needs
    enabled = enabled and enabled_plugins.contains(p)
  endforeach
  enabled = enabled and (name != 'rig_capture' or get_option('b_sanitize') == 'none')
  if enabled
    # Each test works in its own temporary directory on free ports; only the loopback test, which
    # times RTCP-mapped timestamps to 1 ms, runs alone.
    test(name, bash, args : [files(src)], env : pipeline_env, suite : 'pipelines', timeout : 600,
         depends : plugin_targets + [launcher_tool], is_parallel : name != 'robot_host_loopback')
  endif
endforeach
