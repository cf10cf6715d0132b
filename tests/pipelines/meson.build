# gst-launch-1.0 / shell pipeline tests with real assertions: tests/pipelines/test_<name>.sh.
fs = import('fs')
bash = find_program('bash')
foreach name : ['inspect', 'pointcloudsink', 'pipe_profile_demo', 'robot_host_loopback',
                'conveyor_scan', 'mushroom_bottle_scan', 'calibration']
  src = 'test_' + name + '.sh'
  if fs.exists(src)
    test(name, bash, args : [files(src)], env : test_env, suite : 'pipelines', timeout : 600,
         depends : plugin_targets, is_parallel : false)
  endif
endforeach
