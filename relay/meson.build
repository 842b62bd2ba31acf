# stableflow-relay: RTSP in, stabilized RTSP out (Python, on GStreamer's
# RTSP server).  Two copies of one script, differing in where they look for
# the plugin: build/relay/stableflow-relay uses the build tree's, the
# installed one the install's.
relay_build = configuration_data()
relay_build.set('PLUGIN_DIR', plugin_build_dir)
relay_script = configure_file(input : 'stableflow-relay.py',
  output : 'stableflow-relay', configuration : relay_build)

relay_installed = configuration_data()
relay_installed.set('PLUGIN_DIR', get_option('prefix') / plugins_install_dir)
relay_to_install = configure_file(input : 'stableflow-relay.py',
  output : 'stableflow-relay-installed', configuration : relay_installed)
install_data(relay_to_install, rename : 'stableflow-relay',
  install_dir : get_option('bindir'), install_mode : 'rwxr-xr-x')
