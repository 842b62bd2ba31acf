# Sourced by the example scripts: use the plugin from the build tree when
# there is one, else the installed plugin.
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ -f "$here/build/gst/libgststableflow.so" ]; then
  export GST_PLUGIN_PATH="$here/build/gst${GST_PLUGIN_PATH:+:$GST_PLUGIN_PATH}"
fi
