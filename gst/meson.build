gst_plugin = shared_module('gststableflow',
  'plugin.cpp',
  'gststableflow.cpp',
  'gstshake.cpp',
  'format_planes.cpp',
  'frame_report.cpp',
  'affine_meta.cpp',
  cpp_args : ['-DSTABLEFLOW_VERSION="@0@"'.format(meson.project_version())],
  dependencies : [stableflow_core_dep, gst_dep, gst_base_dep, gst_video_dep],
  install : true,
  install_dir : plugins_install_dir)
plugin_build_dir = meson.current_build_dir()
