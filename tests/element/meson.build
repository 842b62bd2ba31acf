if gst_check_dep.found()
  element_tests = ['test_stableflow', 'test_shake']
  foreach name : element_tests
    exe = executable(name, name + '.cpp',
      dependencies : [stableflow_core_dep, gst_check_dep, gst_video_dep])
    env = environment()
    # Each test sees the plugin from the build tree plus the system's
    # plugins, with a registry of its own.
    env.set('GST_PLUGIN_SYSTEM_PATH_1_0', '')
    env.set('GST_PLUGIN_PATH_1_0', plugin_build_dir + ':' + system_plugins_dir)
    env.set('GST_REGISTRY_1_0', meson.current_build_dir() / name + '.registry')
    env.set('GST_STATE_IGNORE_ELEMENTS', '')
    env.set('CK_DEFAULT_TIMEOUT', '120')
    test(name, exe, env : env, suite : 'element', timeout : 300,
      depends : gst_plugin)
  endforeach
endif
