/* Element tests for stableflow's warp=affine-meta: shaky frames go through
 * untouched, each with a GstVideoAffineTransformationMeta, and that meta,
 * read back into pixels with the convention docs/usage.md gives, warps the
 * input into what warp=pixels outputs for the same frame.
 * SPDX-License-Identifier: LGPL-2.1-or-later
 */
/* C++ and OpenCV headers first: check's fail() macros clash with
 * iostream members of the same name. */
#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "stableflow/shake.h"
#include "stableflow/synthetic_scene.h"

#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <gst/video/video.h>
#include <gst/video/gstvideoaffinetransformationmeta.h>
#include <gst/gl/gl.h>

#define FPS 30
#define FRAME_DURATION (GST_SECOND / FPS)
#define WIDTH 320
#define HEIGHT 240
#define FRAMES 45

/* ---- shaky input ---- */

/* Translation and rotation both, so that the signs of the angle and of the
 * vertical axis are checked. */
static stableflow::Similarity
shake_at (guint frame)
{
  stableflow::ShakeSettings s;
  s.seed = 13;
  s.translation = 5.0;
  s.rotation = 0.6;
  static const stableflow::ShakeGenerator generator (s);
  return generator.at ((double) frame / FPS);
}

static cv::Mat
shaken_view (guint index)
{
  static const cv::Mat scene = stableflow::make_texture (cv::Size (640, 480),
      5);
  cv::Mat gray;
  stableflow::render_view (scene, shake_at (index), cv::Size (WIDTH, HEIGHT),
      gray);
  return gray;
}

static GstVideoInfo
video_info (void)
{
  GstVideoInfo info;
  gst_video_info_set_format (&info, GST_VIDEO_FORMAT_I420, WIDTH, HEIGHT);
  GST_VIDEO_INFO_FPS_N (&info) = FPS;
  GST_VIDEO_INFO_FPS_D (&info) = 1;
  return info;
}

/* An I420 frame showing `gray`, with textured chroma so that a change to
 * any plane shows. */
static GstBuffer *
make_frame (const GstVideoInfo * info, const cv::Mat & gray, guint index)
{
  GstBuffer *buf = gst_buffer_new_allocate (NULL, GST_VIDEO_INFO_SIZE (info),
      NULL);
  GstVideoFrame frame;
  fail_unless (gst_video_frame_map (&frame, info, buf, GST_MAP_WRITE));
  for (guint p = 0; p < 3; ++p) {
    cv::Mat plane (GST_VIDEO_FRAME_COMP_HEIGHT (&frame, p),
        GST_VIDEO_FRAME_COMP_WIDTH (&frame, p), CV_8UC1,
        GST_VIDEO_FRAME_PLANE_DATA (&frame, p),
        GST_VIDEO_FRAME_PLANE_STRIDE (&frame, p));
    /* Written through the header into the buffer (same size and type:
     * no reallocation). */
    cv::Mat picture;
    cv::resize (gray, picture, plane.size (), 0, 0, cv::INTER_AREA);
    if (p == 0)
      picture.copyTo (plane);
    else
      picture.convertTo (plane, CV_8U, 0.5, 32.0 * p);
  }
  gst_video_frame_unmap (&frame);
  GST_BUFFER_PTS (buf) = index * FRAME_DURATION;
  GST_BUFFER_DTS (buf) = index * FRAME_DURATION;
  GST_BUFFER_DURATION (buf) = FRAME_DURATION;
  GST_BUFFER_OFFSET (buf) = index;
  if (index % 3)
    GST_BUFFER_FLAG_SET (buf, GST_BUFFER_FLAG_DELTA_UNIT);
  return buf;
}

static std::vector < GstBuffer * >
shaky_clip (const GstVideoInfo * info)
{
  std::vector < GstBuffer * >clip;
  for (guint i = 0; i < FRAMES; ++i)
    clip.push_back (make_frame (info, shaken_view (i), i));
  return clip;
}

static void
unref_all (std::vector < GstBuffer * >&buffers)
{
  for (GstBuffer * b:buffers)
    gst_buffer_unref (b);
  buffers.clear ();
}

/* ---- running the element ---- */

/* A harness around a stableflow with `warp`; `meta_downstream` makes the
 * harness say in the ALLOCATION query that it applies the meta, as a GL
 * sink does. */
static GstHarness *
harness_for (const GstVideoInfo * info, const gchar * warp,
    bool meta_downstream = false)
{
  GstElement *element = gst_element_factory_make ("stableflow", NULL);
  fail_unless (element != NULL);
  gst_util_set_object_arg (G_OBJECT (element), "warp", warp);
  gst_util_set_object_arg (G_OBJECT (element), "border", "zoom");
  GstHarness *h = gst_harness_new_with_element (element, "sink", "src");
  gst_object_unref (element);
  if (meta_downstream)
    gst_harness_add_propose_allocation_meta (h,
        GST_VIDEO_AFFINE_TRANSFORMATION_META_API_TYPE, NULL);
  gst_harness_set_src_caps (h, gst_video_info_to_caps (info));
  return h;
}

/* Every frame of `clip` (deep copies: the clip stays as it was) through a
 * harness, to the end of the stream; the output, in order. */
static std::vector < GstBuffer * >
run (GstHarness * h, const std::vector < GstBuffer * >&clip)
{
  for (GstBuffer * b:clip)
    fail_unless_equals_int (gst_harness_push (h, gst_buffer_copy_deep (b)),
        GST_FLOW_OK);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  std::vector < GstBuffer * >out;
  while (gst_harness_buffers_in_queue (h) > 0)
    out.push_back (gst_harness_pull (h));
  fail_unless_equals_int (out.size (), clip.size ());
  return out;
}

static cv::Mat
plane_of (GstBuffer * buf, const GstVideoInfo * info, guint plane)
{
  GstVideoFrame frame;
  fail_unless (gst_video_frame_map (&frame, info, buf, GST_MAP_READ));
  cv::Mat copy;
  cv::Mat (GST_VIDEO_FRAME_COMP_HEIGHT (&frame, plane),
      GST_VIDEO_FRAME_COMP_WIDTH (&frame, plane), CV_8UC1,
      GST_VIDEO_FRAME_PLANE_DATA (&frame, plane),
      GST_VIDEO_FRAME_PLANE_STRIDE (&frame, plane)).copyTo (copy);
  gst_video_frame_unmap (&frame);
  return copy;
}

static bool
same_bytes (GstBuffer * a, GstBuffer * b)
{
  const gsize size = gst_buffer_get_size (a);
  if (gst_buffer_get_size (b) != size)
    return false;
  GstMapInfo map;
  fail_unless (gst_buffer_map (b, &map, GST_MAP_READ));
  const bool same = gst_buffer_memcmp (a, 0, map.data, size) == 0;
  gst_buffer_unmap (b, &map);
  return same;
}

static const GstVideoAffineTransformationMeta *
affine_meta_of (GstBuffer * buf)
{
  return gst_buffer_get_video_affine_transformation_meta (buf);
}

/* A figure of the "StableflowFrameMeta" on an output buffer. */
static double
figure (GstBuffer * buf, const gchar * name)
{
  GstCustomMeta *meta = gst_buffer_get_custom_meta (buf,
      "StableflowFrameMeta");
  fail_unless (meta != NULL);
  gdouble value = 0.0;
  fail_unless (gst_structure_get_double (gst_custom_meta_get_structure (meta),
          name, &value), "no %s", name);
  return value;
}

/* ---- the oracle: the meta read back into pixels ---- */

/* Where the meta's matrix (column-major 4x4 on (u, v, z, 1)) puts the
 * pixel (x, y) of a w x h frame, in pixels, with the documented
 * convention: u = (x + 0.5) / w, v = 1 - (y + 0.5) / h (y up).  With
 * `y_down`, the other reading of v, (y + 0.5) / h: the mistake the test
 * must tell apart. */
static cv::Point2d
meta_moves (const gfloat m[16], double x, double y, double w, double h,
    bool y_down = false)
{
  const double u = (x + 0.5) / w;
  const double v = y_down ? (y + 0.5) / h : 1.0 - (y + 0.5) / h;
  const double u2 = m[0] * u + m[4] * v + m[8] * 0.0 + m[12];
  const double v2 = m[1] * u + m[5] * v + m[9] * 0.0 + m[13];
  const double y2 = y_down ? v2 * h - 0.5 : (1.0 - v2) * h - 0.5;
  return cv::Point2d (u2 * w - 0.5, y2);
}

/* The pixel map of the meta: the affine map through its images of three
 * points. */
static cv::Matx23d
pixel_map_of (const gfloat m[16], const cv::Size & size, bool y_down = false)
{
  const double w = size.width, h = size.height;
  const cv::Point2d o = meta_moves (m, 0, 0, w, h, y_down);
  const cv::Point2d ex = meta_moves (m, 1, 0, w, h, y_down) - o;
  const cv::Point2d ey = meta_moves (m, 0, 1, w, h, y_down) - o;
  return cv::Matx23d (ex.x, ey.x, o.x, ex.y, ey.y, o.y);
}

/* The map docs/algorithm.md gives for a frame's figures:
 * q - c = zoom (s R(angle) (p - c) + d), c the frame's centre, the angle
 * clockwise on screen (y down). */
static cv::Matx23d
pixel_map_of_figures (GstBuffer * buf, const cv::Size & size)
{
  const double zoom = figure (buf, "zoom");
  const double s = figure (buf, "correction-scale") * zoom;
  const double a = figure (buf, "correction-angle") * CV_PI / 180.0;
  const double dx = zoom * figure (buf, "correction-dx");
  const double dy = zoom * figure (buf, "correction-dy");
  const double cx = (size.width - 1) / 2.0, cy = (size.height - 1) / 2.0;
  const double c = s * std::cos (a), n = s * std::sin (a);
  return cv::Matx23d (c, -n, cx - c * cx + n * cy + dx,
      n, c, cy - n * cx - c * cy + dy);
}

/* Where glimagesink (1.22, gstglimagesink.c) takes each window pixel of a
 * W x H window from, in input pixels: the inverse map, worked out the GL
 * way round as an independent reading of the meta.  The meta goes through
 * GStreamer's GL library into NDC; the vertex shader draws the picture's
 * quad at u_transformation * a_position, the uniform uploaded untransposed
 * (column-major); the quad's vertex (1, 1) has texture coordinates (1, 0)
 * and (-1, -1) has (0, 1), and t = 0 is the frame's first row. */
static cv::Matx23d
glimagesink_source_map (GstVideoAffineTransformationMeta * meta,
    const cv::Size & size)
{
  gfloat ndc[16];
  gst_gl_get_affine_transformation_meta_as_ndc (meta, ndc);
  /* w stays 1 and z does not reach x and y: a 2-D affine map. */
  fail_unless (ndc[3] == 0.0f && ndc[7] == 0.0f && ndc[15] == 1.0f);
  fail_unless (ndc[8] == 0.0f && ndc[9] == 0.0f);
  const double w = size.width, h = size.height;
  const cv::Matx33d drawn (ndc[0], ndc[4], ndc[12], ndc[1], ndc[5], ndc[13],
      0, 0, 1);
  /* The quad's (x, y) -> (s, t) = ((x + 1) / 2, (1 - y) / 2). */
  const cv::Matx33d quad_texcoord (0.5, 0, 0.5, 0, -0.5, 0.5, 0, 0, 1);
  /* Window pixel (c, r), r from the top, at NDC ((2c + 1) / W - 1,
   * 1 - (2r + 1) / H); texel (i, j) at s = (i + 0.5) / W, t = (j + 0.5) / H. */
  const cv::Matx33d window_ndc (2 / w, 0, 1 / w - 1, 0, -2 / h, 1 - 1 / h,
      0, 0, 1);
  const cv::Matx33d texel (w, 0, -0.5, 0, h, -0.5, 0, 0, 1);
  const cv::Matx33d source = texel * quad_texcoord * drawn.inv () *
      window_ndc;
  return cv::Matx23d (source (0, 0), source (0, 1), source (0, 2),
      source (1, 0), source (1, 1), source (1, 2));
}

/* The largest distance between where two maps put the frame's corners. */
static double
corner_distance (const cv::Matx23d & a, const cv::Matx23d & b,
    const cv::Size & size)
{
  double worst = 0.0;
  for (double x:{
        0.0, size.width - 1.0})
    for (double y:{
          0.0, size.height - 1.0}) {
      const cv::Vec3d p (x, y, 1.0);
      worst = std::max (worst, cv::norm (a * p - b * p));
    }
  return worst;
}

/* The largest difference between `cpu` and `input` warped by `forward`,
 * over the pixels whose source lies a pixel or more inside the input (the
 * edge is replicated, which the planning leaves out of view anyway). */
static int
warp_difference (const cv::Mat & input, const cv::Mat & cpu,
    const cv::Matx23d & forward)
{
  cv::Mat expected;
  cv::warpAffine (input, expected, cv::Mat (forward), input.size (),
      cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cv::Matx23d inverse;
  cv::invertAffineTransform (forward, inverse);
  int worst = 0;
  for (int y = 0; y < cpu.rows; ++y)
    for (int x = 0; x < cpu.cols; ++x) {
      const cv::Vec3d q (x, y, 1.0);
      const cv::Vec2d p = inverse * q;
      if (p[0] < 1 || p[1] < 1 || p[0] > input.cols - 2 ||
          p[1] > input.rows - 2)
        continue;
      worst = std::max (worst, std::abs (cpu.at < guint8 > (y, x) -
              expected.at < guint8 > (y, x)));
    }
  return worst;
}

/* ---- tests ---- */

GST_START_TEST (test_pixels_pass_untouched_with_the_meta)
{
  GstVideoInfo info = video_info ();
  std::vector < GstBuffer * >clip = shaky_clip (&info);
  GstHarness *h = harness_for (&info, "affine-meta");
  std::vector < GstBuffer * >out = run (h, clip);
  for (guint i = 0; i < out.size (); ++i) {
    fail_unless (same_bytes (out[i], clip[i]), "frame %u was changed", i);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (out[i]), GST_BUFFER_PTS (clip[i]));
    fail_unless_equals_uint64 (GST_BUFFER_DTS (out[i]), GST_BUFFER_DTS (clip[i]));
    fail_unless_equals_uint64 (GST_BUFFER_DURATION (out[i]), FRAME_DURATION);
    fail_unless_equals_uint64 (GST_BUFFER_OFFSET (out[i]), i);
    fail_unless_equals_int (GST_BUFFER_FLAG_IS_SET (out[i],
            GST_BUFFER_FLAG_DELTA_UNIT), GST_BUFFER_FLAG_IS_SET (clip[i],
            GST_BUFFER_FLAG_DELTA_UNIT));
    const GstVideoAffineTransformationMeta *meta = affine_meta_of (out[i]);
    fail_unless (meta != NULL, "frame %u has no affine meta", i);
    /* z stays as it is: the third row and column are the identity's. */
    for (int k:{
          2, 3, 6, 7, 8, 9, 11, 14})
      fail_unless (meta->matrix[k] == 0.0f, "frame %u: [%d] %f", i, k,
          meta->matrix[k]);
    fail_unless (meta->matrix[10] == 1.0f && meta->matrix[15] == 1.0f);
  }
  unref_all (out);
  unref_all (clip);
  gst_harness_teardown (h);
}

GST_END_TEST;

/* The figures each frame reports, the meta on it, and the CPU's warp of the
 * same frame all describe one correction. */
GST_START_TEST (test_the_meta_is_the_cpu_warp)
{
  GstVideoInfo info = video_info ();
  const cv::Size size (WIDTH, HEIGHT);
  std::vector < GstBuffer * >clip = shaky_clip (&info);
  GstHarness *on_gpu = harness_for (&info, "affine-meta");
  GstHarness *on_cpu = harness_for (&info, "pixels");
  std::vector < GstBuffer * >meta_out = run (on_gpu, clip);
  std::vector < GstBuffer * >cpu_out = run (on_cpu, clip);

  double largest_shift = 0.0, largest_angle = 0.0;
  int mirrored_worst = 0;
  for (guint i = 0; i < clip.size (); ++i) {
    /* The two runs made the same corrections. */
    for (const gchar * name:{
          "correction-dx", "correction-dy", "correction-angle", "zoom"})
      fail_unless (figure (meta_out[i], name) == figure (cpu_out[i], name),
          "frame %u: %s differs between the runs", i, name);
    const GstVideoAffineTransformationMeta *meta = affine_meta_of (meta_out[i]);
    fail_unless (meta != NULL);
    fail_unless (affine_meta_of (cpu_out[i]) == NULL,
        "warp=pixels attached the meta to frame %u", i);
    const cv::Matx23d forward = pixel_map_of (meta->matrix, size);

    const double off = corner_distance (forward,
        pixel_map_of_figures (meta_out[i], size), size);
    fail_unless (off < 0.01, "frame %u: the meta moves a corner %.4f px "
        "away from where the frame's figures put it", i, off);

    for (guint p = 0; p < 3; ++p) {
      const cv::Mat input = plane_of (clip[i], &info, p);
      /* A chroma plane's map: the luma's, in its own pixel grid (the
       * meta's coordinates do not depend on the plane's size). */
      const cv::Matx23d plane_forward = pixel_map_of (meta->matrix,
          input.size ());
      const int worst = warp_difference (input, plane_of (cpu_out[i], &info,
              p), plane_forward);
      fail_unless (worst <= 2, "frame %u, plane %u: the meta's warp is %d "
          "grey levels from the CPU's", i, p, worst);
    }
    const cv::Mat luma = plane_of (clip[i], &info, 0);
    cv::Matx23d glimagesink_forward;
    cv::invertAffineTransform (glimagesink_source_map
        ((GstVideoAffineTransformationMeta *) meta, size), glimagesink_forward);
    const int on_screen = warp_difference (luma, plane_of (cpu_out[i], &info,
            0), glimagesink_forward);
    fail_unless (on_screen <= 2, "frame %u: glimagesink would show the "
        "picture %d grey levels from the CPU's warp", i, on_screen);
    mirrored_worst = std::max (mirrored_worst, warp_difference (luma,
            plane_of (cpu_out[i], &info, 0), pixel_map_of (meta->matrix, size,
                true)));
    largest_shift = std::max ({largest_shift,
          std::fabs (figure (meta_out[i], "correction-dx")),
          std::fabs (figure (meta_out[i], "correction-dy"))});
    largest_angle = std::max (largest_angle,
        std::fabs (figure (meta_out[i], "correction-angle")));
  }
  /* The corrections were large enough to tell a wrong sign or axis... */
  fail_unless (largest_shift > 2.0, "largest correction %.2f px",
      largest_shift);
  fail_unless (largest_angle > 0.3, "largest correction %.2f degrees",
      largest_angle);
  /* ...and the comparison does: y read downwards does not match. */
  fail_unless (mirrored_worst > 20, "the y-mirrored meta matched within %d",
      mirrored_worst);
  unref_all (meta_out);
  unref_all (cpu_out);
  unref_all (clip);
  gst_harness_teardown (on_gpu);
  gst_harness_teardown (on_cpu);
}

GST_END_TEST;

/* warp=auto: the meta where downstream applies it, the pixels elsewhere. */
GST_START_TEST (test_auto_follows_the_allocation_query)
{
  GstVideoInfo info = video_info ();
  std::vector < GstBuffer * >clip = shaky_clip (&info);
  for (bool meta_downstream:{
        true, false}) {
    GstHarness *h = harness_for (&info, "auto", meta_downstream);
    std::vector < GstBuffer * >out = run (h, clip);
    guint warped = 0;
    for (guint i = 0; i < out.size (); ++i) {
      fail_unless_equals_int (affine_meta_of (out[i]) != NULL,
          meta_downstream);
      if (!same_bytes (out[i], clip[i]))
        warped++;
    }
    if (meta_downstream) {
      fail_unless_equals_int (warped, 0);
    } else {
      fail_unless (warped > out.size () / 2, "%u frames warped", warped);
    }
    unref_all (out);
    gst_harness_teardown (h);
  }
  unref_all (clip);
}

GST_END_TEST;

/* A meta already on the input (an upstream element's transform U) is kept
 * and the correction C applied before it: the output carries U C. */
GST_START_TEST (test_an_upstream_meta_is_composed)
{
  GstVideoInfo info = video_info ();
  std::vector < GstBuffer * >plain = shaky_clip (&info);
  std::vector < GstBuffer * >with_meta = shaky_clip (&info);
  /* U: half size about the centre, then a quarter of the width right. */
  const gfloat upstream[16] = {
    0.5f, 0, 0, 0,
    0, 0.5f, 0, 0,
    0, 0, 1, 0,
    0.5f, 0.25f, 0, 1,
  };
  for (GstBuffer * b:with_meta)
    memcpy (gst_buffer_add_video_affine_transformation_meta (b)->matrix,
        upstream, sizeof upstream);
  GstHarness *h1 = harness_for (&info, "affine-meta");
  GstHarness *h2 = harness_for (&info, "affine-meta");
  std::vector < GstBuffer * >alone = run (h1, plain);
  std::vector < GstBuffer * >composed = run (h2, with_meta);
  for (guint i = 0; i < alone.size (); ++i) {
    const gfloat *c = affine_meta_of (alone[i])->matrix;
    const gfloat *uc = affine_meta_of (composed[i])->matrix;
    /* (U C)[row r, column k] = sum_j U[r, j] C[j, k], column-major. */
    for (int r = 0; r < 4; ++r)
      for (int k = 0; k < 4; ++k) {
        double expected = 0.0;
        for (int j = 0; j < 4; ++j)
          expected += upstream[4 * j + r] * c[4 * k + j];
        fail_unless (std::fabs (uc[4 * k + r] - expected) < 1e-6,
            "frame %u: (%d, %d) is %f, U C gives %f", i, r, k,
            uc[4 * k + r], expected);
      }
  }
  unref_all (alone);
  unref_all (composed);
  unref_all (plain);
  unref_all (with_meta);
  gst_harness_teardown (h1);
  gst_harness_teardown (h2);
}

GST_END_TEST;

static Suite *
affine_meta_suite (void)
{
  Suite *s = suite_create ("stableflow-affine-meta");
  TCase *tc = tcase_create ("general");
  suite_add_tcase (s, tc);
  tcase_set_timeout (tc, 120);
  tcase_add_test (tc, test_pixels_pass_untouched_with_the_meta);
  tcase_add_test (tc, test_the_meta_is_the_cpu_warp);
  tcase_add_test (tc, test_auto_follows_the_allocation_query);
  tcase_add_test (tc, test_an_upstream_meta_is_composed);
  return s;
}

GST_CHECK_MAIN (affine_meta);
