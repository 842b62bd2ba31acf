if gst_check_dep.found()
  element_tests = ['test_stableflow', 'test_shake', 'test_fuzz']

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

  foreach name : element_tests
    exe = executable(name, name + '.cpp',
      dependencies : [stableflow_core_dep, gst_check_dep, gst_video_dep])
    env = environment()
    # Each test sees the plugin from the build tree plus the system's
    # plugins, with a registry of its own.
    env.set('GST_PLUGIN_SYSTEM_PATH_1_0', '')
    env.set('GST_PLUGIN_PATH_1_0', plugin_build_dir + ':' + system_plugin_path)
    env.set('GST_REGISTRY_1_0', meson.current_build_dir() / name + '.registry')
    env.set('GST_STATE_IGNORE_ELEMENTS', '')
    env.set('CK_DEFAULT_TIMEOUT', '120')
    if sanitized
      env.set('GST_REGISTRY_FORK', 'no')
    endif
    test(name, exe, env : env, suite : 'element', timeout : 300,
      depends : gst_plugin)
  endforeach
endif
