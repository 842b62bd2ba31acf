/* StableFlow plugin: real-time video stabilization.
 * SPDX-License-Identifier: LGPL-2.1-or-later
 */
#include <gst/gst.h>

#include "gstshake.h"
#include "gststableflow.h"

#define PACKAGE "stableflow"
#define PACKAGE_VERSION STABLEFLOW_VERSION
#define GST_PACKAGE_NAME "StableFlow"
#define GST_PACKAGE_ORIGIN "StableFlow"

static gboolean
plugin_init (GstPlugin * plugin)
{
  gboolean ok = FALSE;
  ok |= GST_ELEMENT_REGISTER (stableflow, plugin);
  ok |= GST_ELEMENT_REGISTER (shake, plugin);
  return ok;
}

GST_PLUGIN_DEFINE (GST_VERSION_MAJOR, GST_VERSION_MINOR, stableflow,
    "Real-time video stabilization (StableFlow)", plugin_init,
    PACKAGE_VERSION, "LGPL", PACKAGE, GST_PACKAGE_ORIGIN)
