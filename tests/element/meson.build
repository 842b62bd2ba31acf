if gst_check_dep.found()
  # The live-camera test serves RTSP itself.  Required whenever tests are
  # built (tools/install-deps.sh installs it), so that a machine without it
  # fails here rather than quietly running fewer tests.
  gst_rtsp_server_dep = dependency('gstreamer-rtsp-server-1.0',
    version : gst_req, required : true)

  # The system plugins the element tests use: coreelements (capsfilter,
  # identity) and videotestsrc.
  system_plugin_path = system_plugins_dir
  sanitized = get_option('b_sanitize') != 'none'
  if sanitized
    # GStreamer's plugin scanner helper is not built with the sanitizer and
    # cannot load a sanitized plugin, so a sanitized build scans in process
    # (GST_REGISTRY_FORK=no below). Scanning in process loads every plugin
    # found, and third-party libraries behind unrelated system plugins
    # (OpenNI drivers, fontconfig, udev) keep allocations LeakSanitizer
    # reports: give these tests only the system plugins they use.
    foreach p : ['libgstcoreelements.so', 'libgstvideotestsrc.so']
      configure_file(input : system_plugins_dir / p, output : p, copy : true)
    endforeach
    system_plugin_path = meson.current_build_dir()
  endif

  element_deps = [stableflow_core_dep, gst_check_dep, gst_video_dep]
  # name: [extra dependencies, suite, timeout].  The live RTSP test has a
  # suite of its own: it checks timing at the live rate and needs the
  # network, codec and RTP plugins, so it runs in the plain suite only, not
  # under valgrind or the sanitizers (whose slowdown would make every frame
  # late); the element code it drives is the same the element tests check
  # there.
  element_tests = {
    'test_stableflow' : [[], 'element', 300],
    'test_shake' : [[], 'element', 300],
    'test_fuzz' : [[], 'element', 300],
    # Reads its meta back through GStreamer's GL library as glimagesink does
    # (gstreamer-gl-1.0 comes with libgstreamer-plugins-base1.0-dev).
    'test_affine_meta' : [[dependency('gstreamer-gl-1.0', version : gst_req)],
      'element', 300],
    # Bounds each of its waits and its whole run (60 s) itself.
    'test_rtsp' : [[gst_base_dep, gst_rtsp_server_dep], 'live', 120],
  }
  # Tests whose check cases run as meson tests of their own (in parallel):
  # the element test takes most of the valgrind run.
  split_cases = {'test_stableflow' : ['formats', 'general']}
  foreach name, spec : element_tests
    exe = executable(name, name + '.cpp',
      dependencies : element_deps + spec[0])
    foreach case : split_cases.get(name, [''])
      env = environment()
      # Each test sees the plugin from the build tree plus the system's
      # plugins, with a registry of its own.
      test_name = case == '' ? name : name + '-' + case
      env.set('GST_PLUGIN_SYSTEM_PATH_1_0', '')
      env.set('GST_PLUGIN_PATH_1_0', plugin_build_dir + ':' + system_plugin_path)
      env.set('GST_REGISTRY_1_0', meson.current_build_dir() / test_name + '.registry')
      env.set('GST_STATE_IGNORE_ELEMENTS', '')
      env.set('CK_DEFAULT_TIMEOUT', '120')
      if case != ''
        env.set('CK_RUN_CASE', case)
      endif
      if sanitized
        env.set('GST_REGISTRY_FORK', 'no')
      endif
      test(test_name, exe, env : env, suite : spec[1], timeout : spec[2],
        depends : gst_plugin)
    endforeach
  endforeach
endif
