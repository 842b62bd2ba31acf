/* Wrapping mapped GstVideoFrame planes as cv::Mat views, zero-copy.
 * SPDX-License-Identifier: LGPL-2.1-or-later
 */
#pragma once

#include <gst/video/video.h>
#include <opencv2/core.hpp>

#include "stableflow/motion_estimator.h"

namespace stableflow_gst {

// The formats both elements take: 8 bits a sample, any plane layout.
#define STABLEFLOW_VIDEO_FORMATS \
  "{ GRAY8, I420, YV12, NV12, NV21, Y42B, Y444, RGB, BGR, RGBA, BGRA, RGBx, BGRx }"

// Plane `plane` of a mapped frame, with its real stride.
cv::Mat plane_view (const GstVideoFrame * frame, guint plane);

// The plane and channel order that motion is estimated on (the luma plane
// for YUV and gray; the packed pixels for RGB formats).
stableflow::PixelOrder analysis_order (GstVideoFormat format);

// The value of a black pixel in each channel of a plane.
cv::Scalar black_fill (const GstVideoFormatInfo * finfo, guint plane);

}  // namespace stableflow_gst
