project('stableflow', 'c', 'cpp',
  version : '0.1.0',
  license : 'LGPL-2.1-or-later',
  meson_version : '>= 1.0',
  default_options : [
    'cpp_std=c++17',
    'c_std=gnu11',
    'warning_level=2',
    'buildtype=debugoptimized',
  ])

opencv_dep = dependency('opencv4', version : '>= 4.5')
eigen_dep = dependency('eigen3', version : '>= 3.3')
gst_req = '>= 1.20'
gst_dep = dependency('gstreamer-1.0', version : gst_req)
gst_base_dep = dependency('gstreamer-base-1.0', version : gst_req)
gst_video_dep = dependency('gstreamer-video-1.0', version : gst_req)
gst_check_dep = dependency('gstreamer-check-1.0', version : gst_req,
  required : get_option('tests'))

plugins_install_dir = get_option('libdir') / 'gstreamer-1.0'
if get_option('install-to-gstreamer-dir')
  plugins_install_dir = gst_dep.get_variable(pkgconfig : 'pluginsdir')
endif
system_plugins_dir = gst_dep.get_variable(pkgconfig : 'pluginsdir')

subdir('src')
subdir('gst')
subdir('tools')
subdir('relay')
if get_option('tests').allowed()
  subdir('tests')
endif

# `meson devenv -C build` gives a shell in which gst-inspect-1.0 and
# gst-launch-1.0 find the plugin in the build tree.
devenv = environment()
devenv.prepend('GST_PLUGIN_PATH', meson.current_build_dir() / 'gst')
meson.add_devenv(devenv)
