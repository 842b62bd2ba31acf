/* SPDX-License-Identifier: LGPL-2.1-or-later */
#include "format_planes.h"

namespace stableflow_gst {

cv::Mat
plane_view (const GstVideoFrame * frame, guint plane)
{
  const GstVideoFormatInfo *finfo = frame->info.finfo;
  gint comps[GST_VIDEO_MAX_COMPONENTS];
  gst_video_format_info_component (finfo, plane, comps);
  const gint comp = comps[0];
  const gint width = GST_VIDEO_FRAME_COMP_WIDTH (frame, comp);
  const gint height = GST_VIDEO_FRAME_COMP_HEIGHT (frame, comp);
  /* 8-bit formats: the pixel stride is the number of channels. */
  const gint channels = GST_VIDEO_FORMAT_INFO_PSTRIDE (finfo, comp);
  return cv::Mat (height, width, CV_8UC (channels),
      GST_VIDEO_FRAME_PLANE_DATA (frame, plane),
      GST_VIDEO_FRAME_PLANE_STRIDE (frame, plane));
}

stableflow::PixelOrder
analysis_order (GstVideoFormat format)
{
  using stableflow::PixelOrder;
  switch (format) {
    case GST_VIDEO_FORMAT_RGB:
      return PixelOrder::kRGB;
    case GST_VIDEO_FORMAT_BGR:
      return PixelOrder::kBGR;
    case GST_VIDEO_FORMAT_RGBA:
    case GST_VIDEO_FORMAT_RGBx:
      return PixelOrder::kRGBA;
    case GST_VIDEO_FORMAT_BGRA:
    case GST_VIDEO_FORMAT_BGRx:
      return PixelOrder::kBGRA;
    default:
      return PixelOrder::kGray;
  }
}

cv::Scalar
black_fill (const GstVideoFormatInfo * finfo, guint plane)
{
  if (GST_VIDEO_FORMAT_INFO_IS_YUV (finfo))
    return plane == 0 ? cv::Scalar::all (16) : cv::Scalar::all (128);
  if (GST_VIDEO_FORMAT_INFO_HAS_ALPHA (finfo))
    return cv::Scalar (0, 0, 0, 255);   /* RGBA and BGRA: alpha is last */
  return cv::Scalar::all (0);
}

}  // namespace stableflow_gst
