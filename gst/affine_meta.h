/* The correction as a GstVideoAffineTransformationMeta, for a GPU to warp.
 * SPDX-License-Identifier: LGPL-2.1-or-later
 */
#pragma once

#include <gst/video/video.h>
#include <opencv2/core.hpp>

namespace stableflow_gst {

/* The meta's coordinates, as gstvideoaffinetransformationmeta.h defines
 * them and glimagesink applies them: a frame of W x H pixels spans [0, 1]
 * on both axes, x to the right and y up, so that the top-left corner of the
 * picture is (0, 1).  A pixel (x, y) of OpenCV's grid (pixel centres at
 * whole numbers, y down) is at
 *
 *   u = (x + 0.5) / W,   v = 1 - (y + 0.5) / H
 *
 * (NDC, which GL sinks convert it to, is 2u - 1, 2v - 1).  The matrix is
 * 4x4, column-major (element (row r, column c) at index 4c + r), acting on
 * column vectors (u, v, z, 1): it maps where a point is in the input to
 * where it is drawn in the output, as the sinks apply it to the picture's
 * corners.  That is the direction of plane_warp_matrix (input pixel ->
 * output pixel), so the same correction moves the picture the same way on
 * the CPU and on the GPU.  The axes are scaled apart (by W and by H), which
 * keeps a rotation a rotation in pixels whatever the frame's aspect. */
void affine_meta_matrix (const cv::Matx23d & forward, const cv::Size & size,
    gfloat matrix[16]);

/* Puts `matrix` on a writable buffer: after the transform of a meta already
 * there (an upstream element's), or alone.  stableflow measured the motion
 * on the pixels as they are in memory, so its correction comes first. */
void attach_affine_meta (GstBuffer * buffer, const gfloat matrix[16]);

}  // namespace stableflow_gst
