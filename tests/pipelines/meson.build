# gst-launch-1.0 / shell pipeline tests with real assertions: tests/pipelines/test_<name>.sh.
fs = import('fs')
bash = find_program('bash')
# rtppolar-peer: the live sender / checking receiver of test_robot_host_loopback.sh.
if get_option('plugins').contains('rtppolar')
  executable('rtppolar-peer', 'rtppolar_peer.cpp', dependencies : [laser3d_dep, gstapp_dep])
endif
# name -> plugins the test needs (left out at configure time when one is disabled)
pipeline_tests = {
  'inspect' : [],
  'pointcloudsink' : ['pointcloud'],
  'pipe_profile_demo' : ['laserscene', 'polarmap', 'laserpeak', 'triangulate', 'pointcloud',
                         'profileplot'],
  # the full robot -> host part runs when the profiler's plugins are built too
  'robot_host_loopback' : ['rtppolar'],
  'conveyor_scan' : ['laserscene', 'laserpeak', 'linescan', 'pointcloud'],
  'mushroom_bottle_scan' : ['laserscene', 'laserpeak', 'linescan', 'pointcloud'],
  'calibration' : ['laserscene', 'polarmap', 'laserpeak', 'triangulate'],
}
foreach name, needs : pipeline_tests
  src = 'test_' + name + '.sh'
  enabled = fs.exists(src)
  foreach p : needs
    enabled = enabled and get_option('plugins').contains(p)
  endforeach
  if enabled
    test(name, bash, args : [files(src)], env : test_env, suite : 'pipelines', timeout : 600,
         depends : plugin_targets, is_parallel : false)
  endif
endforeach
