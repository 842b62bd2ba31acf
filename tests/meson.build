core_tests = [
  'test_physics',
  'test_gaussian',
  'test_estimator',
  'test_border_warp',
  'test_stabilizer',
  'test_synthetic',
  'test_scene_cut',
]
foreach name : core_tests
  exe = executable(name, 'core' / name + '.cpp',
    dependencies : stableflow_core_dep)
  test(name, exe, suite : 'core', timeout : 120)
endforeach

subdir('element')

# The evaluation tool (Python: numpy, OpenCV, matplotlib from Debian).
debian_python = find_program('/usr/bin/python3', required : false)
if debian_python.found()
  test('test_eval', debian_python,
    args : [files('eval/test_eval.py')],
    suite : 'tools', timeout : 300)
endif

# The example monitoring application (PyGObject from Debian), on its test
# source for two seconds.  Needs the Debian interpreter: there only are
# python3-gi and the GStreamer typelibs that tools/install-deps.sh installs.
example_python = find_program('/usr/bin/python3', required : get_option('tests'))
if example_python.found()
  monitor_env = environment()
  monitor_env.set('GST_PLUGIN_SYSTEM_PATH_1_0', '')
  monitor_env.set('GST_PLUGIN_PATH_1_0', plugin_build_dir + ':' + system_plugins_dir)
  monitor_env.set('GST_REGISTRY_1_0', meson.current_build_dir() / 'test_monitor.registry')
  test('test_monitor', example_python,
    args : [files('examples/test_monitor.py')],
    env : monitor_env, suite : 'examples', timeout : 120,
    depends : gst_plugin)
endif
