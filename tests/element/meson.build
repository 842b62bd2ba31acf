if gst_check_dep.found()
  # The live-camera test serves RTSP itself.  Required whenever tests are
  # built (tools/install-deps.sh installs it), so that a machine without it
  # fails here rather than quietly running fewer tests.
  gst_rtsp_server_dep = dependency('gstreamer-rtsp-server-1.0',
    version : gst_req, required : true)

  element_deps = [stableflow_core_dep, gst_check_dep, gst_video_dep]
  # name: [extra dependencies, timeout]
  element_tests = {
    'test_stableflow' : [[], 300],
    'test_shake' : [[], 300],
    # Bounds each of its waits and its whole run (60 s) itself.
    'test_rtsp' : [[gst_base_dep, gst_rtsp_server_dep], 120],
  }
  foreach name, spec : element_tests
    exe = executable(name, name + '.cpp',
      dependencies : element_deps + spec[0])
    env = environment()
    # Each test sees the plugin from the build tree plus the system's
    # plugins, with a registry of its own.
    env.set('GST_PLUGIN_SYSTEM_PATH_1_0', '')
    env.set('GST_PLUGIN_PATH_1_0', plugin_build_dir + ':' + system_plugins_dir)
    env.set('GST_REGISTRY_1_0', meson.current_build_dir() / name + '.registry')
    env.set('GST_STATE_IGNORE_ELEMENTS', '')
    env.set('CK_DEFAULT_TIMEOUT', '120')
    test(name, exe, env : env, suite : 'element', timeout : spec[1],
      depends : gst_plugin)
  endforeach
endif
