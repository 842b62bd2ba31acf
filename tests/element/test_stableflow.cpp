/* Element tests for stableflow: synthetic shaky frames with known motion go
 * in through GstHarness; what comes out is checked for motion removed,
 * frames and timestamps kept, latency, draining, flushing and formats.
 * SPDX-License-Identifier: LGPL-2.1-or-later
 */
/* C++ and OpenCV headers first: check's fail() macros clash with
 * iostream members of the same name. */
#include <cmath>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "stableflow/border.h"
#include "stableflow/path_planner.h"
#include "stableflow/shake.h"
#include "stableflow/synthetic_scene.h"
#include "stableflow/warper.h"

#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <gst/video/video.h>
#include <glib/gstdio.h>

#define FPS 30
#define FRAME_DURATION (GST_SECOND / FPS)

/* ---- synthetic input ---- */

static const cv::Mat &
scene ()
{
  static const cv::Mat texture = stableflow::make_texture (cv::Size (640, 480),
      5);
  return texture;
}

/* Known shake: band-limited, 1-12 Hz, RMS 4 px, no rotation, so that the
 * test's own estimator (phase correlation) can measure it exactly. */
static stableflow::Similarity
shake_at (guint frame)
{
  stableflow::ShakeSettings s;
  s.seed = 9;
  s.translation = 4.0;
  s.rotation = 0.0;
  static const stableflow::ShakeGenerator generator (s);
  return generator.at ((double) frame / FPS);
}

/* Writes a gray picture into every plane of a mapped frame: luma (or each
 * colour channel) gets the picture, chroma is neutral, alpha opaque. */
static void
fill_frame (GstVideoFrame * frame, const cv::Mat & gray)
{
  const GstVideoFormatInfo *finfo = frame->info.finfo;
  for (guint p = 0; p < GST_VIDEO_FRAME_N_PLANES (frame); ++p) {
    gint comps[GST_VIDEO_MAX_COMPONENTS];
    gst_video_format_info_component (finfo, p, comps);
    const gint w = GST_VIDEO_FRAME_COMP_WIDTH (frame, comps[0]);
    const gint h = GST_VIDEO_FRAME_COMP_HEIGHT (frame, comps[0]);
    const gint ps = GST_VIDEO_FORMAT_INFO_PSTRIDE (finfo, comps[0]);
    guint8 *data = (guint8 *) GST_VIDEO_FRAME_PLANE_DATA (frame, p);
    const gint stride = GST_VIDEO_FRAME_PLANE_STRIDE (frame, p);
    for (gint y = 0; y < h; ++y) {
      guint8 *row = data + y * stride;
      for (gint x = 0; x < w; ++x) {
        for (gint c = 0; c < ps; ++c) {
          guint8 v;
          if (GST_VIDEO_FORMAT_INFO_IS_YUV (finfo) && p > 0)
            v = 128;
          else if (GST_VIDEO_FORMAT_INFO_HAS_ALPHA (finfo) && c == 3)
            v = 255;
          else
            v = gray.at < guint8 > (y * gray.rows / h, x * gray.cols / w);
          row[x * ps + c] = v;
        }
      }
    }
  }
}

static GstBuffer *
make_frame (const GstVideoInfo * info, const cv::Mat & gray, guint index)
{
  GstBuffer *buf = gst_buffer_new_allocate (NULL, GST_VIDEO_INFO_SIZE (info),
      NULL);
  GstVideoFrame frame;
  fail_unless (gst_video_frame_map (&frame, info, buf, GST_MAP_WRITE));
  fill_frame (&frame, gray);
  gst_video_frame_unmap (&frame);
  GST_BUFFER_PTS (buf) = index * FRAME_DURATION;
  GST_BUFFER_DTS (buf) = index * FRAME_DURATION;
  GST_BUFFER_DURATION (buf) = FRAME_DURATION;
  if (index % 3)
    GST_BUFFER_FLAG_SET (buf, GST_BUFFER_FLAG_DELTA_UNIT);
  return buf;
}

static cv::Mat
shaken_view (const GstVideoInfo * info, guint index)
{
  cv::Mat gray;
  stableflow::render_view (scene (), shake_at (index),
      cv::Size (GST_VIDEO_INFO_WIDTH (info), GST_VIDEO_INFO_HEIGHT (info)),
      gray);
  return gray;
}

static GstVideoInfo
video_info (GstVideoFormat format, gint width, gint height)
{
  GstVideoInfo info;
  gst_video_info_set_format (&info, format, width, height);
  GST_VIDEO_INFO_FPS_N (&info) = FPS;
  GST_VIDEO_INFO_FPS_D (&info) = 1;
  return info;
}

/* A harness around a stableflow with the given "name=value ..." settings. */
static GstHarness *
harness_for (const GstVideoInfo * info, const gchar * settings = "")
{
  /* Settings go on before the harness starts it: some are READY-only. */
  GstElement *element = gst_element_factory_make ("stableflow", NULL);
  fail_unless (element != NULL);
  gchar **pairs = g_strsplit (settings, " ", -1);
  for (gchar ** p = pairs; *p; ++p) {
    gchar **kv = g_strsplit (*p, "=", 2);
    if (kv[0] && kv[1])
      gst_util_set_object_arg (G_OBJECT (element), kv[0], kv[1]);
    g_strfreev (kv);
  }
  g_strfreev (pairs);
  GstHarness *h = gst_harness_new_with_element (element, "sink", "src");
  gst_object_unref (element);
  gst_harness_set_src_caps (h, gst_video_info_to_caps (info));
  return h;
}

/* Pushes frames 0 .. count - 1 (timestamps), showing the shaken views
 * first_view .. first_view + count - 1. */
static void
push_shaken (GstHarness * h, const GstVideoInfo * info, guint count,
    guint first_view = 0)
{
  for (guint i = 0; i < count; ++i)
    fail_unless_equals_int (gst_harness_push (h, make_frame (info,
                shaken_view (info, first_view + i), i)), GST_FLOW_OK);
}

/* ---- measuring output ---- */

static cv::Mat
luma_of (GstBuffer * buf, const GstVideoInfo * info)
{
  GstVideoFrame frame;
  fail_unless (gst_video_frame_map (&frame, info, buf, GST_MAP_READ));
  gint comps[GST_VIDEO_MAX_COMPONENTS];
  gst_video_format_info_component (info->finfo, 0, comps);
  const gint ps = GST_VIDEO_FORMAT_INFO_PSTRIDE (info->finfo, comps[0]);
  cv::Mat plane (GST_VIDEO_FRAME_HEIGHT (&frame), GST_VIDEO_FRAME_WIDTH (&frame),
      CV_8UC (ps), GST_VIDEO_FRAME_PLANE_DATA (&frame, 0),
      GST_VIDEO_FRAME_PLANE_STRIDE (&frame, 0));
  cv::Mat gray;
  if (ps == 1)
    plane.copyTo (gray);
  else {
    /* Every colour channel holds the same picture: take the first. */
    cv::extractChannel (plane, gray, 0);
  }
  gst_video_frame_unmap (&frame);
  return gray;
}

/* Frame-to-frame shift by phase correlation on the central half of the
 * frame: an estimator independent of the element's corner tracker. */
static double
rms_frame_motion (const std::vector < cv::Mat > &frames)
{
  double sum2 = 0.0;
  for (size_t i = 1; i < frames.size (); ++i) {
    const cv::Rect centre (frames[i].cols / 4, frames[i].rows / 4,
        frames[i].cols / 2, frames[i].rows / 2);
    cv::Mat a, b;
    frames[i - 1] (centre).convertTo (a, CV_64F);
    frames[i] (centre).convertTo (b, CV_64F);
    const cv::Point2d d = cv::phaseCorrelate (a, b);
    sum2 += d.dot (d);
  }
  return std::sqrt (sum2 / (frames.size () - 1));
}

static std::vector < cv::Mat >
pull_all (GstHarness * h, const GstVideoInfo * info, guint expected)
{
  std::vector < cv::Mat > out;
  for (guint i = 0; i < expected; ++i) {
    GstBuffer *buf = gst_harness_pull (h);
    fail_unless (buf != NULL);
    out.push_back (luma_of (buf, info));
    gst_buffer_unref (buf);
  }
  return out;
}

/* Pushes `n` shaken frames, then EOS; checks every frame comes out once,
 * in order, with its PTS, DTS, duration and flags; returns the ratio of the
 * output's frame-to-frame motion to the input's. */
static double
run_shaken (GstHarness * h, const GstVideoInfo * info, guint n)
{
  std::vector < cv::Mat > inputs;
  for (guint i = 0; i < n; ++i) {
    GstBuffer *buf = make_frame (info, shaken_view (info, i), i);
    inputs.push_back (luma_of (buf, info));
    fail_unless_equals_int (gst_harness_push (h, buf), GST_FLOW_OK);
  }
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), n);

  std::vector < cv::Mat > outputs;
  for (guint i = 0; i < n; ++i) {
    GstBuffer *buf = gst_harness_pull (h);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (buf), i * FRAME_DURATION);
    fail_unless_equals_uint64 (GST_BUFFER_DTS (buf), i * FRAME_DURATION);
    fail_unless_equals_uint64 (GST_BUFFER_DURATION (buf), FRAME_DURATION);
    fail_unless_equals_int (GST_BUFFER_FLAG_IS_SET (buf,
            GST_BUFFER_FLAG_DELTA_UNIT) ? 1 : 0, (i % 3) ? 1 : 0);
    fail_unless_equals_uint64 (gst_buffer_get_size (buf),
        GST_VIDEO_INFO_SIZE (info));
    outputs.push_back (luma_of (buf, info));
    gst_buffer_unref (buf);
  }
  const double before = rms_frame_motion (inputs);
  const double after = rms_frame_motion (outputs);
  GST_INFO ("%s: frame-to-frame motion %.3f px in, %.3f px out",
      GST_VIDEO_INFO_NAME (info), before, after);
  fail_unless (before > 1.0, "the test's shake is too weak: %f", before);
  return after / before;
}

/* ---- tests ---- */

GST_START_TEST (test_shake_is_removed)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 320, 240);
  GstHarness *h = harness_for (&info);
  const double ratio = run_shaken (h, &info, 90);
  fail_unless (ratio < 0.3, "output motion is %.0f%% of the input's",
      100 * ratio);
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_every_format_is_stabilized)
{
  const GstVideoFormat formats[] = {
    GST_VIDEO_FORMAT_GRAY8, GST_VIDEO_FORMAT_I420, GST_VIDEO_FORMAT_YV12,
    GST_VIDEO_FORMAT_NV12, GST_VIDEO_FORMAT_NV21, GST_VIDEO_FORMAT_Y42B,
    GST_VIDEO_FORMAT_Y444, GST_VIDEO_FORMAT_RGB, GST_VIDEO_FORMAT_BGR,
    GST_VIDEO_FORMAT_RGBA, GST_VIDEO_FORMAT_BGRA, GST_VIDEO_FORMAT_RGBx,
    GST_VIDEO_FORMAT_BGRx,
  };
  for (GstVideoFormat format:formats) {
    GstVideoInfo info = video_info (format, 320, 180);
    GstHarness *h = harness_for (&info);
    const double ratio = run_shaken (h, &info, 45);
    fail_unless (ratio < 0.4, "%s: output motion is %.0f%% of the input's",
        gst_video_format_to_string (format), 100 * ratio);
    gst_harness_teardown (h);
  }
}

GST_END_TEST;

GST_START_TEST (test_nothing_out_until_window_fills)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 160, 120);
  GstHarness *h = harness_for (&info, "window=15");
  push_shaken (h, &info, 7);
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 0);
  gst_harness_push (h, make_frame (&info, shaken_view (&info, 7), 7));
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 1);
  GstBuffer *oldest = gst_harness_pull (h);
  fail_unless_equals_uint64 (GST_BUFFER_PTS (oldest), 0);
  gst_buffer_unref (oldest);
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_window_one_adds_no_delay)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 160, 120);
  GstHarness *h = harness_for (&info, "window=1");
  gst_harness_push (h, make_frame (&info, shaken_view (&info, 0), 0));
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 1);
  fail_unless_equals_uint64 (gst_harness_query_latency (h), 0);
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_latency_is_half_the_window)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 160, 120);
  GstHarness *h = harness_for (&info);
  gst_harness_push (h, make_frame (&info, shaken_view (&info, 0), 0));
  fail_unless_equals_uint64 (gst_harness_query_latency (h),
      7 * FRAME_DURATION);
  gst_harness_teardown (h);

  /* An even window is rounded up: 8 holds 4 frames, like 9. */
  h = harness_for (&info, "window=8");
  gst_harness_push (h, make_frame (&info, shaken_view (&info, 0), 0));
  fail_unless_equals_uint64 (gst_harness_query_latency (h),
      4 * FRAME_DURATION);
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_latency_message_on_rate_change)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 160, 120);
  GstHarness *h = harness_for (&info);
  GstBus *bus = gst_bus_new ();
  gst_element_set_bus (h->element, bus);
  gst_harness_push (h, make_frame (&info, shaken_view (&info, 0), 0));

  GstVideoInfo slower = info;
  GST_VIDEO_INFO_FPS_N (&slower) = 15;
  gst_harness_set_src_caps (h, gst_video_info_to_caps (&slower));
  gst_harness_push (h, make_frame (&slower, shaken_view (&slower, 1), 1));
  GstMessage *msg = gst_bus_pop_filtered (bus, GST_MESSAGE_LATENCY);
  fail_unless (msg != NULL, "no latency message after the rate changed");
  gst_message_unref (msg);
  /* The live look-ahead of 0.25 s covers 3 frames at 15 fps (7 at 30). */
  fail_unless_equals_uint64 (gst_harness_query_latency (h),
      3 * (GST_SECOND / 15));
  /* The renegotiation drained the frame held under the old caps. */
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 1);

  gst_element_set_bus (h->element, NULL);
  gst_object_unref (bus);
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_eos_drains_a_stream_shorter_than_the_window)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_I420, 160, 120);
  GstHarness *h = harness_for (&info);
  push_shaken (h, &info, 5);
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 0);
  gst_harness_push_event (h, gst_event_new_eos ());
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 5);
  for (guint i = 0; i < 5; ++i) {
    GstBuffer *buf = gst_harness_pull (h);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (buf), i * FRAME_DURATION);
    gst_buffer_unref (buf);
  }
  /* EOS itself comes after the frames. */
  GstEvent *ev;
  gboolean saw_eos = FALSE;
  while ((ev = gst_harness_try_pull_event (h))) {
    if (GST_EVENT_TYPE (ev) == GST_EVENT_EOS)
      saw_eos = TRUE;
    gst_event_unref (ev);
  }
  fail_unless (saw_eos);
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_flush_drops_held_frames_and_resets)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 160, 120);
  GstHarness *h = harness_for (&info);
  push_shaken (h, &info, 10);
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 3);
  for (guint i = 0; i < 3; ++i)
    gst_buffer_unref (gst_harness_pull (h));

  fail_unless (gst_harness_push_event (h, gst_event_new_flush_start ()));
  fail_unless (gst_harness_push_event (h, gst_event_new_flush_stop (TRUE)));
  GstSegment segment;
  gst_segment_init (&segment, GST_FORMAT_TIME);
  fail_unless (gst_harness_push_event (h, gst_event_new_segment (&segment)));

  /* A fresh start: the window fills again from nothing. */
  push_shaken (h, &info, 7, 100);
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 0);
  gst_harness_push_event (h, gst_event_new_eos ());
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 7);
  GstBuffer *oldest = gst_harness_pull (h);
  fail_unless_equals_uint64 (GST_BUFFER_PTS (oldest), 0);
  gst_buffer_unref (oldest);
  gst_harness_teardown (h);
}

GST_END_TEST;

/* Frames with nothing to track come out exactly as they went in. */
static void
check_passes_unchanged (const gchar * settings, const cv::Mat & picture)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, picture.cols,
      picture.rows);
  GstHarness *h = harness_for (&info, settings);
  for (guint i = 0; i < 20; ++i)
    gst_harness_push (h, make_frame (&info, picture, i));
  gst_harness_push_event (h, gst_event_new_eos ());
  const std::vector < cv::Mat > out = pull_all (h, &info, 20);
  for (const cv::Mat & frame:out)
    fail_unless (cv::norm (frame, picture, cv::NORM_INF) == 0,
        "stableflow %s changed a frame that needs no correction", settings);
  gst_harness_teardown (h);
}

GST_START_TEST (test_featureless_stream_passes_unchanged)
{
  /* Uniform: unchanged even with the default crop zoom. */
  check_passes_unchanged ("", cv::Mat (120, 160, CV_8U,
          cv::Scalar (77)));
  /* A smooth gradient has no corners: no motion, no correction. */
  cv::Mat gradient (120, 160, CV_8U);
  for (int y = 0; y < gradient.rows; ++y)
    for (int x = 0; x < gradient.cols; ++x)
      gradient.at < guint8 > (y, x) = (guint8) (x + y / 2);
  check_passes_unchanged ("border=black", gradient);
  check_passes_unchanged ("border=replicate", gradient);
}

GST_END_TEST;

GST_START_TEST (test_tiny_frames)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_I420, 16, 16);
  GstHarness *h = harness_for (&info);
  cv::Mat noise (16, 16, CV_8U);
  for (guint i = 0; i < 30; ++i) {
    cv::RNG (i).fill (noise, cv::RNG::UNIFORM, 0, 256);
    gst_harness_push (h, make_frame (&info, noise, i));
  }
  gst_harness_push_event (h, gst_event_new_eos ());
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 30);
  gst_harness_teardown (h);
}

GST_END_TEST;

/* A frame with padded rows (a video meta with a wider stride) must give
 * the same pixels as the same frame packed tightly. */
static GstBuffer *
padded_copy (GstBuffer * tight, const GstVideoInfo * info, gint pad)
{
  GstVideoInfo padded = *info;
  padded.stride[0] = GST_ROUND_UP_4 (GST_VIDEO_INFO_WIDTH (info) + pad);
  padded.size = padded.stride[0] * GST_VIDEO_INFO_HEIGHT (info);
  GstBuffer *buf = gst_buffer_new_allocate (NULL, padded.size, NULL);
  gst_buffer_memset (buf, 0, 0xAB, padded.size);      /* visible garbage */
  gst_buffer_add_video_meta_full (buf, GST_VIDEO_FRAME_FLAG_NONE,
      GST_VIDEO_INFO_FORMAT (info), GST_VIDEO_INFO_WIDTH (info),
      GST_VIDEO_INFO_HEIGHT (info), 1, padded.offset, padded.stride);
  GstVideoFrame src, dst;
  fail_unless (gst_video_frame_map (&src, info, tight, GST_MAP_READ));
  fail_unless (gst_video_frame_map (&dst, &padded, buf, GST_MAP_WRITE));
  gst_video_frame_copy (&dst, &src);
  gst_video_frame_unmap (&dst);
  gst_video_frame_unmap (&src);
  gst_buffer_copy_into (buf, tight, GST_BUFFER_COPY_METADATA, 0, -1);
  return buf;
}

GST_START_TEST (test_padded_strides)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 150, 100);
  GstHarness *tight = harness_for (&info);
  GstHarness *padded = harness_for (&info);
  gst_harness_add_propose_allocation_meta (padded, GST_VIDEO_META_API_TYPE,
      NULL);
  for (guint i = 0; i < 30; ++i) {
    GstBuffer *buf = make_frame (&info, shaken_view (&info, i), i);
    gst_harness_push (padded, padded_copy (buf, &info, 37));
    gst_harness_push (tight, buf);
  }
  gst_harness_push_event (tight, gst_event_new_eos ());
  gst_harness_push_event (padded, gst_event_new_eos ());
  const std::vector < cv::Mat > a = pull_all (tight, &info, 30);
  const std::vector < cv::Mat > b = pull_all (padded, &info, 30);
  for (guint i = 0; i < 30; ++i)
    fail_unless (cv::norm (a[i], b[i], cv::NORM_INF) == 0,
        "frame %u differs with padded strides", i);
  gst_harness_teardown (tight);
  gst_harness_teardown (padded);
}

GST_END_TEST;

/* The sink pad refuses each of `refused` and takes `taken`. */
static void
check_caps_taken (const std::vector < const gchar * >&refused,
    const gchar * taken)
{
  GstHarness *h = gst_harness_new ("stableflow");
  GstPad *sink = gst_element_get_static_pad (h->element, "sink");
  for (const gchar * s:refused) {
    GstCaps *caps = gst_caps_from_string (s);
    fail_if (gst_pad_query_accept_caps (sink, caps), "accepted %s", s);
    gst_caps_unref (caps);
  }
  GstCaps *ok = gst_caps_from_string (taken);
  fail_unless (gst_pad_query_accept_caps (sink, ok), "refused %s", taken);
  gst_caps_unref (ok);
  gst_object_unref (sink);
  gst_harness_teardown (h);
}

GST_START_TEST (test_refuses_caps_it_cannot_take)
{
  check_caps_taken ({
        "video/x-raw,format=GRAY16_LE,width=320,height=240,framerate=30/1",
        "video/x-raw,format=I420,width=320,height=240,framerate=30/1,"
            "interlace-mode=interleaved",
        "video/x-raw,format=I420,width=8,height=8,framerate=30/1",
        "video/x-raw,format=I420,width=1,height=1,framerate=30/1",
        "video/x-raw,format=GRAY8,width=32767,height=16,framerate=30/1",
        "video/x-raw,format=GRAY8,width=16,height=32767,framerate=30/1",
        "video/x-raw(memory:GLMemory),format=RGBA,width=320,height=240",
      }, "video/x-raw,format=NV12,width=17,height=16,framerate=0/1");
}

GST_END_TEST;

/* The largest frames the caps allow are warped, not refused by OpenCV
 * (whose warp asserts that each side is below 32767). */
GST_START_TEST (test_widest_and_tallest_frames)
{
  const gint sizes[][2] = { {32766, 16}, {16, 32766} };
  for (const auto & size:sizes) {
    GstVideoInfo info = video_info (GST_VIDEO_FORMAT_I420, size[0], size[1]);
    GstHarness *h = harness_for (&info, "window=3 border=black");
    push_shaken (h, &info, 6);
    gst_harness_push_event (h, gst_event_new_eos ());
    fail_unless_equals_int (gst_harness_buffers_in_queue (h), 6);
    gst_harness_teardown (h);
  }
}

GST_END_TEST;

GST_START_TEST (test_property_changes_while_streaming)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_I420, 160, 120);
  GstHarness *h = harness_for (&info);
  GValue k = G_VALUE_INIT, border = G_VALUE_INIT, sigma = G_VALUE_INIT;
  g_value_init (&k, G_TYPE_DOUBLE);
  g_value_set_double (&k, 500.0);
  g_value_init (&sigma, G_TYPE_DOUBLE);
  g_value_set_double (&sigma, 0.1);
  g_value_init (&border, G_TYPE_STRING);
  g_value_set_string (&border, "black");
  GstHarnessThread *threads[] = {
    gst_harness_stress_property_start_full (h, "k", &k, 100),
    gst_harness_stress_property_start_full (h, "sigma", &sigma, 100),
    gst_harness_stress_property_start_full (h, "max-shift", &k, 100),
  };
  push_shaken (h, &info, 60);
  for (GstHarnessThread * t:threads)
    gst_harness_stress_thread_stop (t);
  gst_harness_push_event (h, gst_event_new_eos ());
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 60);
  g_value_unset (&k);
  g_value_unset (&sigma);
  g_value_unset (&border);
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_window_is_fixed_while_playing)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 160, 120);
  GstHarness *h = harness_for (&info);
  gst_harness_push (h, make_frame (&info, shaken_view (&info, 0), 0));
  /* Refused with a warning: latency and held frames depend on it. */
  g_object_set (h->element, "window", 3, NULL);
  gint window;
  g_object_get (h->element, "window", &window, NULL);
  fail_unless_equals_int (window, 0);  /* the default: from lookahead */
  fail_unless_equals_uint64 (gst_harness_query_latency (h),
      7 * FRAME_DURATION);
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_per_frame_figures)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 320, 240);
  gchar *csv = g_build_filename (g_get_tmp_dir (), "stableflow-stats.csv",
      NULL);
  gchar *settings = g_strdup_printf ("post-messages=true stats-file=%s", csv);
  GstHarness *h = harness_for (&info, settings);
  GstBus *bus = gst_bus_new ();
  gst_element_set_bus (h->element, bus);
  const guint n = 30;
  push_shaken (h, &info, n);
  gst_harness_push_event (h, gst_event_new_eos ());

  guint valid = 0;
  for (guint i = 0; i < n; ++i) {
    /* The meta on the buffer... */
    GstBuffer *buf = gst_harness_pull (h);
    GstCustomMeta *meta = gst_buffer_get_custom_meta (buf,
        "StableflowFrameMeta");
    fail_unless (meta != NULL, "frame %u has no meta", i);
    const GstStructure *s = gst_custom_meta_get_structure (meta);
    gint frame, inliers, motion_valid;
    gdouble cx, zoom;
    fail_unless (gst_structure_get_int (s, "frame", &frame));
    fail_unless_equals_int (frame, i);
    fail_unless (gst_structure_get_int (s, "inliers", &inliers));
    fail_unless (gst_structure_get_int (s, "motion-valid", &motion_valid));
    fail_unless (gst_structure_get_double (s, "correction-dx", &cx));
    fail_unless (gst_structure_get_double (s, "zoom", &zoom));
    fail_unless (zoom > 1.0);
    valid += motion_valid;
    gst_buffer_unref (buf);

    /* ...and the same figures as a message. */
    GstMessage *msg = gst_bus_pop_filtered (bus, GST_MESSAGE_ELEMENT);
    fail_unless (msg != NULL, "no message for frame %u", i);
    const GstStructure *ms = gst_message_get_structure (msg);
    fail_unless (gst_structure_has_name (ms, "stableflow-frame"));
    guint64 pts;
    fail_unless (gst_structure_get_uint64 (ms, "pts", &pts));
    fail_unless_equals_uint64 (pts, i * FRAME_DURATION);
    gst_message_unref (msg);
  }
  /* The first frame has nothing to compare with; the rest are textured. */
  fail_unless_equals_int (valid, n - 1);
  gst_element_set_bus (h->element, NULL);
  gst_object_unref (bus);
  gst_harness_teardown (h);

  /* The CSV: a header and a row a frame. */
  gchar *text = NULL;
  fail_unless (g_file_get_contents (csv, &text, NULL, NULL));
  gchar **lines = g_strsplit (g_strstrip (text), "\n", -1);
  fail_unless_equals_int (g_strv_length (lines), n + 1);
  fail_unless (g_str_has_prefix (lines[0], "pts,frame,"));
  g_strfreev (lines);
  g_free (text);
  g_unlink (csv);
  g_free (csv);
  g_free (settings);
}

GST_END_TEST;

GST_START_TEST (test_short_buffer_passes_unchanged)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 160, 120);
  GstHarness *h = harness_for (&info, "window=3");
  push_shaken (h, &info, 3);
  /* Half a frame: it cannot be mapped as video, so it goes on as it came. */
  GstBuffer *half = gst_buffer_new_allocate (NULL, 160 * 60, NULL);
  gst_buffer_memset (half, 0, 42, 160 * 60);
  GST_BUFFER_PTS (half) = 3 * FRAME_DURATION;
  fail_unless_equals_int (gst_harness_push (h, half), GST_FLOW_OK);
  gst_harness_push (h, make_frame (&info, shaken_view (&info, 4), 4));
  gst_harness_push_event (h, gst_event_new_eos ());
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 5);
  for (guint i = 0; i < 5; ++i) {
    GstBuffer *buf = gst_harness_pull (h);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (buf), i * FRAME_DURATION);
    if (i == 3) {
      fail_unless_equals_uint64 (gst_buffer_get_size (buf), 160 * 60);
      guint8 byte = 0;
      gst_buffer_extract (buf, 100, &byte, 1);
      fail_unless_equals_int (byte, 42);
    }
    gst_buffer_unref (buf);
  }
  gst_harness_teardown (h);
}

GST_END_TEST;

/* ---- bad and unusual input ---- */

static const GstStructure *
frame_figures (GstBuffer * buf)
{
  GstCustomMeta *meta = gst_buffer_get_custom_meta (buf,
      "StableflowFrameMeta");
  fail_unless (meta != NULL, "a frame has no meta");
  return gst_custom_meta_get_structure (meta);
}

static gdouble
figure (GstBuffer * buf, const gchar * name)
{
  gdouble v = 0.0;
  fail_unless (gst_structure_get_double (frame_figures (buf), name, &v),
      "no %s", name);
  return v;
}

static gint
int_figure (GstBuffer * buf, const gchar * name)
{
  gint v = 0;
  fail_unless (gst_structure_get_int (frame_figures (buf), name, &v),
      "no %s", name);
  return v;
}

static gboolean
field_is_finite (G_GNUC_UNUSED GQuark field, const GValue * value,
    G_GNUC_UNUSED gpointer user_data)
{
  return !G_VALUE_HOLDS_DOUBLE (value) ||
      std::isfinite (g_value_get_double (value));
}

/* Every figure of the frame is a number (no NaN, no infinity). */
static void
check_figures_finite (GstBuffer * buf, guint i)
{
  const GstStructure *s = frame_figures (buf);
  if (gst_structure_foreach (s, field_is_finite, NULL))
    return;
  gchar *text = gst_structure_to_string (s);
  fail_unless (FALSE, "frame %u: a figure is not finite: %s", i, text);
  g_free (text);
}

static double
correction_size (GstBuffer * buf)
{
  return std::hypot (figure (buf, "correction-dx"),
      figure (buf, "correction-dy"));
}

/* The frames a test pushes, each as the picture it shows. */
typedef std::vector < cv::Mat > Pictures;

/* Pushes the pictures as frames 0 .. n - 1, then EOS; returns the n output
 * buffers (each checked for its PTS and finite figures). */
static std::vector < GstBuffer * >
stabilize_pictures (GstHarness * h, const GstVideoInfo * info,
    const Pictures & pictures)
{
  for (guint i = 0; i < pictures.size (); ++i)
    fail_unless_equals_int (gst_harness_push (h, make_frame (info,
                pictures[i], i)), GST_FLOW_OK);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), pictures.size ());
  std::vector < GstBuffer * >out;
  for (guint i = 0; i < pictures.size (); ++i) {
    GstBuffer *buf = gst_harness_pull (h);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (buf), i * FRAME_DURATION);
    check_figures_finite (buf, i);
    out.push_back (buf);
  }
  return out;
}

static void
unref_all (std::vector < GstBuffer * >&buffers)
{
  for (GstBuffer * b:buffers)
    gst_buffer_unref (b);
  buffers.clear ();
}

static cv::Mat
view_of (const cv::Mat & picture, const stableflow::Similarity & camera,
    const GstVideoInfo * info)
{
  cv::Mat gray;
  stableflow::render_view (picture, camera, cv::Size (GST_VIDEO_INFO_WIDTH
          (info), GST_VIDEO_INFO_HEIGHT (info)), gray);
  return gray;
}

/* Scene A shaken, its camera stepping 12 px sideways just before frame
 * `cut` (so that the correction is large there), then scene B shaken. */
static Pictures
spliced_scenes (const GstVideoInfo * info, guint cut, guint n)
{
  static const cv::Mat other = stableflow::make_texture (cv::Size (640, 480),
      11);
  Pictures p;
  for (guint i = 0; i < n; ++i) {
    stableflow::Similarity camera = shake_at (i);
    if (i < cut)
      camera.dx += 4.0 * CLAMP ((gint) i - (gint) cut + 5, 0, 3);
    p.push_back (view_of (i < cut ? scene () : other, camera, info));
  }
  return p;
}

GST_START_TEST (test_still_camera_passes_unchanged)
{
  /* A textured scene that does not move: at the defaults no correction and
   * no zoom, so not even a resampling (a fixed crop zoom would blur it). */
  cv::Mat still;
  stableflow::render_view (scene (), stableflow::Similarity (),
      cv::Size (160, 120), still);
  check_passes_unchanged ("", still);
}

GST_END_TEST;

/* The output pixels of frame `out` (luma) that its correction and zoom
 * leave with no input pixel, more than a pixel inside the uncovered area. */
static std::vector < cv::Point >
uncovered_pixels (GstBuffer * out, const cv::Size & size)
{
  stableflow::Similarity c;
  c.dx = figure (out, "correction-dx");
  c.dy = figure (out, "correction-dy");
  c.angle = figure (out, "correction-angle") * G_PI / 180.0;
  const cv::Matx23d m = stableflow::plane_warp_matrix (c, figure (out,
          "zoom"), size, size);
  cv::Matx23d inverse;
  cv::invertAffineTransform (m, inverse);
  std::vector < cv::Point > points;
  for (int y = 0; y < size.height; y += 2)
    for (int x = 0; x < size.width; x += 2) {
      const double sx = inverse (0, 0) * x + inverse (0, 1) * y + inverse (0, 2);
      const double sy = inverse (1, 0) * x + inverse (1, 1) * y + inverse (1, 2);
      if (sx < -1.5 || sy < -1.5 || sx > size.width + 0.5
          || sy > size.height + 0.5)
        points.push_back (cv::Point (x, y));
    }
  return points;
}

/* `ceiling`: the zoom border=fill stops at under `settings`; `above`: a
 * zoom the test's shake must take it past (its ceiling is not a lower one). */
static void
check_fills_what_the_zoom_leaves_uncovered (GstVideoFormat format,
    const gchar * settings, double ceiling, double above)
{
  /* Shake of 8 px RMS and 1.5 degrees: more than a zoom of 1.11 covers. */
  GstVideoInfo info = video_info (format, 320, 180);
  GstHarness *h = harness_for (&info, settings);
  stableflow::ShakeSettings shake;
  shake.seed = 4;
  shake.translation = 8.0;
  shake.rotation = 1.5;
  const stableflow::ShakeGenerator generator (shake);
  Pictures p;
  for (guint i = 0; i < 90; ++i)
    p.push_back (view_of (scene (), generator.at (i / FPS), &info));
  std::vector < GstBuffer * >out = stabilize_pictures (h, &info, p);
  fail_unless_equals_int (out.size (), 90);
  guint filled_frames = 0;
  double largest = 0.0;
  cv::Mat previous = luma_of (out[0], &info);
  for (guint i = 1; i < out.size (); ++i) {
    const cv::Mat luma = luma_of (out[i], &info);
    largest = std::max (largest, figure (out[i], "zoom"));
    fail_unless (figure (out[i], "zoom") <= ceiling + 1e-9,
        "frame %u: zoom %.4f", i, figure (out[i], "zoom"));
    const std::vector < cv::Point > holes = uncovered_pixels (out[i],
        cv::Size (320, 180));
    if (!holes.empty ()) {
      ++filled_frames;
      fail_unless (figure (out[i], "uncovered") > 0.0, "frame %u", i);
      /* What the previous output showed there, not black, not the edge. */
      for (const cv::Point & q:holes)
        fail_unless_equals_int (luma.at < guint8 > (q), previous.at < guint8 >
            (q));
    }
    previous = luma;
  }
  GST_INFO ("%u of %u frames had pixels filled", filled_frames,
      (guint) out.size ());
  fail_unless (filled_frames > 5, "the test's shake uncovers too little: %u "
      "frames", filled_frames);
  fail_unless (largest > above, "the zoom stayed at %.4f", largest);
  unref_all (out);
  gst_harness_teardown (h);
}

GST_START_TEST (test_the_default_fills_what_the_zoom_leaves_uncovered)
{
  /* The harness is live: the default is the plan, which looks beyond the
   * frames it holds and stops its zoom at 1.11; the physics at 1.075. */
  check_fills_what_the_zoom_leaves_uncovered (GST_VIDEO_FORMAT_GRAY8, "",
      stableflow::kPredictedFillZoomCeiling, stableflow::kFillZoomCeiling);
  check_fills_what_the_zoom_leaves_uncovered (GST_VIDEO_FORMAT_I420, "",
      stableflow::kPredictedFillZoomCeiling, stableflow::kFillZoomCeiling);
  check_fills_what_the_zoom_leaves_uncovered (GST_VIDEO_FORMAT_I420,
      "smoother=physics", stableflow::kFillZoomCeiling, 1.05);
}

GST_END_TEST;

/* `ceiling`: the largest zoom border=zoom may use under `settings`. */
static void
check_zoom_covers_every_correction (const gchar * settings, double ceiling)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_I420, 320, 180);
  GstHarness *h = harness_for (&info, settings);
  Pictures p;
  for (guint i = 0; i < 60; ++i) {
    stableflow::Similarity camera = shake_at (i);
    camera.angle = 0.012 * std::sin (i * 0.9);  /* about 0.7 degrees */
    cv::Mat view;
    stableflow::render_view (scene (), camera, cv::Size (320, 180), view);
    p.push_back (view);
  }
  std::vector < GstBuffer * >out = stabilize_pictures (h, &info, p);
  /* The first frame may start at any zoom: nothing was shown before it. */
  double previous = figure (out[0], "zoom"), largest = 1.0;
  for (guint i = 0; i < out.size (); ++i) {
    stableflow::Similarity c;
    c.dx = figure (out[i], "correction-dx");
    c.dy = figure (out[i], "correction-dy");
    c.angle = figure (out[i], "correction-angle") * G_PI / 180.0;
    const double zoom = figure (out[i], "zoom");
    /* Enough for this frame's correction (no border shows)... */
    fail_unless (zoom >= stableflow::needed_zoom (c, 320, 180,
            ceiling) - 1e-9, "frame %u: zoom %.4f leaves a border", i, zoom);
    /* ...never more than the fixed crop, and no jumps. */
    fail_unless (zoom <= ceiling + 1e-9);
    fail_unless (std::fabs (zoom - previous) < 0.01,
        "frame %u: zoom jumps from %.4f to %.4f", i, previous, zoom);
    previous = zoom;
    largest = std::max (largest, zoom);
  }
  fail_unless (largest > 1.01, "the test's shake asks for no zoom");
  unref_all (out);
  gst_harness_teardown (h);
}

GST_START_TEST (test_the_zoom_covers_every_correction)
{
  /* The physics: the fixed crop of its bounds (max-shift 5%, 2 degrees). */
  const stableflow::CorrectionLimits limits =
      stableflow::correction_limits (320, 180, 0.05, 2.0,
      stableflow::MotionModel::kRigid);
  check_zoom_covers_every_correction ("smoother=physics border=zoom",
      stableflow::crop_zoom (limits, 320, 180));
  /* The plan (the default): the zoom of the crop it advertises. */
  GstElement *element = gst_element_factory_make ("stableflow", NULL);
  GParamSpec *crop = g_object_class_find_property (G_OBJECT_GET_CLASS (element),
      "crop");
  const double default_crop =
      g_value_get_double (g_param_spec_get_default_value (crop));
  gst_object_unref (element);
  check_zoom_covers_every_correction ("border=zoom",
      stableflow::PathPlanner::crop_zoom (default_crop));
}

GST_END_TEST;

/* The corrections of `from` .. `from + count - 1` in `out` are those of a
 * stream that begins at `from`: a new scene owes nothing to the old one. */
static void
check_starts_afresh (const std::vector < GstBuffer * >&out,
    const Pictures & pictures, const GstVideoInfo * info, guint from,
    guint count)
{
  GstHarness *fresh = harness_for (info);
  std::vector < GstBuffer * >alone = stabilize_pictures (fresh, info,
      Pictures (pictures.begin () + from, pictures.end ()));
  for (guint i = 0; i < count; ++i) {
    const double dx = figure (out[from + i], "correction-dx") -
        figure (alone[i], "correction-dx");
    const double dy = figure (out[from + i], "correction-dy") -
        figure (alone[i], "correction-dy");
    fail_unless (std::hypot (dx, dy) < 0.5,
        "frame %u: correction %.2f px away from a fresh start's", from + i,
        std::hypot (dx, dy));
  }
  unref_all (alone);
  gst_harness_teardown (fresh);
}

GST_START_TEST (test_scene_cut_restarts_the_path)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_I420, 320, 240);
  GstHarness *h = harness_for (&info);
  const guint cut = 40, n = 70;
  const Pictures pictures = spliced_scenes (&info, cut, n);
  std::vector < GstBuffer * >out = stabilize_pictures (h, &info, pictures);
  for (guint i = 0; i < n; ++i)
    fail_unless_equals_int (int_figure (out[i], "scene-cut"), i == cut);
  /* The old scene needed a large correction when it ended; the new one
   * starts as a stream of its own would, not from what the old one left. */
  fail_unless (correction_size (out[cut - 1]) > 5.0,
      "the test's step is too small: %.2f", correction_size (out[cut - 1]));
  check_starts_afresh (out, pictures, &info, cut, 10);
  fail_unless_equals_int (int_figure (out[cut], "motion-valid"), 0);
  unref_all (out);
  gst_harness_teardown (h);
}

GST_END_TEST;

static cv::Mat
flat (const GstVideoInfo * info, guint8 level)
{
  return cv::Mat (GST_VIDEO_INFO_HEIGHT (info), GST_VIDEO_INFO_WIDTH (info),
      CV_8U, cv::Scalar (level));
}

/* The shaken scene with the camera panning 1 px a frame from frame 45 to
 * 120, then still again. */
static Pictures
shaken_pan (const GstVideoInfo * info, guint n)
{
  Pictures p;
  for (guint i = 0; i < n; ++i) {
    stableflow::Similarity camera = shake_at (i);
    camera.dx += CLAMP ((gint) i - 45, 0, 75);
    p.push_back (view_of (scene (), camera, info));
  }
  return p;
}

/* How far the output strays from the camera's intent: the mean correction
 * over frames [from, to), where the shake averages out and the lag (or the
 * overshoot) remains. */
static double
mean_correction_dx (const std::vector < GstBuffer * >&out, guint from,
    guint to)
{
  double sum = 0.0;
  for (guint i = from; i < to; ++i)
    sum += figure (out[i], "correction-dx");
  return sum / (to - from);
}

/* The largest such mean over half a second, from frame `from` on. */
static double
largest_slow_correction_dx (const std::vector < GstBuffer * >&out,
    guint from)
{
  double largest = 0.0;
  for (guint i = from; i + 15 <= out.size (); ++i)
    largest = std::max (largest, std::fabs (mean_correction_dx (out, i,
                i + 15)));
  return largest;
}

GST_START_TEST (test_the_follower_keeps_up_with_a_pan)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 320, 240);
  const Pictures pictures = shaken_pan (&info, 180);
  double lag[2], after[2];
  /* The follower is the physics' (the live default is the plan). */
  const gchar *settings[2] = { "smoother=physics",
    "smoother=physics k-follow=0"
  };
  for (int run = 0; run < 2; ++run) {
    GstHarness *h = harness_for (&info, settings[run]);
    std::vector < GstBuffer * >out = stabilize_pictures (h, &info, pictures);
    lag[run] = std::fabs (mean_correction_dx (out, 60, 120));
    after[run] = largest_slow_correction_dx (out, 121);
    unref_all (out);
    gst_harness_teardown (h);
  }
  GST_INFO ("lag during the pan %.2f px (%.2f with k-follow=0), after it "
      "%.2f px (%.2f)", lag[0], lag[1], after[0], after[1]);
  /* The property reaches the core: the physics trails the pan by far less
   * than the smoothing spring alone (which runs into the 16 px bound on the
   * correction: measured 3.1 against 15.1 px), and swing past its stop,
   * abrupt here, by less (6.5 against 12.5 px). */
  fail_unless (lag[0] < 0.5 * lag[1], "lag %.2f px, %.2f without the "
      "follower", lag[0], lag[1]);
  fail_unless (after[0] < 0.67 * after[1], "after the pan %.2f px, %.2f "
      "without the follower", after[0], after[1]);
}

GST_END_TEST;

/* The shake, and a sway of `amplitude` px at `hz`: a camera on a mast
 * (5 px, 0.4 Hz), a walker (6 px, 1.1 Hz). */
static Pictures
swaying (const GstVideoInfo * info, guint n, double amplitude, double hz)
{
  Pictures p;
  for (guint i = 0; i < n; ++i) {
    stableflow::Similarity camera = shake_at (i);
    camera.dx += amplitude * sin (2 * G_PI * hz * i / FPS);
    p.push_back (view_of (scene (), camera, info));
  }
  return p;
}

/* How far the output moves over frames [from, to): the range of the
 * measured path plus the correction (the output's own path). */
static double
output_range_x (const std::vector < GstBuffer * >&out, guint from, guint to)
{
  double lo = G_MAXDOUBLE, hi = -G_MAXDOUBLE;
  for (guint i = from; i < to; ++i) {
    const double x = figure (out[i], "measured-x") + figure (out[i],
        "correction-dx");
    lo = std::min (lo, x);
    hi = std::max (hi, x);
  }
  return hi - lo;
}

GST_START_TEST (test_the_tripod_mode_holds_a_swaying_mast_still)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 320, 240);
  const guint n = 300;
  const Pictures pictures = swaying (&info, n, 5.0, 0.4);
  double range[2];
  const gchar *settings[3] = { "smoother=physics", "tripod=true", "" };
  double range_default = 0.0;
  for (int run = 0; run < 3; ++run) {
    GstHarness *h = harness_for (&info, settings[run]);
    std::vector < GstBuffer * >out = stabilize_pictures (h, &info, pictures);
    fail_unless_equals_int (out.size (), n);
    /* From 6 s on: the tripod settles from its first guess (the mean of
     * the first frames, off the sway's centre) over the first seconds. */
    const double moved = output_range_x (out, 180, n);
    if (run < 2)
      range[run] = moved;
    else
      range_default = moved;
    unref_all (out);
    gst_harness_teardown (h);
  }
  GST_INFO ("the output moves over %.2f px with the physics, %.2f px with "
      "tripod=true (%.2f px at the live default, the plan)", range[0],
      range[1], range_default);
  /* The physics takes a sway this slow for intended motion and follows
   * most of its 10 px; the tripod holds the view (measured: 11.17 px
   * against 0.82). */
  fail_unless (range[0] > 6.0, "the physics moved %.2f px", range[0]);
  fail_unless (range[1] < 0.25 * range[0], "tripod=true moved %.2f px, "
      "the physics %.2f px", range[1], range[0]);
  /* The live plan holds much of the sway (it comes back), the tripod more
   * (measured: 4.33 px against 0.82). */
  fail_unless (range[1] < 0.5 * range_default, "tripod=true moved %.2f px, "
      "the live default %.2f px", range[1], range_default);
}

GST_END_TEST;

/* A still camera, and from frame 30 an object as large as half the view
 * crossing it at 2.5 px a frame. */
static Pictures
still_camera_with_crossing_object (const GstVideoInfo * info, guint n)
{
  static const cv::Mat object = stableflow::make_texture (cv::Size (160, 240),
      12);
  const cv::Mat background = view_of (scene (), stableflow::Similarity (), info);
  const cv::Rect view (0, 0, background.cols, background.rows);
  Pictures p;
  for (guint i = 0; i < n; ++i) {
    cv::Mat picture = background.clone ();
    const int x = i < 30 ? view.width : (int) (view.width - 2.5 * (i - 30));
    const cv::Rect at = cv::Rect (x, 0, object.cols, object.rows) & view;
    if (at.area () > 0)
      object (at - cv::Point (x, 0)).copyTo (picture (at));
    p.push_back (picture);
  }
  return p;
}

GST_START_TEST (test_an_untold_still_camera_is_held_while_an_object_crosses)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 320, 240);
  const guint n = 110;
  const Pictures pictures = still_camera_with_crossing_object (&info, n);
  const gchar *settings[2] = { "", "auto-tripod=false" };
  for (int run = 0; run < 2; ++run) {
    GstHarness *h = harness_for (&info, settings[run]);
    std::vector < GstBuffer * >out = stabilize_pictures (h, &info, pictures);
    guint held = 0;
    double change = 0.0;
    for (guint i = 30; i < n; ++i) {
      held += int_figure (out[i], "held-still");
      change += std::hypot (figure (out[i], "correction-dx") -
          figure (out[i - 1], "correction-dx"),
          figure (out[i], "correction-dy") - figure (out[i - 1],
              "correction-dy"));
    }
    change /= n - 30;
    GST_INFO ("%s: %u of %u frames held, correction change %.4f px a frame",
        settings[run], held, n - 30, change);
    if (run == 0) {
      /* The camera did not move: nothing may be added while it is held. */
      fail_unless_equals_int (held, n - 30);
      fail_unless (change < 0.01, "correction change %.4f px a frame", change);
    } else {
      /* Frame to frame, the object is followed: the measure sees it
       * (measured: 0.44 px a frame). */
      fail_unless_equals_int (held, 0);
      fail_unless (change > 0.05, "correction change %.4f px a frame",
          change);
    }
    unref_all (out);
    gst_harness_teardown (h);
  }
}

GST_END_TEST;

GST_START_TEST (test_featureless_frames_keep_the_correction_continuous)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 320, 240);
  GstHarness *h = harness_for (&info, "border=black");
  /* The shaken scene (a 12 px step just before the burst), 5 black, 5
   * overexposed, 5 mid-grey frames, the scene again. */
  Pictures p = spliced_scenes (&info, 30, 30);
  for (guint8 level:{
        0, 255, 128})
    for (guint i = 0; i < 5; ++i)
      p.push_back (flat (&info, level));
  for (guint i = 45; i < 60; ++i)
    p.push_back (shaken_view (&info, i));
  std::vector < GstBuffer * >out = stabilize_pictures (h, &info, p);
  fail_unless (correction_size (out[29]) > 3.0,
      "the test's step is too small: %.2f", correction_size (out[29]));
  for (guint i = 0; i < out.size (); ++i)
    fail_unless_equals_int (int_figure (out[i], "scene-cut"), 0);
  /* Through the burst and back into the scene the path holds: the
   * correction moves on smoothly (still settling after the step), by under
   * a pixel a frame. */
  for (guint i = 30; i <= 45; ++i) {
    const double step = std::hypot (figure (out[i], "correction-dx") -
        figure (out[i - 1], "correction-dx"), figure (out[i],
            "correction-dy") - figure (out[i - 1], "correction-dy"));
    fail_unless (step < 1.0, "frame %u: the correction jumps %.2f px", i,
        step);
  }
  unref_all (out);
  gst_harness_teardown (h);
}

GST_END_TEST;

GST_START_TEST (test_noise_frames_pass_and_the_scene_after_them_starts_afresh)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 320, 240);
  GstHarness *h = harness_for (&info);
  Pictures p;
  for (guint i = 0; i < 20; ++i)
    p.push_back (shaken_view (&info, i));
  for (guint i = 0; i < 10; ++i) {
    cv::Mat noise = flat (&info, 0);
    cv::RNG (i).fill (noise, cv::RNG::UNIFORM, 0, 256);
    p.push_back (noise);
  }
  for (guint i = 30; i < 50; ++i)
    p.push_back (shaken_view (&info, i));
  std::vector < GstBuffer * >out = stabilize_pictures (h, &info, p);
  /* Noise is a full-frame change, and so is the scene coming back: a cut
   * each, nothing in between; the path holds over the noise, and the scene
   * that comes back starts afresh. */
  for (guint i = 0; i < out.size (); ++i)
    fail_unless_equals_int (int_figure (out[i], "scene-cut"),
        i == 20 || i == 30);
  for (guint i = 20; i < 30; ++i)
    fail_unless (correction_size (out[i]) < 1.5,
        "frame %u: correction %.2f px over noise", i, correction_size (out[i]));
  check_starts_afresh (out, p, &info, 30, 10);
  unref_all (out);
  gst_harness_teardown (h);
}

GST_END_TEST;

/* Pushes `n` shaken frames of `info` from PTS index `start`, checking that
 * what comes out has the size and figures of these caps. */
static void
push_under_caps (GstHarness * h, const GstVideoInfo * info, guint start,
    guint n)
{
  gst_harness_set_src_caps (h, gst_video_info_to_caps (info));
  for (guint i = start; i < start + n; ++i)
    fail_unless_equals_int (gst_harness_push (h, make_frame (info,
                shaken_view (info, i), i)), GST_FLOW_OK);
}

static void
pull_under_caps (GstHarness * h, const GstVideoInfo * info, guint start,
    guint n)
{
  for (guint i = start; i < start + n; ++i) {
    GstBuffer *buf = gst_harness_pull (h);
    fail_unless (buf != NULL, "frame %u missing", i);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (buf), i * FRAME_DURATION);
    fail_unless_equals_uint64 (gst_buffer_get_size (buf),
        GST_VIDEO_INFO_SIZE (info));
    check_figures_finite (buf, i);
    /* The state restarted with the caps: frames count from 0 again. */
    fail_unless_equals_int (int_figure (buf, "frame"), i - start);
    gst_buffer_unref (buf);
  }
}

GST_START_TEST (test_resolution_and_format_change_mid_stream)
{
  const GstVideoInfo infos[] = {
    video_info (GST_VIDEO_FORMAT_GRAY8, 160, 120),
    video_info (GST_VIDEO_FORMAT_I420, 242, 138),
    video_info (GST_VIDEO_FORMAT_RGBA, 96, 200),
  };
  GstHarness *h = harness_for (&infos[0]);
  guint first = 0;
  for (const GstVideoInfo & info:infos) {
    push_under_caps (h, &info, first, 25);
    first += 25;
  }
  gst_harness_push_event (h, gst_event_new_eos ());
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), first);
  first = 0;
  for (const GstVideoInfo & info:infos) {
    pull_under_caps (h, &info, first, 25);
    first += 25;
  }
  gst_harness_teardown (h);
}

GST_END_TEST;

/* Frames go in with `pts` (and no DTS); each must come out, in order, with
 * its own PTS and finite figures. */
static void
check_timestamps_kept (const GstVideoInfo * info,
    const std::vector < GstClockTime > &pts)
{
  GstHarness *h = harness_for (info);
  for (guint i = 0; i < pts.size (); ++i) {
    GstBuffer *buf = make_frame (info, shaken_view (info, i), i);
    GST_BUFFER_PTS (buf) = pts[i];
    GST_BUFFER_DTS (buf) = GST_CLOCK_TIME_NONE;
    GST_BUFFER_DURATION (buf) = GST_CLOCK_TIME_NONE;
    fail_unless_equals_int (gst_harness_push (h, buf), GST_FLOW_OK);
  }
  gst_harness_push_event (h, gst_event_new_eos ());
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), pts.size ());
  for (guint i = 0; i < pts.size (); ++i) {
    GstBuffer *buf = gst_harness_pull (h);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (buf), pts[i]);
    fail_unless_equals_int (int_figure (buf, "frame"), i);
    check_figures_finite (buf, i);
    gst_buffer_unref (buf);
  }
  gst_harness_teardown (h);
}

GST_START_TEST (test_missing_irregular_and_backwards_timestamps)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 160, 120);
  const GstClockTime none = GST_CLOCK_TIME_NONE, ms = GST_MSECOND;
  /* No timestamps at all. */
  check_timestamps_kept (&info, std::vector < GstClockTime > (30, none));
  /* Variable rate (0/1): irregular steps, gaps, repeats, steps back, and
   * some missing. */
  GST_VIDEO_INFO_FPS_N (&info) = 0;
  GST_VIDEO_INFO_FPS_D (&info) = 1;
  std::vector < GstClockTime > pts;
  const GstClockTime steps[] = { 10 * ms, 45 * ms, 33 * ms, 0, 100 * ms };
  GstClockTime t = 0;
  for (guint i = 0; i < 40; ++i) {
    t += steps[i % 5];
    if (i % 11 == 7)
      t -= 80 * ms;             /* backwards */
    if (i == 20)
      t += 5 * GST_SECOND;      /* a stall */
    pts.push_back (i % 13 == 5 ? none : t);
  }
  check_timestamps_kept (&info, pts);
}

GST_END_TEST;

GST_START_TEST (test_odd_sizes_are_stabilized)
{
  struct
  {
    GstVideoFormat format;
    gint width, height;
    const gchar *settings;
    guint frames;
  } cases[] = {
    {GST_VIDEO_FORMAT_I420, 17, 9, "", 20},
    {GST_VIDEO_FORMAT_GRAY8, 9, 9, "", 20},
    {GST_VIDEO_FORMAT_RGB, 17, 9, "border=replicate", 20},
    {GST_VIDEO_FORMAT_NV12, 4097, 2161, "window=3", 6},
  };
  for (const auto & c:cases) {
    GstVideoInfo info = video_info (c.format, c.width, c.height);
    GstHarness *h = harness_for (&info, c.settings);
    Pictures p;
    for (guint i = 0; i < c.frames; ++i)
      p.push_back (view_of (scene (), shake_at (i), &info));
    std::vector < GstBuffer * >out = stabilize_pictures (h, &info, p);
    for (GstBuffer * b:out)
      fail_unless_equals_uint64 (gst_buffer_get_size (b),
          GST_VIDEO_INFO_SIZE (&info));
    unref_all (out);
    gst_harness_teardown (h);
  }
}

GST_END_TEST;

GST_START_TEST (test_smallest_size_taken)
{
  check_caps_taken ({
        "video/x-raw,format=I420,width=8,height=9,framerate=30/1",
        "video/x-raw,format=I420,width=9,height=8,framerate=30/1",
      }, "video/x-raw,format=I420,width=9,height=9,framerate=30/1");
}

GST_END_TEST;

/* A value of `property`'s own type, from its string form. */
static void
property_value (GstElement * element, const gchar * property,
    const gchar * text, GValue * value)
{
  GParamSpec *pspec = g_object_class_find_property (G_OBJECT_GET_CLASS
      (element), property);
  fail_unless (pspec != NULL, "no property %s", property);
  g_value_init (value, pspec->value_type);
  fail_unless (gst_value_deserialize (value, text), "%s=%s", property, text);
}

GST_START_TEST (test_every_property_changes_while_streaming)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_I420, 160, 120);
  GstHarness *h = harness_for (&info);
  /* Two threads a property, setting two values: it keeps flipping. */
  const gchar *flips[][3] = {
    {"k-rotation", "0.01", "1000"},
    {"k-follow", "0", "1000"},
    {"damping", "path", "rest"},
    {"tripod", "true", "false"},
    {"auto-tripod", "false", "true"},
    {"border", "black", "replicate"},
    {"border", "crop", "black"},
    {"border", "fill", "zoom"},
    {"max-angle", "0", "45"},
    {"fill-allowance", "0", "0.1"},
    {"analysis-width", "0", "64"},
    {"max-features", "10", "5000"},
    {"motion-model", "translation", "similarity"},
    {"denoise", "median", "gaussian"},
    {"post-messages", "true", "false"},
    {"warp", "affine-meta", "pixels"},
  };
  std::vector < GstHarnessThread * >threads;
  for (const auto & f:flips) {
    for (guint v = 1; v <= 2; ++v) {
      GValue value = G_VALUE_INIT;
      property_value (h->element, f[0], f[v], &value);
      threads.push_back (gst_harness_stress_property_start_full (h, f[0],
              &value, 200));
      g_value_unset (&value);
    }
  }
  push_shaken (h, &info, 60);
  for (GstHarnessThread * t:threads)
    gst_harness_stress_thread_stop (t);
  gst_harness_push_event (h, gst_event_new_eos ());
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 60);
  for (guint i = 0; i < 60; ++i) {
    GstBuffer *buf = gst_harness_pull (h);
    fail_unless_equals_uint64 (GST_BUFFER_PTS (buf), i * FRAME_DURATION);
    check_figures_finite (buf, i);
    gst_buffer_unref (buf);
  }
  gst_harness_teardown (h);
}

GST_END_TEST;

/* The numeric properties stableflow itself defines. */
static std::vector < GParamSpec * >
numeric_properties (void)
{
  GstElement *element = gst_element_factory_make ("stableflow", NULL);
  fail_unless (element != NULL);
  GObjectClass *klass = G_OBJECT_GET_CLASS (element);
  guint n = 0;
  GParamSpec **all = g_object_class_list_properties (klass, &n);
  std::vector < GParamSpec * >out;
  for (guint i = 0; i < n; ++i)
    if (all[i]->owner_type == G_TYPE_FROM_CLASS (klass) &&
        (G_IS_PARAM_SPEC_DOUBLE (all[i]) || G_IS_PARAM_SPEC_INT (all[i])))
      out.push_back (all[i]);
  g_free (all);
  gst_object_unref (element);   /* the class stays: the plugin is loaded */
  fail_unless (out.size () >= 8, "only %zu numeric properties", out.size ());
  return out;
}

/* "name=minimum" (or maximum) for one property. */
static std::string
extreme_setting (GParamSpec * pspec, bool maximum)
{
  gchar text[G_ASCII_DTOSTR_BUF_SIZE];
  if (G_IS_PARAM_SPEC_DOUBLE (pspec)) {
    GParamSpecDouble *d = G_PARAM_SPEC_DOUBLE (pspec);
    g_ascii_dtostr (text, sizeof text, maximum ? d->maximum : d->minimum);
  } else {
    GParamSpecInt *i = G_PARAM_SPEC_INT (pspec);
    g_snprintf (text, sizeof text, "%d", maximum ? i->maximum : i->minimum);
  }
  return std::string (pspec->name) + "=" + text;
}

/* Shaken frames through stableflow with `settings`: every frame out with
 * finite figures, the correction within the frame. */
static void
check_finite_with (const std::string & settings)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_I420, 160, 120);
  GstHarness *h = harness_for (&info, settings.c_str ());
  Pictures p;
  for (guint i = 0; i < 30; ++i)
    p.push_back (shaken_view (&info, i));
  std::vector < GstBuffer * >out = stabilize_pictures (h, &info, p);
  for (GstBuffer * b:out) {
    fail_unless (std::fabs (figure (b, "correction-dx")) <= 160,
        "%s: correction-dx %f", settings.c_str (), figure (b, "correction-dx"));
    fail_unless (figure (b, "zoom") >= 1.0, "%s", settings.c_str ());
  }
  unref_all (out);
  gst_harness_teardown (h);
}

GST_START_TEST (test_extreme_property_values_stay_finite)
{
  const std::vector < GParamSpec * >props = numeric_properties ();
  for (bool maximum:{
        false, true}) {
    std::string together;
    for (GParamSpec * pspec:props) {
      const std::string one = extreme_setting (pspec, maximum);
      check_finite_with (one);
      together += one + " ";
    }
    check_finite_with (together);
    check_finite_with (together + "motion-model=similarity damping=rest");
  }
}

GST_END_TEST;

/* The value just outside a numeric property's range, below or above. */
static void
outside_range (GParamSpec * pspec, bool above, GValue * value)
{
  g_value_init (value, pspec->value_type);
  if (G_IS_PARAM_SPEC_DOUBLE (pspec)) {
    GParamSpecDouble *d = G_PARAM_SPEC_DOUBLE (pspec);
    g_value_set_double (value, above ? d->maximum * 2 + 1 : d->minimum - 1);
  } else {
    GParamSpecInt *i = G_PARAM_SPEC_INT (pspec);
    g_value_set_int (value, above ? i->maximum + 1 : i->minimum - 1);
  }
}

GST_START_TEST (test_out_of_range_values_are_refused)
{
  GstElement *element = gst_element_factory_make ("stableflow", NULL);
  for (GParamSpec * pspec:numeric_properties ()) {
    for (bool above:{
          false, true}) {
      GValue before = G_VALUE_INIT, bad = G_VALUE_INIT, after = G_VALUE_INIT;
      g_value_init (&before, pspec->value_type);
      g_value_init (&after, pspec->value_type);
      g_object_get_property (G_OBJECT (element), pspec->name, &before);
      outside_range (pspec, above, &bad);
      ASSERT_WARNING (g_object_set_property (G_OBJECT (element), pspec->name,
              &bad));
      g_object_get_property (G_OBJECT (element), pspec->name, &after);
      fail_unless (gst_value_compare (&before, &after) == GST_VALUE_EQUAL,
          "%s took an out-of-range value", pspec->name);
      g_value_unset (&before);
      g_value_unset (&bad);
      g_value_unset (&after);
    }
  }
  gst_object_unref (element);
}

GST_END_TEST;


/* ---- the look-ahead and the plan ---- */

GST_START_TEST (test_the_lookahead_is_the_same_time_at_any_rate)
{
  /* lookahead=0.5 holds as many frames as half a second covers. */
  for (gint fps : {10, 25, 30, 60}) {
    GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 160, 120);
    GST_VIDEO_INFO_FPS_N (&info) = fps;
    GstHarness *h = harness_for (&info, "lookahead=0.5");
    gst_harness_push (h, make_frame (&info, shaken_view (&info, 0), 0));
    const guint64 frames = fps / 2;
    fail_unless_equals_uint64 (gst_harness_query_latency (h),
        frames * gst_util_uint64_scale_int (GST_SECOND, 1, fps));
    gst_harness_teardown (h);
  }
}

GST_END_TEST;

/* The latency stableflow adds in `videotestsrc is-live=... ! stableflow !
 * fakesink`: what the LATENCY query finds behind it less what it finds
 * in front of it. */
static GstClockTime
latency_behind (gboolean live)
{
  gchar *launch = g_strdup_printf ("videotestsrc is-live=%s num-buffers=300 "
      "pattern=ball ! video/x-raw,format=GRAY8,width=160,height=120,"
      "framerate=30/1 ! stableflow name=s ! fakesink sync=false",
      live ? "true" : "false");
  GstElement *pipeline = gst_parse_launch (launch, NULL);
  g_free (launch);
  fail_unless (pipeline != NULL);
  gst_element_set_state (pipeline, GST_STATE_PLAYING);
  fail_unless (gst_element_get_state (pipeline, NULL, NULL,
          10 * GST_SECOND) != GST_STATE_CHANGE_FAILURE);
  GstElement *s = gst_bin_get_by_name (GST_BIN (pipeline), "s");
  GstPad *src = gst_element_get_static_pad (s, "src");
  GstPad *sink = gst_element_get_static_pad (s, "sink");
  GstClockTime min[2];
  GstPad *pads[2] = { src, sink };
  for (int i = 0; i < 2; ++i) {
    GstQuery *q = gst_query_new_latency ();
    fail_unless (i == 0 ? gst_pad_query (pads[i], q) :
        gst_pad_peer_query (pads[i], q));
    gboolean upstream_live;
    gst_query_parse_latency (q, &upstream_live, &min[i], NULL);
    fail_unless_equals_int (upstream_live, live);
    gst_query_unref (q);
  }
  gst_object_unref (src);
  gst_object_unref (sink);
  gst_object_unref (s);
  gst_element_set_state (pipeline, GST_STATE_NULL);
  gst_object_unref (pipeline);
  return min[0] - min[1];
}

GST_START_TEST (test_a_file_is_planned_two_seconds_ahead_a_camera_a_quarter)
{
  fail_unless_equals_uint64 (latency_behind (FALSE), 60 * FRAME_DURATION);
  fail_unless_equals_uint64 (latency_behind (TRUE), 7 * FRAME_DURATION);
}

GST_END_TEST;

/* The output's own path in x, from phase correlation between consecutive
 * frames (the test's estimator, not the element's), and its shake: the RMS
 * of that path minus its centred 1 s moving average, the first and last
 * second left out. */
static double
own_sway (const std::vector < cv::Mat > &frames)
{
  std::vector < double >path (1, 0.0);
  for (size_t i = 1; i < frames.size (); ++i) {
    const cv::Rect centre (frames[i].cols / 4, frames[i].rows / 4,
        frames[i].cols / 2, frames[i].rows / 2);
    cv::Mat a, b;
    frames[i - 1] (centre).convertTo (a, CV_64F);
    frames[i] (centre).convertTo (b, CV_64F);
    path.push_back (path.back () + cv::phaseCorrelate (a, b).x);
  }
  double sum2 = 0.0;
  int count = 0;
  for (size_t i = FPS; i + FPS < path.size (); ++i) {
    double mean = 0.0;
    for (size_t j = i - FPS / 2; j <= i + FPS / 2; ++j)
      mean += path[j];
    mean /= FPS + 1;
    sum2 += (path[i] - mean) * (path[i] - mean);
    ++count;
  }
  return std::sqrt (sum2 / std::max (count, 1));
}

GST_START_TEST (test_the_plan_holds_a_walking_sway)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 320, 240);
  const guint n = 180;
  const Pictures pictures = swaying (&info, n, 6.0, 1.1);
  double left[3];
  /* The harness is a live source: the file's look-ahead is asked for. */
  const gchar *settings[3] = { "smoother=physics", "lookahead=2", "" };
  for (int run = 0; run < 3; ++run) {
    GstHarness *h = harness_for (&info, settings[run]);
    std::vector < GstBuffer * >out = stabilize_pictures (h, &info, pictures);
    fail_unless_equals_int (out.size (), n);
    std::vector < cv::Mat > frames;
    for (GstBuffer * b:out)
      frames.push_back (luma_of (b, &info));
    left[run] = own_sway (frames);
    unref_all (out);
    gst_harness_teardown (h);
  }
  const double input = own_sway (pictures);
  GST_INFO ("sway and shake left: input %.2f px, live physics %.2f px, "
      "planned 2 s ahead %.2f px, planned live (the default) %.2f px", input,
      left[0], left[1], left[2]);
  /* The live physics takes much of a sway this slow for intended motion;
   * the plan, seeing 2 s ahead, holds it within its crop. */
  fail_unless (left[1] < 0.2 * input, "the plan left %.2f of %.2f px",
      left[1], input);
  fail_unless (left[1] < 0.5 * left[0], "the plan left %.2f px, the live "
      "physics %.2f px", left[1], left[0]);
  /* Live, the plan sees 0.25 s and takes the camera to stay put beyond:
   * a sway, which comes back, is held better than by the physics
   * (measured: 0.33 against 0.46 px). */
  fail_unless (left[2] < 0.85 * left[0], "the live plan left %.2f px, the "
      "live physics %.2f px", left[2], left[0]);
}

GST_END_TEST;

/* ---- serialized events among held frames ---- */

/* What leaves stableflow's src pad, in order: "buffer N" (N the frame's
 * PTS in frames), "gap N", "tag TITLE", "custom NAME", "eos".  Caps,
 * segment and stream-start are left out. */
typedef std::vector < std::string > Downstream;

static GstPadProbeReturn
record_downstream (G_GNUC_UNUSED GstPad * pad, GstPadProbeInfo * info,
    gpointer data)
{
  Downstream *seen = (Downstream *) data;
  if (info->type & GST_PAD_PROBE_TYPE_BUFFER) {
    GstBuffer *buf = GST_PAD_PROBE_INFO_BUFFER (info);
    seen->push_back ("buffer " +
        std::to_string (GST_BUFFER_PTS (buf) / FRAME_DURATION));
    return GST_PAD_PROBE_OK;
  }
  GstEvent *ev = GST_PAD_PROBE_INFO_EVENT (info);
  switch (GST_EVENT_TYPE (ev)) {
    case GST_EVENT_GAP:{
      GstClockTime start;
      gst_event_parse_gap (ev, &start, NULL);
      seen->push_back ("gap " + std::to_string (start / FRAME_DURATION));
      break;
    }
    case GST_EVENT_TAG:{
      GstTagList *tags;
      gchar *title = NULL;
      gst_event_parse_tag (ev, &tags);
      gst_tag_list_get_string (tags, GST_TAG_TITLE, &title);
      seen->push_back (std::string ("tag ") + (title ? title : "?"));
      g_free (title);
      break;
    }
    case GST_EVENT_CUSTOM_DOWNSTREAM:
    case GST_EVENT_CUSTOM_DOWNSTREAM_OOB:
      seen->push_back (std::string ("custom ") +
          gst_structure_get_name (gst_event_get_structure (ev)));
      break;
    case GST_EVENT_EOS:
      seen->push_back ("eos");
      break;
    default:
      break;
  }
  return GST_PAD_PROBE_OK;
}

static void
watch_downstream (GstHarness * h, Downstream * seen)
{
  GstPad *src = gst_element_get_static_pad (h->element, "src");
  gst_pad_add_probe (src, (GstPadProbeType) (GST_PAD_PROBE_TYPE_BUFFER |
          GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM), record_downstream, seen, NULL);
  gst_object_unref (src);
}

/* Pushes frames first .. end - 1, each with its own PTS and view. */
static void
push_frames (GstHarness * h, const GstVideoInfo * info, guint first, guint end)
{
  for (guint i = first; i < end; ++i)
    fail_unless_equals_int (gst_harness_push (h, make_frame (info,
                shaken_view (info, i), i)), GST_FLOW_OK);
}

static std::string
joined (const Downstream & seen)
{
  std::string s;
  for (const std::string & item:seen)
    s += (s.empty ()? "" : ", ") + item;
  return s;
}

/* Fails unless `seen` is `expected`, showing both. */
static void
check_downstream (const Downstream & seen, const Downstream & expected,
    const gchar * when)
{
  fail_unless (seen == expected, "%s: downstream saw\n  %s\nexpected\n  %s",
      when, joined (seen).c_str (), joined (expected).c_str ());
}

/* "buffer first" .. "buffer end - 1" after what `into` holds. */
static void
expect_buffers (Downstream & into, guint first, guint end)
{
  for (guint i = first; i < end; ++i)
    into.push_back ("buffer " + std::to_string (i));
}

static GstEvent *
custom_event (const gchar * name, GstEventType type =
    GST_EVENT_CUSTOM_DOWNSTREAM)
{
  return gst_event_new_custom (type, gst_structure_new_empty (name));
}

static GstEvent *
tag_event (const gchar * title)
{
  return gst_event_new_tag (gst_tag_list_new (GST_TAG_TITLE, title, NULL));
}

/* A live source announces frames it lost (RTP packets that never came)
 * with a GAP while stableflow holds its 7 frames.  The frames before the
 * gap must reach downstream before it, and at once: were they kept for
 * the frames after the gap, they would come out after time moved on (a
 * synced sink drops them as late, a muxer sees time go back). */
GST_START_TEST (test_a_gap_comes_after_the_frames_before_it)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 160, 120);
  GstHarness *h = harness_for (&info);
  Downstream seen, expected;
  watch_downstream (h, &seen);

  push_frames (h, &info, 0, 20);
  expect_buffers (expected, 0, 13);
  check_downstream (seen, expected, "before the gap (7 frames held)");

  /* Frames 20 .. 24 lost. */
  fail_unless (gst_harness_push_event (h, gst_event_new_gap (20 *
              FRAME_DURATION, 5 * FRAME_DURATION)));
  expect_buffers (expected, 13, 20);
  expected.push_back ("gap 20");
  check_downstream (seen, expected, "right after the gap");

  push_frames (h, &info, 25, 45);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  expect_buffers (expected, 25, 45);
  expected.push_back ("eos");
  check_downstream (seen, expected, "at the end");

  /* The path goes on across the gap (the figures count on, no restart),
   * and the motion between frame 19 and frame 25 is not taken as one
   * frame's shake. */
  fail_unless_equals_int (gst_harness_buffers_in_queue (h), 40);
  for (guint i = 0; i < 40; ++i) {
    GstBuffer *buf = gst_harness_pull (h);
    fail_unless_equals_int (int_figure (buf, "frame"), i);
    if (i == 20)
      fail_unless_equals_int (int_figure (buf, "motion-valid"), 0);
    if (i > 21)
      fail_unless (correction_size (buf) > 0.0, "frame %u uncorrected", i);
    gst_buffer_unref (buf);
  }
  gst_harness_teardown (h);
}

GST_END_TEST;

/* Tags and custom events keep their place among held frames: each comes
 * after the frames pushed before it and before the frames pushed after
 * it; EOS brings out the frames and events held, in order; an
 * out-of-band event overtakes the frames. */
GST_START_TEST (test_tags_and_custom_events_keep_their_place)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_I420, 160, 120);
  GstHarness *h = harness_for (&info);
  Downstream seen, expected;
  watch_downstream (h, &seen);

  push_frames (h, &info, 0, 10);
  fail_unless (gst_harness_push_event (h, tag_event ("from frame 10")));
  fail_unless (gst_harness_push_event (h, custom_event ("after-frame-9")));
  fail_unless (gst_harness_push_event (h, custom_event ("out-of-band",
              GST_EVENT_CUSTOM_DOWNSTREAM_OOB)));
  expect_buffers (expected, 0, 3);
  expected.push_back ("custom out-of-band");
  check_downstream (seen, expected, "with frames 3 .. 9 held");

  push_frames (h, &info, 10, 20);
  fail_unless (gst_harness_push_event (h, custom_event ("after-frame-19")));
  push_frames (h, &info, 20, 22);
  fail_unless (gst_harness_push_event (h, custom_event ("after-frame-21")));
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));
  expect_buffers (expected, 3, 10);
  expected.push_back ("tag from frame 10");
  expected.push_back ("custom after-frame-9");
  expect_buffers (expected, 10, 20);
  expected.push_back ("custom after-frame-19");
  expect_buffers (expected, 20, 22);
  expected.push_back ("custom after-frame-21");
  expected.push_back ("eos");
  check_downstream (seen, expected, "at the end");
  gst_harness_teardown (h);
}

GST_END_TEST;

/* A flush drops the frames held and the events among them; a tag among
 * them still describes the stream after the flush (tags are sticky), so it
 * goes out before the next frame. */
GST_START_TEST (test_flush_drops_the_events_held)
{
  GstVideoInfo info = video_info (GST_VIDEO_FORMAT_GRAY8, 160, 120);
  GstHarness *h = harness_for (&info);
  Downstream seen, expected;
  watch_downstream (h, &seen);

  push_frames (h, &info, 0, 10);
  fail_unless (gst_harness_push_event (h, custom_event ("flushed")));
  fail_unless (gst_harness_push_event (h, tag_event ("kept")));
  fail_unless (gst_harness_push_event (h, gst_event_new_flush_start ()));
  fail_unless (gst_harness_push_event (h, gst_event_new_flush_stop (TRUE)));
  GstSegment segment;
  gst_segment_init (&segment, GST_FORMAT_TIME);
  fail_unless (gst_harness_push_event (h, gst_event_new_segment (&segment)));
  push_frames (h, &info, 0, 3);
  fail_unless (gst_harness_push_event (h, gst_event_new_eos ()));

  expect_buffers (expected, 0, 3);
  expected.push_back ("tag kept");
  expect_buffers (expected, 0, 3);
  expected.push_back ("eos");
  check_downstream (seen, expected, "after the flush");
  gst_harness_teardown (h);
}

GST_END_TEST;

static Suite *
stableflow_suite (void)
{
  /* Two cases, each a test of its own in meson (CK_RUN_CASE picks one), so
   * that the slow runs (valgrind) use both cores. "formats": frame layouts,
   * sizes and caps; "general": everything else. */
  Suite *s = suite_create ("stableflow");
  TCase *formats = tcase_create ("formats");
  suite_add_tcase (s, formats);
  tcase_set_timeout (formats, 120);
  tcase_add_test (formats, test_every_format_is_stabilized);
  tcase_add_test (formats, test_tiny_frames);
  tcase_add_test (formats, test_padded_strides);
  tcase_add_test (formats, test_refuses_caps_it_cannot_take);
  tcase_add_test (formats, test_widest_and_tallest_frames);
  tcase_add_test (formats, test_resolution_and_format_change_mid_stream);
  tcase_add_test (formats, test_odd_sizes_are_stabilized);
  tcase_add_test (formats, test_smallest_size_taken);

  TCase *tc = tcase_create ("general");
  suite_add_tcase (s, tc);
  tcase_set_timeout (tc, 120);
  tcase_add_test (tc, test_shake_is_removed);
  tcase_add_test (tc, test_nothing_out_until_window_fills);
  tcase_add_test (tc, test_window_one_adds_no_delay);
  tcase_add_test (tc, test_latency_is_half_the_window);
  tcase_add_test (tc, test_latency_message_on_rate_change);
  tcase_add_test (tc, test_eos_drains_a_stream_shorter_than_the_window);
  tcase_add_test (tc, test_flush_drops_held_frames_and_resets);
  tcase_add_test (tc, test_a_gap_comes_after_the_frames_before_it);
  tcase_add_test (tc, test_tags_and_custom_events_keep_their_place);
  tcase_add_test (tc, test_flush_drops_the_events_held);
  tcase_add_test (tc, test_featureless_stream_passes_unchanged);
  tcase_add_test (tc, test_property_changes_while_streaming);
  tcase_add_test (tc, test_window_is_fixed_while_playing);
  tcase_add_test (tc, test_per_frame_figures);
  tcase_add_test (tc, test_short_buffer_passes_unchanged);
  tcase_add_test (tc, test_scene_cut_restarts_the_path);
  tcase_add_test (tc, test_featureless_frames_keep_the_correction_continuous);
  tcase_add_test (tc, test_the_follower_keeps_up_with_a_pan);
  tcase_add_test (tc,
      test_noise_frames_pass_and_the_scene_after_them_starts_afresh);
  tcase_add_test (tc, test_missing_irregular_and_backwards_timestamps);
  tcase_add_test (tc, test_every_property_changes_while_streaming);
  tcase_add_test (tc, test_extreme_property_values_stay_finite);
  tcase_add_test (tc, test_out_of_range_values_are_refused);
  tcase_add_test (tc, test_still_camera_passes_unchanged);
  tcase_add_test (tc, test_the_tripod_mode_holds_a_swaying_mast_still);
  tcase_add_test (tc,
      test_an_untold_still_camera_is_held_while_an_object_crosses);
  tcase_add_test (tc, test_the_zoom_covers_every_correction);
  tcase_add_test (tc, test_the_default_fills_what_the_zoom_leaves_uncovered);
  tcase_add_test (tc, test_the_lookahead_is_the_same_time_at_any_rate);
  tcase_add_test (tc,
      test_a_file_is_planned_two_seconds_ahead_a_camera_a_quarter);
  tcase_add_test (tc, test_the_plan_holds_a_walking_sway);

  /* check runs no test, and passes, for a case name it does not know: a
   * case renamed here but not in meson.build would go unseen. */
  const gchar *run_case = g_getenv ("CK_RUN_CASE");
  if (run_case != NULL && !suite_tcase (s, run_case))
    g_error ("CK_RUN_CASE=%s: no such case", run_case);
  return s;
}

GST_CHECK_MAIN (stableflow);
