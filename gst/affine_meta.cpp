/* SPDX-License-Identifier: LGPL-2.1-or-later */
#include "affine_meta.h"

#include <gst/video/gstvideoaffinetransformationmeta.h>

namespace stableflow_gst {

void
affine_meta_matrix (const cv::Matx23d & forward, const cv::Size & size,
    gfloat matrix[16])
{
  const double w = size.width, h = size.height;
  /* (u, v, 1) -> (x, y, 1): x = w u - 0.5, y = h (1 - v) - 0.5. */
  const cv::Matx33d to_pixels (w, 0, -0.5, 0, -h, h - 0.5, 0, 0, 1);
  const cv::Matx33d in_pixels (forward (0, 0), forward (0, 1), forward (0, 2),
      forward (1, 0), forward (1, 1), forward (1, 2), 0, 0, 1);
  const cv::Matx33d n = to_pixels.inv () * in_pixels * to_pixels;
  /* z is left alone: the identity on the third row and column. */
  const gfloat column_major[16] = {
    (gfloat) n (0, 0), (gfloat) n (1, 0), 0, 0,
    (gfloat) n (0, 1), (gfloat) n (1, 1), 0, 0,
    0, 0, 1, 0,
    (gfloat) n (0, 2), (gfloat) n (1, 2), 0, 1,
  };
  for (int i = 0; i < 16; ++i)
    matrix[i] = column_major[i];
}

void
attach_affine_meta (GstBuffer * buffer, const gfloat matrix[16])
{
  GstVideoAffineTransformationMeta *meta =
      gst_buffer_get_video_affine_transformation_meta (buffer);
  if (meta == NULL)
    meta = gst_buffer_add_video_affine_transformation_meta (buffer);
  /* meta = meta x matrix: ours applies to the picture first. */
  gst_video_affine_transformation_meta_apply_matrix (meta, matrix);
}

}  // namespace stableflow_gst
