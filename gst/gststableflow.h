/* StableFlow video stabilizer element.
 * SPDX-License-Identifier: LGPL-2.1-or-later
 */
#pragma once

#include <gst/video/gstvideofilter.h>
#include <gst/video/video.h>

G_BEGIN_DECLS

#define GST_TYPE_STABLEFLOW (gst_stableflow_get_type ())
G_DECLARE_FINAL_TYPE (GstStableflow, gst_stableflow, GST, STABLEFLOW,
    GstVideoFilter)

typedef enum {
  GST_STABLEFLOW_BORDER_BLACK,
  GST_STABLEFLOW_BORDER_REPLICATE,
  GST_STABLEFLOW_BORDER_CROP,
  GST_STABLEFLOW_BORDER_ZOOM,
  GST_STABLEFLOW_BORDER_FILL,
} GstStableflowBorder;

typedef enum {
  GST_STABLEFLOW_MOTION_TRANSLATION,
  GST_STABLEFLOW_MOTION_RIGID,
  GST_STABLEFLOW_MOTION_SIMILARITY,
} GstStableflowMotionModel;

typedef enum {
  GST_STABLEFLOW_DAMPING_PATH,
  GST_STABLEFLOW_DAMPING_REST,
  GST_STABLEFLOW_DAMPING_INTENT,
} GstStableflowDamping;

typedef enum {
  GST_STABLEFLOW_DENOISE_NONE,
  GST_STABLEFLOW_DENOISE_MEDIAN,
  GST_STABLEFLOW_DENOISE_GAUSSIAN,
  GST_STABLEFLOW_DENOISE_BILATERAL,
  GST_STABLEFLOW_DENOISE_NLMEANS,
} GstStableflowDenoise;

GST_ELEMENT_REGISTER_DECLARE (stableflow);

G_END_DECLS
