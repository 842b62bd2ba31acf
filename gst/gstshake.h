/* Known, repeatable camera shake for testing stabilizers.
 * SPDX-License-Identifier: LGPL-2.1-or-later
 */
#pragma once

#include <gst/video/gstvideofilter.h>
#include <gst/video/video.h>

G_BEGIN_DECLS

#define GST_TYPE_SHAKE (gst_shake_get_type ())
G_DECLARE_FINAL_TYPE (GstShake, gst_shake, GST, SHAKE, GstVideoFilter)

/* Name of the custom meta that carries each frame's applied shake: a
 * GstStructure with double fields "dx", "dy" (pixels of the output frame),
 * "angle" (radians) and "zoom". */
#define GST_SHAKE_META_NAME "StableflowShakeMeta"

GST_ELEMENT_REGISTER_DECLARE (shake);

G_END_DECLS
