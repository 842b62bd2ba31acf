core_tests = [
  'test_physics',
  'test_gaussian',
  'test_estimator',
  'test_fixed_camera',
  'test_border_warp',
  'test_fast_warp',
  'test_stabilizer',
  'test_synthetic',
  'test_scene_cut',
  'test_virtual_camera',
  'test_planner',
  'test_quadratic_program',
  'test_still_cue',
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

  # pipelines/file-to-file.sh on short clips it makes with ffmpeg (sound,
  # a rotation tag, metadata), read back with ffprobe.
  file_env = environment()
  file_env.set('GST_PLUGIN_SYSTEM_PATH_1_0', '')
  file_env.set('GST_PLUGIN_PATH_1_0', plugin_build_dir + ':' + system_plugins_dir)
  file_env.set('GST_REGISTRY_1_0', meson.current_build_dir() / 'test_file_to_file.registry')
  test('test_file_to_file', example_python,
    args : [files('examples/test_file_to_file.py')],
    env : file_env, suite : 'examples', timeout : 300,
    depends : gst_plugin)

  # stableflow-relay on loopback with real parts: test cameras (RTSP
  # servers of shaky H.264 and AAC), the relay from the build tree, ffmpeg
  # and rtspsrc as its clients.  Timing at the live rate and the network:
  # not under valgrind or the sanitizers.
  relay_env = environment()
  relay_env.set('GST_PLUGIN_SYSTEM_PATH_1_0', '')
  relay_env.set('GST_PLUGIN_PATH_1_0', plugin_build_dir + ':' + system_plugins_dir)
  relay_env.set('GST_REGISTRY_1_0', meson.current_build_dir() / 'test_relay.registry')
  test('test_relay', example_python,
    args : [files('relay/test_relay.py'), relay_script],
    env : relay_env, suite : 'relay', timeout : 180,
    depends : gst_plugin)
endif

# `meson test --setup sanitize` in a build configured with
# -Db_sanitize=address,undefined (tests/run-sanitizers.sh does both).
# The Python tests (tools, examples) are left out: they run /usr/bin/python3, which is
# not built with the sanitizers, on Debian's numpy and OpenCV, so it would
# check none of our code while its interpreter's own allocations fail the
# leak check.  The live RTSP test (suite live) is left out too: it checks
# timing at the live rate, which the sanitizers' slowdown would break, and
# needs codec and network plugins a sanitized build does not load (see
# tests/element/meson.build).
sanitizer_env = environment()
sanitizer_env.set('ASAN_OPTIONS', ':'.join([
  'detect_leaks=1',
  'halt_on_error=1',
  'detect_stack_use_after_return=1',
  'check_initialization_order=1',
  'strict_init_order=1',
]))
sanitizer_env.set('UBSAN_OPTIONS', 'halt_on_error=1:print_stacktrace=1')
# GLib's slice allocator hands out objects from slabs it keeps reachable,
# which would hide a leaked caps or structure from LeakSanitizer.
sanitizer_env.set('G_SLICE', 'always-malloc')
sanitizer_env.set('G_DEBUG', 'gc-friendly')
# In check's fork mode every test case is a child process that inherits
# the parent's thread registry, and LeakSanitizer then cannot vouch for
# the pointers held by threads that do not exist in the child.
sanitizer_env.set('CK_FORK', 'no')
add_test_setup('sanitize', env : sanitizer_env,
  exclude_suites : ['tools', 'examples', 'live', 'relay'],
  timeout_multiplier : 3)

# `meson test --setup valgrind --suite element`: memcheck, with definite
# and indirect leaks as errors. GStreamer does not ship a suppression file
# in Debian; GLib's covers its type system and one-time allocations, ours
# what is left of GStreamer's.
valgrind = find_program('valgrind', required : false)
if valgrind.found()
  valgrind_env = environment()
  # One process per test: valgrind does not follow check's forks.
  valgrind_env.set('CK_FORK', 'no')
  # Memory comes from malloc, so that memcheck sees every block.
  valgrind_env.set('G_SLICE', 'always-malloc')
  valgrind_env.set('G_DEBUG', 'gc-friendly')
  add_test_setup('valgrind',
    exe_wrapper : [valgrind,
      '--tool=memcheck',
      '--error-exitcode=1',
      '--leak-check=full',
      '--show-leak-kinds=definite,indirect',
      '--errors-for-leak-kinds=definite,indirect',
      '--num-callers=30',
      '--suppressions=/usr/share/glib-2.0/valgrind/glib.supp',
      '--suppressions=' + meson.current_source_dir() / 'valgrind' / 'system.supp',
    ],
    env : valgrind_env,
    exclude_suites : ['tools', 'examples', 'live', 'relay'],
    timeout_multiplier : 10)
endif
