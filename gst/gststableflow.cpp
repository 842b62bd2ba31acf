/* StableFlow video stabilizer element.
 * SPDX-License-Identifier: LGPL-2.1-or-later
 */
/**
 * SECTION:element-stableflow
 * @title: stableflow
 *
 * Removes camera shake from video in real time.  The camera's motion is
 * measured between consecutive frames (corners tracked by pyramidal
 * Lucas-Kanade, outliers rejected by RANSAC) and summed into a path; the
 * output's path is made from it over the frames ahead, and each frame is
 * warped by the difference, with a zoom that grows only as much as the
 * correction needs.
 *
 * How far ahead it looks is `lookahead`: 2 s where upstream is not live (a
 * file), 0.25 s where it is (a camera), as upstream's answer to the LATENCY
 * query says.  A path planner takes the smoothest path whose crop window,
 * `crop` of the frame smaller, stays inside every frame it can see,
 * following motion slower than `cutoff` and holding the rest, a walker's
 * sway included.  At a roll's peaks the window's corners may leave the
 * frame by up to `fill-allowance` of its width, where the plan finds it
 * worth it, and border=fill fills them from the previous output frame.
 * Live, it takes the camera to stay where it is beyond the frames it holds
 * (sway comes back) and, with border=fill, zooms at most 1.11 and fills
 * what a larger correction uncovers the same way.  The thesis'
 * physics runs when asked for (`smoother=physics`, or `k` and the other
 * properties only it uses set): a centred Gaussian smooths the path, a
 * virtual camera follows it on a critically damped spring whose damper is
 * guided by the path ahead (and pulled onto a stiffer spring, `k-follow`,
 * while it lags behind a pan by more than the shake); what a correction
 * beyond a zoom of 1.075 uncovers keeps what the previous output frame
 * showed there (`border`).  `tripod` holds a fixed camera's view still
 * instead, measuring the camera against its background, so that what moves
 * through the view is not followed.  Without it, a camera seen still for
 * half a second (15 frames) is measured that way until it moves
 * (`auto-tripod`).
 *
 * Output lags input by the look-ahead (as many frames as it covers at the
 * stream's rate), which the element reports in the LATENCY query; every
 * input frame comes out once, in order, with its own timestamps.
 * Serialized events (tags, custom events) keep their place among the
 * frames held: each goes out after the frames that came before it.  A GAP
 * (frames a live source lost) brings the frames held out at once, ahead of
 * it, and the path goes on after it.
 *
 * ## Example launch lines
 * |[
 * gst-launch-1.0 filesrc location=shaky.mp4 ! decodebin ! videoconvert ! stableflow ! videoconvert ! autovideosink
 * ]| Stabilizes a file with the default settings.
 * |[
 * gst-launch-1.0 v4l2src ! videoconvert ! stableflow lookahead=0.15 ! videoconvert ! autovideosink
 * ]| A webcam with less delay (4 frames at 30 fps).
 * |[
 * gst-launch-1.0 rtspsrc location=rtsp://cam/stream ! decodebin ! videoconvert ! stableflow k=1.9 ! videoconvert ! autovideosink
 * ]| The thesis' physics at its stiffness (a camera that pans often).
 * |[
 * gst-launch-1.0 rtspsrc location=rtsp://cam/stream ! decodebin ! videoconvert ! stableflow lookahead=1.5 crop=0.1 ! videoconvert ! autovideosink
 * ]| A live camera planned 1.5 s ahead, giving up at most 10% of the frame.
 * |[
 * gst-launch-1.0 filesrc location=shaky.mp4 ! decodebin ! videoconvert ! stableflow fill-allowance=0 ! videoconvert ! x264enc ! mp4mux ! filesink location=steady.mp4
 * ]| A file stabilized with no corner ever filled from an earlier frame.
 * |[
 * gst-launch-1.0 rtspsrc location=rtsp://mast-camera/stream ! decodebin ! videoconvert ! stableflow tripod=true ! videoconvert ! autovideosink
 * ]| A camera on a swaying mast: the view is held still.
 * |[
 * gst-launch-1.0 v4l2src ! videoconvert ! stableflow warp=affine-meta border=zoom ! glupload ! glimagesink
 * ]| The GPU warps: the pixels go on untouched, with the correction in a
 * GstVideoAffineTransformationMeta that the GL sink applies.
 */

#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include "gststableflow.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <exception>
#include <memory>
#include <optional>

#include "affine_meta.h"
#include "format_planes.h"
#include "frame_report.h"
#include "stableflow/stabilizer.h"
#include "stableflow/warper.h"

GST_DEBUG_CATEGORY_STATIC (gst_stableflow_debug);
#define GST_CAT_DEFAULT gst_stableflow_debug

enum
{
  PROP_0,
  PROP_K,
  PROP_K_ROTATION,
  PROP_K_FOLLOW,
  PROP_DAMPING,
  PROP_TRIPOD,
  PROP_AUTO_TRIPOD,
  PROP_WINDOW,
  PROP_SIGMA,
  PROP_BORDER,
  PROP_MAX_SHIFT,
  PROP_MAX_ANGLE,
  PROP_ANALYSIS_WIDTH,
  PROP_MAX_FEATURES,
  PROP_MOTION_MODEL,
  PROP_POST_MESSAGES,
  PROP_STATS_FILE,
  PROP_DENOISE,
  PROP_SMOOTHER,
  PROP_LOOKAHEAD,
  PROP_CROP,
  PROP_CUTOFF,
  PROP_FILL_ALLOWANCE,
  PROP_WARP,
};

static GstStableflowDamping
damping_from_anchor (stableflow::DamperAnchor anchor)
{
  switch (anchor) {
    case stableflow::DamperAnchor::kPath:
      return GST_STABLEFLOW_DAMPING_PATH;
    case stableflow::DamperAnchor::kRest:
      return GST_STABLEFLOW_DAMPING_REST;
    default:
      return GST_STABLEFLOW_DAMPING_INTENT;
  }
}

static stableflow::DamperAnchor
anchor_from_damping (GstStableflowDamping damping)
{
  switch (damping) {
    case GST_STABLEFLOW_DAMPING_PATH:
      return stableflow::DamperAnchor::kPath;
    case GST_STABLEFLOW_DAMPING_REST:
      return stableflow::DamperAnchor::kRest;
    default:
      return stableflow::DamperAnchor::kIntent;
  }
}

/* The defaults are the core's, so that the element and the library agree. */
static const stableflow::StabilizerSettings kDefaults;
#define DEFAULT_K kDefaults.spring.k
#define DEFAULT_K_ROTATION kDefaults.spring.k_rotation
#define DEFAULT_K_FOLLOW kDefaults.spring.k_follow
#define DEFAULT_DAMPING damping_from_anchor (kDefaults.spring.anchor)
#define DEFAULT_TRIPOD kDefaults.tripod
#define DEFAULT_AUTO_TRIPOD kDefaults.auto_tripod
#define DEFAULT_WINDOW 0
#define DEFAULT_SIGMA kDefaults.sigma
#define DEFAULT_BORDER GST_STABLEFLOW_BORDER_FILL
#define DEFAULT_MAX_SHIFT kDefaults.max_shift
#define DEFAULT_MAX_ANGLE kDefaults.max_angle
#define DEFAULT_ANALYSIS_WIDTH kDefaults.analysis_width
#define DEFAULT_MAX_FEATURES kDefaults.max_features
#define DEFAULT_MOTION_MODEL GST_STABLEFLOW_MOTION_RIGID
#define DEFAULT_POST_MESSAGES FALSE

#define DEFAULT_SMOOTHER GST_STABLEFLOW_SMOOTHER_AUTO
#define DEFAULT_LOOKAHEAD -1.0
#define DEFAULT_CROP kDefaults.crop
#define DEFAULT_CUTOFF kDefaults.cutoff_hz
#define DEFAULT_FILL_ALLOWANCE kDefaults.fill_allowance
#define DEFAULT_WARP GST_STABLEFLOW_WARP_PIXELS

#define MIN_K 0.01
/* 10 s at 60 fps: the longest look-ahead */
#define MAX_WINDOW 1201
#define MAX_LOOKAHEAD 10.0
/* lookahead=-1: how far ahead to look where upstream is live (a camera,
 * a network stream: a delay is seen) and where it is not (a file: only
 * the memory held counts).  At 30 fps the live one holds 7 frames. */
#define LIVE_LOOKAHEAD 0.25
#define FILE_LOOKAHEAD 2.0

/* Said by each property only the physics uses. */
#define PHYSICS_ONLY " (the physics: set before the stream starts, it " \
  "makes smoother=auto run the physics)"

/* The C++ state lives behind one pointer, created in init and deleted in
 * finalize, so the GObject instance stays a plain C struct. */
struct GstStableflowState
{
  std::unique_ptr < stableflow::Stabilizer > stabilizer;
  /* Input frames not yet output, with whether they mapped as video frames
   * (one that did not goes on unchanged). */
  struct Held
  {
    GstBuffer *buffer;
    bool mappable;
  };
  std::deque < Held > held;
  /* Serialized events that came while frames were held, each with how many
   * frames had come in before it: it goes downstream once as many have
   * gone out, so that it keeps its place among the frames. */
  struct HeldEvent
  {
    GstEvent *event;
    guint64 after_frames;
  };
  std::deque < HeldEvent > events;
  guint64 frames_in = 0, frames_out = 0;
  /* A GAP said frames are missing: the next one does not follow the last
   * one seen. */
  bool after_gap = false;
  std::optional < stableflow::FrameResult > current;  /* being rendered */
  stableflow::PreviousFrameFill fill;  /* border=fill's last output */
  GstClockTime reported_latency = GST_CLOCK_TIME_NONE;
  /* What the LATENCY query last answered for stableflow itself (from any
   * thread; before caps an estimate): a configuration that differs posts a
   * latency message so that the pipeline asks again. */
  std::atomic < GstClockTime > answered_latency { GST_CLOCK_TIME_NONE };
  /* Frames of delay of the configured stabilizer, -1 before caps: read by
   * the LATENCY query from any thread, written by the streaming thread. */
  std::atomic < int >delay_frames { -1 };
  /* Chosen at caps: the window in frames (its half the frames held) and
   * the smoother, from the properties, the frame rate and whether
   * upstream is live. */
  int window = 15;
  stableflow::Smoother smoother = stableflow::Smoother::kPhysics;
  bool live = false;
  bool seen_first_buffer = false;
  /* What downstream's answer to the ALLOCATION query said: it applies a
   * GstVideoAffineTransformationMeta itself (warp=auto). */
  std::atomic < bool >downstream_takes_affine_meta { false };
  FILE *stats = NULL;           /* the stats-file, open while running */
  bool stats_header_written = false;

  void drop_held ()
  {
    for (Held & h:held)
      gst_buffer_unref (h.buffer);
    held.clear ();
    frames_out = frames_in;
  }

  /* Drops the events held.  A sticky one (a tag, stream-start) still
   * describes the stream after a flush: it is stored on `srcpad`, to go out
   * before the next buffer, as a queue does on a flush. */
  void drop_events (GstPad * srcpad)
  {
    for (HeldEvent & e:events) {
      if (srcpad && GST_EVENT_IS_STICKY (e.event) &&
          GST_EVENT_TYPE (e.event) != GST_EVENT_SEGMENT &&
          GST_EVENT_TYPE (e.event) != GST_EVENT_EOS)
        gst_pad_store_sticky_event (srcpad, e.event);
      gst_event_unref (e.event);
    }
    events.clear ();
  }
};

struct _GstStableflow
{
  GstVideoFilter parent;

  /* properties, under the object lock */
  gdouble k;
  gdouble k_rotation;
  gdouble k_follow;
  GstStableflowDamping damping;
  gboolean tripod;
  gboolean auto_tripod;
  gint window;
  gdouble sigma;
  GstStableflowBorder border;
  gdouble max_shift;
  gdouble max_angle;
  gint analysis_width;
  gint max_features;
  GstStableflowMotionModel motion_model;
  gboolean post_messages;
  gchar *stats_file;
  GstStableflowDenoise denoise;
  GstStableflowSmoother smoother;
  /* A property only the physics uses was set: smoother=auto runs it. */
  gboolean physics_asked;
  gdouble lookahead;
  gdouble crop;
  gdouble cutoff;
  gdouble fill_allowance;
  GstStableflowWarp warp;

  GstStableflowState *state;
};

/* Below 9 pixels a side a frame has room for hardly any corners (they keep
 * 4 pixels apart), so such caps are refused rather than passed through
 * untouched; so is interlaced video, whose fields the warp would mix.  At
 * most 32766 pixels a side: OpenCV's warp (remap) asserts that every side
 * is below SHRT_MAX. */
#define VIDEO_CAPS \
  "video/x-raw, format = (string) " STABLEFLOW_VIDEO_FORMATS ", " \
  "width = (int) [ 9, 32766 ], height = (int) [ 9, 32766 ], " \
  "framerate = (fraction) [ 0/1, MAX ], " \
  "interlace-mode = (string) progressive"

static GstStaticPadTemplate gst_stableflow_src_template =
GST_STATIC_PAD_TEMPLATE ("src", GST_PAD_SRC, GST_PAD_ALWAYS,
    GST_STATIC_CAPS (VIDEO_CAPS));
static GstStaticPadTemplate gst_stableflow_sink_template =
GST_STATIC_PAD_TEMPLATE ("sink", GST_PAD_SINK, GST_PAD_ALWAYS,
    GST_STATIC_CAPS (VIDEO_CAPS));

#define gst_stableflow_parent_class parent_class
G_DEFINE_TYPE (GstStableflow, gst_stableflow, GST_TYPE_VIDEO_FILTER);
GST_ELEMENT_REGISTER_DEFINE (stableflow, "stableflow", GST_RANK_NONE,
    GST_TYPE_STABLEFLOW);

/* ---- enum types ---- */

/* Registers an enum type the first time it is asked for. */
static GType
register_enum_once (GType * type, const gchar * name, const GEnumValue * values)
{
  if (g_once_init_enter (type)) {
    GType t = g_enum_register_static (name, values);
    g_once_init_leave (type, t);
  }
  return *type;
}

#define GST_TYPE_STABLEFLOW_BORDER (gst_stableflow_border_get_type ())
static GType
gst_stableflow_border_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_STABLEFLOW_BORDER_BLACK, "Uncovered pixels are black", "black"},
    {GST_STABLEFLOW_BORDER_REPLICATE,
        "Uncovered pixels repeat the nearest edge pixel", "replicate"},
    {GST_STABLEFLOW_BORDER_CROP,
          "Fixed zoom that hides every border max-shift and max-angle allow",
        "crop"},
    {GST_STABLEFLOW_BORDER_ZOOM,
          "Zoom that grows only as much as the correction needs, easing in "
          "ahead of it and relaxing slowly (at most what crop uses)",
        "zoom"},
    {GST_STABLEFLOW_BORDER_FILL,
          "As zoom, up to crop's zoom under the plan on a file (nothing "
          "left uncovered), 1.11 under the plan live (90% of the frame "
          "kept), 1.075 under the physics (93%); pixels a larger correction "
          "uncovers keep what the previous output frame showed there",
        "fill"},
    {0, NULL, NULL},
  };
  return register_enum_once (&type, "GstStableflowBorder", values);
}

#define GST_TYPE_STABLEFLOW_MOTION_MODEL (gst_stableflow_motion_model_get_type ())
static GType
gst_stableflow_motion_model_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_STABLEFLOW_MOTION_TRANSLATION, "Translation only", "translation"},
    {GST_STABLEFLOW_MOTION_RIGID, "Translation and rotation", "rigid"},
    {GST_STABLEFLOW_MOTION_SIMILARITY, "Translation, rotation and scale",
        "similarity"},
    {0, NULL, NULL},
  };
  return register_enum_once (&type, "GstStableflowMotionModel", values);
}

#define GST_TYPE_STABLEFLOW_DAMPING (gst_stableflow_damping_get_type ())
static GType
gst_stableflow_damping_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_STABLEFLOW_DAMPING_PATH,
          "Damper resists motion relative to the measured path (follows pans)",
        "path"},
    {GST_STABLEFLOW_DAMPING_REST,
          "Damper resists absolute motion (smoother, trails pans)",
        "rest"},
    {GST_STABLEFLOW_DAMPING_INTENT,
          "Damper resists motion relative to a guide that follows the "
          "measured path half a window ahead, at the spring's own rate "
          "(smooth like rest, follows pans; at 15 fps and below path does "
          "better)",
        "intent"},
    {0, NULL, NULL},
  };
  return register_enum_once (&type, "GstStableflowDamping", values);
}

#define GST_TYPE_STABLEFLOW_DENOISE (gst_stableflow_denoise_get_type ())
static GType
gst_stableflow_denoise_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_STABLEFLOW_DENOISE_NONE, "No denoising", "none"},
    {GST_STABLEFLOW_DENOISE_MEDIAN, "3x3 median (salt and pepper noise)",
        "median"},
    {GST_STABLEFLOW_DENOISE_GAUSSIAN, "Gaussian blur, sigma 1 (AWGN)",
        "gaussian"},
    {GST_STABLEFLOW_DENOISE_BILATERAL, "Bilateral filter (edge-preserving)",
        "bilateral"},
    {GST_STABLEFLOW_DENOISE_NLMEANS,
        "Non-local means (strong AWGN; slow)", "nlmeans"},
    {0, NULL, NULL},
  };
  return register_enum_once (&type, "GstStableflowDenoise", values);
}

#define GST_TYPE_STABLEFLOW_SMOOTHER (gst_stableflow_smoother_get_type ())
static GType
gst_stableflow_smoother_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_STABLEFLOW_SMOOTHER_AUTO,
          "The plan, at every look-ahead (it leaves less of real handheld "
          "shake than the physics, on files and live), unless k, k-rotation, "
          "k-follow, damping, sigma or max-shift is set: then the physics",
        "auto"},
    {GST_STABLEFLOW_SMOOTHER_PLAN,
          "The smoothest path over the look-ahead whose crop window stays "
          "inside every frame (crop)", "plan"},
    {GST_STABLEFLOW_SMOOTHER_PHYSICS,
          "The thesis' method: Gaussian, spring-damper virtual camera and "
          "follower (k, k-rotation, k-follow, damping, sigma, max-shift)",
        "physics"},
    {0, NULL, NULL},
  };
  return register_enum_once (&type, "GstStableflowSmoother", values);
}

#define GST_TYPE_STABLEFLOW_WARP (gst_stableflow_warp_get_type ())
static GType
gst_stableflow_warp_get_type (void)
{
  static GType type = 0;
  static const GEnumValue values[] = {
    {GST_STABLEFLOW_WARP_PIXELS, "Warp the pixels on the CPU", "pixels"},
    {GST_STABLEFLOW_WARP_AFFINE_META,
          "Leave the pixels alone and attach the correction as a "
          "GstVideoAffineTransformationMeta, for a GL sink (glimagesink, "
          "gtkglsink) to warp on the GPU", "affine-meta"},
    {GST_STABLEFLOW_WARP_AUTO,
          "affine-meta when downstream says in the ALLOCATION query that it "
          "applies the meta, pixels otherwise", "auto"},
    {0, NULL, NULL},
  };
  return register_enum_once (&type, "GstStableflowWarp", values);
}

/* ---- settings ---- */

static gint
odd_window (gint window)
{
  return (window % 2 == 0) ? window + 1 : window;
}

/* The look-ahead in seconds: the property, or its automatic value. */
static double
effective_lookahead (double lookahead, bool live)
{
  if (lookahead >= 0.0)
    return lookahead;
  return live ? LIVE_LOOKAHEAD : FILE_LOOKAHEAD;
}

/* The window the stabilizer runs with: `window` when set, else as many
 * frames ahead as the look-ahead covers at this rate (so that 10, 25, 30
 * and 60 fps look the same time ahead). */
static gint
effective_window (gint window, double lookahead_seconds, double fps)
{
  if (window > 0)
    return odd_window (window);
  const gint ahead = (gint) std::floor (lookahead_seconds * fps + 1e-6);
  return 2 * CLAMP (ahead, 0, (MAX_WINDOW - 1) / 2) + 1;
}

static stableflow::Smoother
effective_smoother (GstStableflowSmoother smoother, gboolean physics_asked)
{
  switch (smoother) {
    case GST_STABLEFLOW_SMOOTHER_PLAN:
      return stableflow::Smoother::kPlan;
    case GST_STABLEFLOW_SMOOTHER_PHYSICS:
      return stableflow::Smoother::kPhysics;
    default:
      /* The plan at every look-ahead: on the real clips at the live 0.25 s
       * it leaves less than the physics (docs/benchmarks.md); a pipeline
       * that sets k or another of the physics' own properties asks for the
       * physics. */
      return physics_asked ? stableflow::Smoother::kPhysics :
          stableflow::Smoother::kPlan;
  }
}

/* The caps' rate, 30 fps for a variable or unknown one (as the physics
 * assumes, see docs/usage.md). */
static double
rate_of (const GstVideoInfo * info)
{
  if (GST_VIDEO_INFO_FPS_N (info) > 0 && GST_VIDEO_INFO_FPS_D (info) > 0)
    return (double) GST_VIDEO_INFO_FPS_N (info) / GST_VIDEO_INFO_FPS_D (info);
  return 30.0;
}

/* Whether upstream is live, as its answer to the LATENCY query says; a
 * source that does not answer is taken as a file. */
static bool
upstream_is_live (GstStableflow * self)
{
  GstQuery *query = gst_query_new_latency ();
  gboolean live = FALSE;
  if (gst_pad_peer_query (GST_BASE_TRANSFORM_SINK_PAD (self), query))
    gst_query_parse_latency (query, &live, NULL, NULL);
  gst_query_unref (query);
  return live;
}

static_assert ((int) stableflow::Denoiser::kNlMeans ==
    GST_STABLEFLOW_DENOISE_NLMEANS, "denoise enums must match");

/* A consistent copy of the properties, taken under the lock once a frame. */
static stableflow::StabilizerSettings
gst_stableflow_snapshot (GstStableflow * self)
{
  stableflow::StabilizerSettings s;
  GST_OBJECT_LOCK (self);
  s.spring.k = self->k;
  s.spring.k_rotation = self->k_rotation;
  s.spring.k_follow = self->k_follow;
  s.spring.anchor = anchor_from_damping (self->damping);
  s.tripod = self->tripod;
  s.auto_tripod = self->auto_tripod;
  s.window = self->state->window;
  s.smoother = self->state->smoother;
  s.crop = self->crop;
  s.cutoff_hz = self->cutoff;
  s.fill_allowance = self->fill_allowance;
  s.sigma = self->sigma;
  switch (self->border) {
    case GST_STABLEFLOW_BORDER_BLACK:
      s.border = stableflow::BorderMode::kBlack;
      break;
    case GST_STABLEFLOW_BORDER_REPLICATE:
      s.border = stableflow::BorderMode::kReplicate;
      break;
    case GST_STABLEFLOW_BORDER_CROP:
      s.border = stableflow::BorderMode::kCrop;
      break;
    case GST_STABLEFLOW_BORDER_FILL:
      s.border = stableflow::BorderMode::kFill;
      break;
    default:
      s.border = stableflow::BorderMode::kZoom;
      break;
  }
  s.max_shift = self->max_shift;
  s.max_angle = self->max_angle;
  s.analysis_width = self->analysis_width;
  s.max_features = self->max_features;
  switch (self->motion_model) {
    case GST_STABLEFLOW_MOTION_TRANSLATION:
      s.model = stableflow::MotionModel::kTranslation;
      break;
    case GST_STABLEFLOW_MOTION_SIMILARITY:
      s.model = stableflow::MotionModel::kSimilarity;
      break;
    default:
      s.model = stableflow::MotionModel::kRigid;
      break;
  }
  s.denoise = static_cast < stableflow::Denoiser > (self->denoise);
  GST_OBJECT_UNLOCK (self);
  return s;
}

/* ---- latency ---- */

/* The caps' frame duration, or none for a variable or unknown rate. */
static std::optional < GstClockTime >
caps_frame_duration (const GstVideoInfo * info)
{
  if (GST_VIDEO_INFO_FPS_N (info) > 0 && GST_VIDEO_INFO_FPS_D (info) > 0)
    return gst_util_uint64_scale_int (GST_SECOND, GST_VIDEO_INFO_FPS_D (info),
        GST_VIDEO_INFO_FPS_N (info));
  return std::nullopt;
}

/* Variable or unknown rate: assume the same 30 fps the physics falls back
 * to (see docs/usage.md). */
static GstClockTime
latency_frame_duration (const GstVideoInfo * info)
{
  return caps_frame_duration (info).value_or (GST_SECOND / 30);
}

static GstClockTime
gst_stableflow_latency (GstStableflow * self)
{
  gint delay = self->state->delay_frames.load ();
  if (delay < 0) {
    /* Before caps: what the properties give at the caps' rate, or 30 fps,
     * for the live case (a latency query is a live pipeline's). */
    const double fps = rate_of (&GST_VIDEO_FILTER (self)->in_info);
    GST_OBJECT_LOCK (self);
    delay = (effective_window (self->window,
            effective_lookahead (self->lookahead, true), fps) - 1) / 2;
    GST_OBJECT_UNLOCK (self);
  }
  return delay * latency_frame_duration (&GST_VIDEO_FILTER (self)->in_info);
}

static gboolean
gst_stableflow_query (GstBaseTransform * trans, GstPadDirection direction,
    GstQuery * query)
{
  GstStableflow *self = GST_STABLEFLOW (trans);

  if (direction == GST_PAD_SRC && GST_QUERY_TYPE (query) == GST_QUERY_LATENCY) {
    if (!GST_BASE_TRANSFORM_CLASS (parent_class)->query (trans, direction,
            query))
      return FALSE;
    gboolean live;
    GstClockTime min, max;
    gst_query_parse_latency (query, &live, &min, &max);
    const GstClockTime ours = gst_stableflow_latency (self);
    self->state->answered_latency.store (ours);
    min += ours;
    if (GST_CLOCK_TIME_IS_VALID (max))
      max += ours;
    gst_query_set_latency (query, live, min, max);
    GST_DEBUG_OBJECT (self, "latency: ours %" GST_TIME_FORMAT ", total min %"
        GST_TIME_FORMAT, GST_TIME_ARGS (ours), GST_TIME_ARGS (min));
    return TRUE;
  }
  return GST_BASE_TRANSFORM_CLASS (parent_class)->query (trans, direction,
      query);
}

/* ---- calls into the core ---- */

/* OpenCV reports failures as C++ exceptions, which must not unwind through
 * GStreamer's C frames (that aborts the whole application): every call into
 * the core from a vfunc goes through here, and a failure becomes an element
 * error. */
template < typename F > static bool
gst_stableflow_guarded (GstStableflow * self, const gchar * what, F && f)
{
  try {
    f ();
    return true;
  }
  catch (const std::exception & e) {
    GST_ELEMENT_ERROR (self, STREAM, FAILED, ("Could not %s.", what),
        ("%s", e.what ()));
    return false;
  }
}

/* ---- caps ---- */

static gboolean
gst_stableflow_set_info (GstVideoFilter * filter, GstCaps * incaps,
    GstVideoInfo * in_info, G_GNUC_UNUSED GstCaps * outcaps,
    GstVideoInfo * out_info)
{
  GstStableflow *self = GST_STABLEFLOW (filter);
  GstStableflowState *st = self->state;

  if (GST_VIDEO_INFO_FORMAT (in_info) != GST_VIDEO_INFO_FORMAT (out_info) ||
      GST_VIDEO_INFO_WIDTH (in_info) != GST_VIDEO_INFO_WIDTH (out_info) ||
      GST_VIDEO_INFO_HEIGHT (in_info) != GST_VIDEO_INFO_HEIGHT (out_info)) {
    GST_ERROR_OBJECT (self, "input and output caps must match");
    return FALSE;
  }

  /* Held frames were drained in sink_event before the new caps arrived. */
  st->drop_held ();
  st->current.reset ();
  st->stabilizer.reset ();
  st->fill.reset ();
  st->live = upstream_is_live (self);
  const double fps = rate_of (in_info);
  GST_OBJECT_LOCK (self);
  const double lookahead = effective_lookahead (self->lookahead, st->live);
  st->window = effective_window (self->window, lookahead, fps);
  st->smoother = effective_smoother (self->smoother, self->physics_asked);
  const bool physics_asked = self->smoother == GST_STABLEFLOW_SMOOTHER_AUTO &&
      self->physics_asked;
  GST_OBJECT_UNLOCK (self);
  const stableflow::StabilizerSettings settings =
      gst_stableflow_snapshot (self);
  if (!gst_stableflow_guarded (self, "set up the stabilizer", [&] {
        st->stabilizer = std::make_unique < stableflow::Stabilizer >
            (GST_VIDEO_INFO_WIDTH (in_info), GST_VIDEO_INFO_HEIGHT (in_info),
            settings);}))
    return FALSE;
  st->seen_first_buffer = false;
  if (const auto duration = caps_frame_duration (in_info))
    st->stabilizer->set_nominal_frame_duration ((double) *duration / GST_SECOND);

  /* filter->in_info is set after this returns: compute from in_info. */
  st->delay_frames.store (st->stabilizer->delay_frames ());
  const GstClockTime latency =
      st->stabilizer->delay_frames () * latency_frame_duration (in_info);
  const GstClockTime answered = st->answered_latency.load ();
  if ((GST_CLOCK_TIME_IS_VALID (st->reported_latency) &&
          latency != st->reported_latency) ||
      (GST_CLOCK_TIME_IS_VALID (answered) && latency != answered)) {
    gst_element_post_message (GST_ELEMENT (self),
        gst_message_new_latency (GST_OBJECT (self)));
  }
  st->reported_latency = latency;

  GST_INFO_OBJECT (self, "configured for %" GST_PTR_FORMAT ", upstream %s, "
      "delay %d frames, smoother %s%s", incaps,
      st->live ? "live" : "not live", st->stabilizer->delay_frames (),
      st->smoother == stableflow::Smoother::kPlan ? "plan" : "physics",
      physics_asked ? " (a property of the physics was set)" : "");
  return TRUE;
}

/* ---- streaming ---- */

static GstFlowReturn
gst_stableflow_submit_input_buffer (GstBaseTransform * trans,
    gboolean is_discont, GstBuffer * input)
{
  GstStableflow *self = GST_STABLEFLOW (trans);
  GstStableflowState *st = self->state;

  GstFlowReturn ret =
      GST_BASE_TRANSFORM_CLASS (parent_class)->submit_input_buffer (trans,
      is_discont, input);
  if (ret != GST_FLOW_OK)
    return ret;
  GstBuffer *buffer = trans->queued_buf;
  trans->queued_buf = NULL;
  if (buffer == NULL)
    return GST_FLOW_OK;
  if (!st->stabilizer) {
    gst_buffer_unref (buffer);
    return GST_FLOW_NOT_NEGOTIATED;
  }

  const stableflow::StabilizerSettings settings =
      gst_stableflow_snapshot (self);

  std::optional < double >timestamp;
  if (GST_BUFFER_PTS_IS_VALID (buffer))
    timestamp = (double) GST_BUFFER_PTS (buffer) / GST_SECOND;
  const bool discontinuous = st->seen_first_buffer &&
      (st->after_gap || GST_BUFFER_FLAG_IS_SET (buffer,
          GST_BUFFER_FLAG_DISCONT));
  st->seen_first_buffer = true;
  st->after_gap = false;

  GstVideoFrame frame;
  stableflow::AnalysisInput input_plane;
  GstVideoInfo *info = &GST_VIDEO_FILTER (self)->in_info;
  const bool mapped = gst_video_frame_map (&frame, info, buffer, GST_MAP_READ);
  if (mapped) {
    input_plane.plane = stableflow_gst::plane_view (&frame, 0);
    input_plane.order =
        stableflow_gst::analysis_order (GST_VIDEO_INFO_FORMAT (info));
  } else {
    /* Too small or otherwise unmappable: it still goes through, unchanged
     * (an empty plane means motion unknown). */
    GST_WARNING_OBJECT (self, "could not map frame of %" G_GSIZE_FORMAT
        " bytes; passing it on unchanged", gst_buffer_get_size (buffer));
  }
  const bool pushed = gst_stableflow_guarded (self, "analyse a frame", [&] {
        st->stabilizer->update_settings (settings);
        st->stabilizer->push (input_plane, timestamp, discontinuous);});
  if (mapped)
    gst_video_frame_unmap (&frame);
  if (!pushed) {
    gst_buffer_unref (buffer);
    return GST_FLOW_ERROR;
  }

  st->held.push_back ({buffer, mapped});
  st->frames_in++;
  return GST_FLOW_OK;
}

/* Tells what was done to a frame: a meta on the buffer, and when asked an
 * element message and a CSV row. */
static void
gst_stableflow_report (GstStableflow * self,
    const stableflow::FrameResult & result, double warp_seconds,
    GstBuffer * outbuf)
{
  GstStableflowState *st = self->state;
  const std::vector < stableflow_gst::FrameField > fields =
      stableflow_gst::frame_fields (result, warp_seconds);
  GstStructure *s = stableflow_gst::frame_structure (fields,
      GST_BUFFER_PTS (outbuf));
  stableflow_gst::attach_frame_meta (outbuf, s);

  if (st->stats) {
    if (!st->stats_header_written) {
      stableflow_gst::write_csv_header (st->stats, fields);
      st->stats_header_written = true;
    }
    stableflow_gst::write_csv_row (st->stats, fields, GST_BUFFER_PTS (outbuf));
  }

  GST_OBJECT_LOCK (self);
  const gboolean post = self->post_messages;
  GST_OBJECT_UNLOCK (self);
  if (post)
    gst_element_post_message (GST_ELEMENT (self),
        gst_message_new_element (GST_OBJECT (self), s));
  else
    gst_structure_free (s);
}

/* Whether the corrections go downstream as a meta, for the GPU to warp,
 * rather than warped into the pixels. */
static bool
gst_stableflow_warps_on_gpu (GstStableflow * self)
{
  GST_OBJECT_LOCK (self);
  const GstStableflowWarp warp = self->warp;
  GST_OBJECT_UNLOCK (self);
  if (warp == GST_STABLEFLOW_WARP_AUTO)
    return self->state->downstream_takes_affine_meta.load ();
  return warp == GST_STABLEFLOW_WARP_AFFINE_META;
}

/* The input frame goes on with its pixels untouched, carrying `result` as
 * a GstVideoAffineTransformationMeta: the matrix the CPU warp applies to
 * the luma plane, in the meta's coordinates (affine_meta.h).  Takes the
 * reference to `input`. */
static GstFlowReturn
gst_stableflow_attach_correction (GstStableflow * self,
    const stableflow::FrameResult & result, GstBuffer * input,
    GstBuffer ** outbuf)
{
  const auto start = std::chrono::steady_clock::now ();
  const GstVideoInfo *info = &GST_VIDEO_FILTER (self)->in_info;
  const cv::Size frame_size (GST_VIDEO_INFO_WIDTH (info),
      GST_VIDEO_INFO_HEIGHT (info));
  gfloat matrix[16];
  stableflow_gst::affine_meta_matrix (stableflow::plane_warp_matrix
      (result.correction, result.zoom, frame_size, frame_size), frame_size,
      matrix);
  /* A meta needs a writable buffer; where upstream still holds the input,
   * the copy shares its memory, so no pixel is copied. */
  *outbuf = gst_buffer_make_writable (input);
  stableflow_gst::attach_affine_meta (*outbuf, matrix);
  /* What border=fill kept would be stale if the CPU warp came back. */
  self->state->fill.reset ();
  const double seconds = std::chrono::duration < double >
      (std::chrono::steady_clock::now () - start).count ();
  gst_stableflow_report (self, result, seconds, *outbuf);
  return GST_FLOW_OK;
}

/* Renders the oldest held frame with `result` into a new output buffer. */
static GstFlowReturn
gst_stableflow_render (GstStableflow * self,
    const stableflow::FrameResult & result, GstBuffer ** outbuf)
{
  GstBaseTransform *trans = GST_BASE_TRANSFORM (self);
  GstBaseTransformClass *klass = GST_BASE_TRANSFORM_GET_CLASS (trans);
  GstStableflowState *st = self->state;

  const GstStableflowState::Held oldest = st->held.front ();
  st->held.pop_front ();
  st->frames_out++;
  GstBuffer *input = oldest.buffer;

  /* A buffer that does not hold a whole frame goes on as it came. */
  if (!oldest.mappable) {
    *outbuf = input;
    return GST_FLOW_OK;
  }
  if (gst_stableflow_warps_on_gpu (self))
    return gst_stableflow_attach_correction (self, result, input, outbuf);

  /* The base class allocates from the negotiated pool and copies PTS, DTS,
   * duration, offsets, flags and metas from the input; GstVideoFilter's
   * transform maps both frames and calls transform_frame. */
  GstFlowReturn ret = klass->prepare_output_buffer (trans, input, outbuf);
  if (ret == GST_FLOW_OK) {
    st->current = result;
    const auto start = std::chrono::steady_clock::now ();
    ret = klass->transform (trans, input, *outbuf);
    const double warp_seconds = std::chrono::duration < double >
        (std::chrono::steady_clock::now () - start).count ();
    st->current.reset ();
    if (ret == GST_FLOW_OK) {
      gst_stableflow_report (self, result, warp_seconds, *outbuf);
    } else {
      gst_buffer_unref (*outbuf);
      *outbuf = NULL;
    }
  }
  gst_buffer_unref (input);
  return ret;
}

/* Sends downstream the held events whose frames before them have all gone
 * out (the base class pushed the last of them since the previous call). */
static void
gst_stableflow_release_events (GstStableflow * self)
{
  GstStableflowState *st = self->state;
  while (!st->events.empty () &&
      st->events.front ().after_frames <= st->frames_out) {
    GstEvent *event = st->events.front ().event;
    st->events.pop_front ();
    GST_LOG_OBJECT (self, "releasing %" GST_PTR_FORMAT, event);
    if (!GST_BASE_TRANSFORM_CLASS (parent_class)->sink_event (GST_BASE_TRANSFORM
            (self), event))
      GST_DEBUG_OBJECT (self, "an event held was not handled downstream");
  }
}

static GstFlowReturn
gst_stableflow_generate_output (GstBaseTransform * trans, GstBuffer ** outbuf)
{
  GstStableflow *self = GST_STABLEFLOW (trans);
  GstStableflowState *st = self->state;

  *outbuf = NULL;
  gst_stableflow_release_events (self);
  if (!st->stabilizer || st->held.empty ())
    return GST_FLOW_OK;
  std::optional < stableflow::FrameResult > result;
  if (!gst_stableflow_guarded (self, "smooth the camera path", [&] {
        result = st->stabilizer->pop ();}))
    return GST_FLOW_ERROR;
  if (!result)
    return GST_FLOW_OK;         /* the window is still filling */
  return gst_stableflow_render (self, *result, outbuf);
}

static GstFlowReturn
gst_stableflow_transform_frame (GstVideoFilter * filter, GstVideoFrame * in,
    GstVideoFrame * out)
{
  GstStableflow *self = GST_STABLEFLOW (filter);
  GstStableflowState *st = self->state;
  const stableflow::FrameResult & r = *st->current;
  const stableflow::BorderMode mode = st->stabilizer->settings ().border;
  const cv::Size frame_size (GST_VIDEO_FRAME_WIDTH (in),
      GST_VIDEO_FRAME_HEIGHT (in));

  const bool warped = gst_stableflow_guarded (self, "warp a frame", [&] {
        for (guint p = 0; p < GST_VIDEO_FRAME_N_PLANES (in); ++p) {
          const cv::Mat src = stableflow_gst::plane_view (in, p);
          cv::Mat dst = stableflow_gst::plane_view (out, p);
          const cv::Matx23d m = stableflow::plane_warp_matrix (r.correction,
              r.zoom, frame_size, src.size ());
          if (mode == stableflow::BorderMode::kFill) {
            st->fill.warp (p, src, dst, m, r.scene_cut || r.discontinuous);
          } else {
            /* Another border: what fill kept would be stale if it came
             * back. */
            st->fill.reset ();
            stableflow::warp_plane (src, dst, m, mode,
                stableflow_gst::black_fill (in->info.finfo, p));
          }
        }
      });
  return warped ? GST_FLOW_OK : GST_FLOW_ERROR;
}

/* Pushes every held frame downstream, each followed by the events that
 * came after it: the last frames are smoothed over the frames that exist.
 * The path goes on from there. */
static GstFlowReturn
gst_stableflow_push_held (GstStableflow * self)
{
  GstStableflowState *st = self->state;
  GstFlowReturn ret = GST_FLOW_OK;

  GST_DEBUG_OBJECT (self, "draining %zu frames", st->held.size ());
  gst_stableflow_release_events (self);
  while (st->stabilizer && !st->held.empty ()) {
    std::optional < stableflow::FrameResult > result;
    if (!gst_stableflow_guarded (self, "smooth the camera path", [&] {
          result = st->stabilizer->pop (true);})) {
      ret = GST_FLOW_ERROR;
      break;
    }
    if (!result)
      break;
    GstBuffer *outbuf = NULL;
    ret = gst_stableflow_render (self, *result, &outbuf);
    if (ret != GST_FLOW_OK)
      break;
    ret = gst_pad_push (GST_BASE_TRANSFORM_SRC_PAD (self), outbuf);
    if (ret != GST_FLOW_OK)
      break;
    gst_stableflow_release_events (self);
  }
  /* What a failed push left (flushing, an error downstream) is dropped,
   * with the stabilizer's record of it: held frames and the stabilizer's
   * pending ones must stay one for one. */
  if (st->stabilizer && st->stabilizer->pending () > 0)
    st->stabilizer->reset ();
  st->drop_held ();
  st->drop_events (GST_BASE_TRANSFORM_SRC_PAD (self));
  return ret;
}

/* End of stream, new caps, new segment: every held frame goes out, and the
 * next frame starts a new path. */
static GstFlowReturn
gst_stableflow_drain (GstStableflow * self)
{
  GstStableflowState *st = self->state;
  if (!st->stabilizer)
    return GST_FLOW_OK;
  const GstFlowReturn ret = gst_stableflow_push_held (self);
  st->stabilizer->reset ();
  st->fill.reset ();
  st->seen_first_buffer = false;
  return ret;
}

static void
gst_stableflow_flush (GstStableflow * self)
{
  GstStableflowState *st = self->state;
  st->drop_held ();
  st->drop_events (GST_BASE_TRANSFORM_SRC_PAD (self));
  st->after_gap = false;
  if (st->stabilizer)
    st->stabilizer->reset ();
  st->fill.reset ();
  st->seen_first_buffer = false;
}

static gboolean
gst_stableflow_sink_event (GstBaseTransform * trans, GstEvent * event)
{
  GstStableflow *self = GST_STABLEFLOW (trans);
  GstStableflowState *st = self->state;

  switch (GST_EVENT_TYPE (event)) {
    case GST_EVENT_EOS:
    case GST_EVENT_SEGMENT:
    case GST_EVENT_CAPS:
      /* Before the event goes on: frames held must come out ahead of it. */
      if (!st->held.empty ())
        gst_stableflow_drain (self);
      break;
    case GST_EVENT_GAP:
      /* Frames are missing (a live source lost them): the frames held come
       * out now, before the gap, rather than wait for frames after it and
       * come out after time moved on.  The path goes on; the next frame's
       * motion is unknown. */
      if (!st->held.empty ())
        gst_stableflow_push_held (self);
      st->after_gap = st->seen_first_buffer;
      break;
    case GST_EVENT_FLUSH_STOP:
      gst_stableflow_flush (self);
      break;
    default:
      /* Any other serialized event (a tag, a custom event) keeps its place
       * among the frames: it waits for those that came before it.  (Held
       * events never outlast the frames before them, so with no frame held
       * there is none to wait behind.) */
      if (GST_EVENT_IS_SERIALIZED (event) && !st->held.empty ()) {
        GST_LOG_OBJECT (self, "holding %" GST_PTR_FORMAT " behind %zu frames",
            event, st->held.size ());
        st->events.push_back ({event, st->frames_in});
        return TRUE;
      }
      break;
  }
  return GST_BASE_TRANSFORM_CLASS (parent_class)->sink_event (trans, event);
}

static gboolean
gst_stableflow_propose_allocation (GstBaseTransform * trans,
    GstQuery * decide_query, GstQuery * query)
{
  if (!GST_BASE_TRANSFORM_CLASS (parent_class)->propose_allocation (trans,
          decide_query, query))
    return FALSE;

  /* The window holds (window - 1) / 2 input buffers beyond the one being
   * processed: ask upstream's pool for that many more, so that it does not
   * starve while we hold them. */
  GstStableflow *self = GST_STABLEFLOW (trans);
  GST_OBJECT_LOCK (self);
  const gint configured = self->state->delay_frames.load ();
  const guint extra = (configured >= 0 ? configured :
      (effective_window (self->window, effective_lookahead (self->lookahead,
                  self->state->live), 30.0) - 1) / 2) + 1;
  GST_OBJECT_UNLOCK (self);
  for (guint i = 0; i < gst_query_get_n_allocation_pools (query); ++i) {
    GstBufferPool *pool = NULL;
    guint size, min, max;
    gst_query_parse_nth_allocation_pool (query, i, &pool, &size, &min, &max);
    min += extra;
    if (max != 0 && max < min)
      max = min;
    gst_query_set_nth_allocation_pool (query, i, pool, size, min, max);
    if (pool)
      gst_object_unref (pool);
  }
  if (gst_query_get_n_allocation_pools (query) == 0)
    gst_query_add_allocation_pool (query, NULL,
        GST_VIDEO_INFO_SIZE (&GST_VIDEO_FILTER (self)->in_info), extra, 0);
  return TRUE;
}

/* warp=auto: a GL sink (glimagesink, through glupload and glcolorconvert,
 * which pass the question on) lists the meta in its answer to the
 * ALLOCATION query when it applies it.  So does glvideomixer, which may
 * read the meta's y axis the other way (docs/usage.md). */
static gboolean
gst_stableflow_decide_allocation (GstBaseTransform * trans, GstQuery * query)
{
  GstStableflow *self = GST_STABLEFLOW (trans);
  const bool takes_meta = gst_query_find_allocation_meta (query,
      GST_VIDEO_AFFINE_TRANSFORMATION_META_API_TYPE, NULL);
  self->state->downstream_takes_affine_meta.store (takes_meta);
  GST_INFO_OBJECT (self, "downstream %s the affine transformation meta",
      takes_meta ? "applies" : "does not apply");
  return GST_BASE_TRANSFORM_CLASS (parent_class)->decide_allocation (trans,
      query);
}

static gboolean
gst_stableflow_start (GstBaseTransform * trans)
{
  GstStableflow *self = GST_STABLEFLOW (trans);
  GST_OBJECT_LOCK (self);
  gchar *path = g_strdup (self->stats_file);
  GST_OBJECT_UNLOCK (self);
  if (path && *path) {
    self->state->stats = fopen (path, "w");
    if (!self->state->stats) {
      GST_ELEMENT_ERROR (self, RESOURCE, OPEN_WRITE,
          ("Could not open \"%s\" for writing.", path), GST_ERROR_SYSTEM);
      g_free (path);
      return FALSE;
    }
    self->state->stats_header_written = false;
  }
  g_free (path);
  return TRUE;
}

static gboolean
gst_stableflow_stop (GstBaseTransform * trans)
{
  GstStableflow *self = GST_STABLEFLOW (trans);
  if (self->state->stats) {
    fclose (self->state->stats);
    self->state->stats = NULL;
  }
  self->state->drop_held ();
  self->state->drop_events (NULL);
  self->state->after_gap = false;
  self->state->stabilizer.reset ();
  self->state->fill.reset ();
  self->state->delay_frames.store (-1);
  self->state->downstream_takes_affine_meta.store (false);
  self->state->reported_latency = GST_CLOCK_TIME_NONE;
  self->state->answered_latency.store (GST_CLOCK_TIME_NONE);
  return TRUE;
}

/* ---- properties ---- */

/* A property only the physics uses, set while the smoother is still to be
 * chosen (before the stream starts), asks smoother=auto for the physics;
 * set while playing it only changes the physics if that already runs.
 * Called under the object lock. */
static void
ask_for_physics (GstStableflow * self)
{
  if (GST_STATE (self) <= GST_STATE_READY &&
      GST_STATE_PENDING (self) <= GST_STATE_READY)
    self->physics_asked = TRUE;
}

static void
gst_stableflow_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec)
{
  GstStableflow *self = GST_STABLEFLOW (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_K:
      ask_for_physics (self);
      self->k = g_value_get_double (value);
      break;
    case PROP_K_ROTATION:
      ask_for_physics (self);
      self->k_rotation = g_value_get_double (value);
      break;
    case PROP_K_FOLLOW:
      ask_for_physics (self);
      self->k_follow = g_value_get_double (value);
      break;
    case PROP_DAMPING:
      ask_for_physics (self);
      self->damping = (GstStableflowDamping) g_value_get_enum (value);
      break;
    case PROP_TRIPOD:
      self->tripod = g_value_get_boolean (value);
      break;
    case PROP_AUTO_TRIPOD:
      self->auto_tripod = g_value_get_boolean (value);
      break;
    case PROP_WINDOW:
      if (GST_STATE (self) > GST_STATE_READY) {
        /* The window fixes the latency and the frames held. */
        GST_OBJECT_UNLOCK (self);
        GST_ELEMENT_WARNING (self, LIBRARY, SETTINGS,
            ("The window can only be changed in the NULL or READY state."),
            (NULL));
        return;
      }
      self->window = g_value_get_int (value);
      break;
    case PROP_SIGMA:
      ask_for_physics (self);
      self->sigma = g_value_get_double (value);
      break;
    case PROP_BORDER:
      self->border = (GstStableflowBorder) g_value_get_enum (value);
      break;
    case PROP_MAX_SHIFT:
      ask_for_physics (self);
      self->max_shift = g_value_get_double (value);
      break;
    case PROP_MAX_ANGLE:
      self->max_angle = g_value_get_double (value);
      break;
    case PROP_ANALYSIS_WIDTH:
      self->analysis_width = g_value_get_int (value);
      break;
    case PROP_MAX_FEATURES:
      self->max_features = g_value_get_int (value);
      break;
    case PROP_MOTION_MODEL:
      self->motion_model = (GstStableflowMotionModel) g_value_get_enum (value);
      break;
    case PROP_POST_MESSAGES:
      self->post_messages = g_value_get_boolean (value);
      break;
    case PROP_STATS_FILE:
      g_free (self->stats_file);
      self->stats_file = g_value_dup_string (value);
      break;
    case PROP_DENOISE:
      self->denoise = (GstStableflowDenoise) g_value_get_enum (value);
      break;
    case PROP_SMOOTHER:
    case PROP_LOOKAHEAD:
      if (GST_STATE (self) > GST_STATE_READY) {
        /* Both fix the frames held and the latency. */
        GST_OBJECT_UNLOCK (self);
        GST_ELEMENT_WARNING (self, LIBRARY, SETTINGS,
            ("%s can only be changed in the NULL or READY state.",
                pspec->name), (NULL));
        return;
      }
      if (prop_id == PROP_SMOOTHER)
        self->smoother = (GstStableflowSmoother) g_value_get_enum (value);
      else
        self->lookahead = g_value_get_double (value);
      break;
    case PROP_CROP:
      self->crop = g_value_get_double (value);
      break;
    case PROP_CUTOFF:
      self->cutoff = g_value_get_double (value);
      break;
    case PROP_FILL_ALLOWANCE:
      self->fill_allowance = g_value_get_double (value);
      break;
    case PROP_WARP:
      self->warp = (GstStableflowWarp) g_value_get_enum (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_stableflow_get_property (GObject * object, guint prop_id, GValue * value,
    GParamSpec * pspec)
{
  GstStableflow *self = GST_STABLEFLOW (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_K:
      g_value_set_double (value, self->k);
      break;
    case PROP_K_ROTATION:
      g_value_set_double (value, self->k_rotation);
      break;
    case PROP_K_FOLLOW:
      g_value_set_double (value, self->k_follow);
      break;
    case PROP_DAMPING:
      g_value_set_enum (value, self->damping);
      break;
    case PROP_TRIPOD:
      g_value_set_boolean (value, self->tripod);
      break;
    case PROP_AUTO_TRIPOD:
      g_value_set_boolean (value, self->auto_tripod);
      break;
    case PROP_WINDOW:
      g_value_set_int (value, self->window);
      break;
    case PROP_SIGMA:
      g_value_set_double (value, self->sigma);
      break;
    case PROP_BORDER:
      g_value_set_enum (value, self->border);
      break;
    case PROP_MAX_SHIFT:
      g_value_set_double (value, self->max_shift);
      break;
    case PROP_MAX_ANGLE:
      g_value_set_double (value, self->max_angle);
      break;
    case PROP_ANALYSIS_WIDTH:
      g_value_set_int (value, self->analysis_width);
      break;
    case PROP_MAX_FEATURES:
      g_value_set_int (value, self->max_features);
      break;
    case PROP_MOTION_MODEL:
      g_value_set_enum (value, self->motion_model);
      break;
    case PROP_POST_MESSAGES:
      g_value_set_boolean (value, self->post_messages);
      break;
    case PROP_STATS_FILE:
      g_value_set_string (value, self->stats_file);
      break;
    case PROP_DENOISE:
      g_value_set_enum (value, self->denoise);
      break;
    case PROP_SMOOTHER:
      g_value_set_enum (value, self->smoother);
      break;
    case PROP_LOOKAHEAD:
      g_value_set_double (value, self->lookahead);
      break;
    case PROP_CROP:
      g_value_set_double (value, self->crop);
      break;
    case PROP_CUTOFF:
      g_value_set_double (value, self->cutoff);
      break;
    case PROP_FILL_ALLOWANCE:
      g_value_set_double (value, self->fill_allowance);
      break;
    case PROP_WARP:
      g_value_set_enum (value, self->warp);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_stableflow_finalize (GObject * object)
{
  GstStableflow *self = GST_STABLEFLOW (object);
  self->state->drop_held ();
  self->state->drop_events (NULL);
  delete self->state;
  g_free (self->stats_file);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static void
gst_stableflow_class_init (GstStableflowClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS (klass);
  GstVideoFilterClass *filter_class = GST_VIDEO_FILTER_CLASS (klass);
  const GParamFlags playing = (GParamFlags) (G_PARAM_READWRITE |
      G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING);
  const GParamFlags ready = (GParamFlags) (G_PARAM_READWRITE |
      G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY);

  GST_DEBUG_CATEGORY_INIT (gst_stableflow_debug, "stableflow", 0,
      "StableFlow video stabilizer");

  gobject_class->set_property = gst_stableflow_set_property;
  gobject_class->get_property = gst_stableflow_get_property;
  gobject_class->finalize = gst_stableflow_finalize;

  g_object_class_install_property (gobject_class, PROP_K,
      g_param_spec_double ("k", "Spring constant",
          "Stiffness of the spring tying the output to the camera path, in "
          "1/s^2: larger follows the camera more closely (less smoothing), "
          "smaller smooths more and lags more" PHYSICS_ONLY, MIN_K,
          stableflow::kMaxSpringConstant, DEFAULT_K, playing));
  g_object_class_install_property (gobject_class, PROP_K_ROTATION,
      g_param_spec_double ("k-rotation", "Rotational spring constant",
          "Stiffness of the rotational spring, in 1/s^2: larger follows "
          "camera rotation more closely, smaller smooths it more" PHYSICS_ONLY, MIN_K,
          stableflow::kMaxSpringConstant, DEFAULT_K_ROTATION, playing));
  g_object_class_install_property (gobject_class, PROP_K_FOLLOW,
      g_param_spec_double ("k-follow", "Follower spring constant",
          "Stiffness, in 1/s^2, of a second spring the output hands over to "
          "on an axis while the first lags behind an intended motion (a pan "
          "starting or stopping) by more than the shake: pans are followed "
          "closer and stop without a slow catch-up, a merely shaken camera "
          "keeps the first spring's smoothing. At most k: off for x, y and "
          "scale; at most k-rotation: off for rotation; always off with "
          "window=1 (nothing ahead to tell a pan by)" PHYSICS_ONLY, 0.0,
          stableflow::kMaxSpringConstant, DEFAULT_K_FOLLOW, playing));
  g_object_class_install_property (gobject_class, PROP_DAMPING,
      g_param_spec_enum ("damping", "Damping",
          "What the critically damped damper (c = 2 sqrt(k)) resists" PHYSICS_ONLY,
          GST_TYPE_STABLEFLOW_DAMPING, DEFAULT_DAMPING, playing));
  g_object_class_install_property (gobject_class, PROP_TRIPOD,
      g_param_spec_boolean ("tripod", "Tripod",
          "For a fixed camera (a mast, a tripod): hold the view still "
          "instead of following the camera, removing slow sway along with "
          "the shake (97% of it at 0.5 Hz, 84% at 0.2 Hz), and follow only "
          "a lasting change of aim (within about 10 s); the camera is "
          "measured against its background, so an object moving through "
          "the view (a bus, a hand, people close to the lens) is not "
          "followed. k, k-rotation, k-follow and damping are not used "
          "while it is on",
          DEFAULT_TRIPOD, playing));
  g_object_class_install_property (gobject_class, PROP_AUTO_TRIPOD,
      g_param_spec_boolean ("auto-tripod", "Auto tripod",
          "Without tripod: a camera seen still in 14 of the last 15 frames "
          "(corners that did not move over a third of the picture) is "
          "measured against "
          "its background as with tripod, until it moves again, so that "
          "what passes a still camera is not followed; the smoother stays "
          "the one set. A camera that sways or drifts is not still: set "
          "tripod for it. Off: every frame is measured frame to frame",
          DEFAULT_AUTO_TRIPOD, playing));
  g_object_class_install_property (gobject_class, PROP_SMOOTHER,
      g_param_spec_enum ("smoother", "Smoother",
          "What turns the measured camera path into the output's path",
          GST_TYPE_STABLEFLOW_SMOOTHER, DEFAULT_SMOOTHER, ready));
  g_object_class_install_property (gobject_class, PROP_LOOKAHEAD,
      g_param_spec_double ("lookahead", "Look-ahead",
          "How far ahead, in seconds, the smoother sees: output lags input by "
          "that much (as many frames as it covers at the stream's rate, "
          "reported in the LATENCY query). -1: 2 s where upstream is not "
          "live (a file), 0.25 s where it is (a camera)", -1.0,
          MAX_LOOKAHEAD, DEFAULT_LOOKAHEAD, ready));
  g_object_class_install_property (gobject_class, PROP_CROP,
      g_param_spec_double ("crop", "Crop",
          "Most of the frame's width and height the plan may give up to "
          "hold the view still: the output is zoomed by up to 1 / (1 - crop), "
          "planned to zoom into a stretch of large shake and keep more of "
          "the frame elsewhere; live with border=fill the zoom stays at 1.11 "
          "and the rest is filled (smoother=plan)", 0.0, 0.4,
          DEFAULT_CROP, playing));
  g_object_class_install_property (gobject_class, PROP_CUTOFF,
      g_param_spec_double ("cutoff", "Cut-off",
          "Slowest motion the plan removes, in Hz: slower motion is taken as "
          "intended and followed (smoother=plan). Lower holds the view "
          "stiller and needs more look-ahead and crop", 0.02, 5.0,
          DEFAULT_CUTOFF, playing));
  g_object_class_install_property (gobject_class, PROP_FILL_ALLOWANCE,
      g_param_spec_double ("fill-allowance", "Fill allowance",
          "How far the crop window's corners may leave the frame, as a share "
          "of its width, on the frames where the plan finds it worth it (the "
          "peaks of a roll); what they uncover is filled from earlier frames "
          "(smoother=plan, border=fill). 0: every corner stays inside",
          0.0, 0.1, DEFAULT_FILL_ALLOWANCE, playing));
  g_object_class_install_property (gobject_class, PROP_WINDOW,
      g_param_spec_int ("window", "Window",
          "Expert override of lookahead, in frames (odd; an even value is "
          "rounded up): output lags input by (window - 1) / 2 frames, over "
          "which the plan looks ahead and the Gaussian pass averages; "
          "1: no delay (the plan assumes the camera stays put beyond the "
          "frame, the physics has no Gaussian). 0: from lookahead",
          0, MAX_WINDOW, DEFAULT_WINDOW, ready));
  g_object_class_install_property (gobject_class, PROP_SIGMA,
      g_param_spec_double ("sigma", "Sigma",
          "Standard deviation of the Gaussian pass, in frames: larger "
          "smooths more within the window" PHYSICS_ONLY, 0.1, 100.0, DEFAULT_SIGMA,
          playing));
  g_object_class_install_property (gobject_class, PROP_BORDER,
      g_param_spec_enum ("border", "Border",
          "How the area a correction uncovers is filled",
          GST_TYPE_STABLEFLOW_BORDER, DEFAULT_BORDER, playing));
  g_object_class_install_property (gobject_class, PROP_MAX_SHIFT,
      g_param_spec_double ("max-shift", "Maximum shift",
          "Largest correction per axis: below 1 a fraction of the frame's "
          "width and height, from 1 up in pixels" PHYSICS_ONLY, 0.0, 16384.0,
          DEFAULT_MAX_SHIFT, playing));
  g_object_class_install_property (gobject_class, PROP_MAX_ANGLE,
      g_param_spec_double ("max-angle", "Maximum angle",
          "Largest rotation correction, in degrees; -1: the smoother's own "
          "(2 for the physics; for the plan, what its crop window allows)",
          -1.0, 45.0,
          DEFAULT_MAX_ANGLE, playing));
  g_object_class_install_property (gobject_class, PROP_ANALYSIS_WIDTH,
      g_param_spec_int ("analysis-width", "Analysis width",
          "Width in pixels of the downscaled image motion is estimated on "
          "(0: full width). Smaller is faster, larger more precise", 0, 8192,
          DEFAULT_ANALYSIS_WIDTH, playing));
  g_object_class_install_property (gobject_class, PROP_MAX_FEATURES,
      g_param_spec_int ("max-features", "Maximum features",
          "Most corners tracked between frames", 10, 5000,
          DEFAULT_MAX_FEATURES, playing));
  g_object_class_install_property (gobject_class, PROP_MOTION_MODEL,
      g_param_spec_enum ("motion-model", "Motion model",
          "Camera motion estimated and corrected",
          GST_TYPE_STABLEFLOW_MOTION_MODEL, DEFAULT_MOTION_MODEL, playing));

  g_object_class_install_property (gobject_class, PROP_DENOISE,
      g_param_spec_enum ("denoise", "Denoise",
          "Denoising of the image motion is estimated on (the output is "
          "never denoised)", GST_TYPE_STABLEFLOW_DENOISE,
          GST_STABLEFLOW_DENOISE_NONE, playing));
  g_object_class_install_property (gobject_class, PROP_POST_MESSAGES,
      g_param_spec_boolean ("post-messages", "Post messages",
          "Post an element message \"" STABLEFLOW_FRAME_STRUCTURE_NAME "\" "
          "per frame with its motion, paths, correction, features, inliers "
          "and timings (each output buffer carries the same in a \""
          STABLEFLOW_FRAME_META_NAME "\" meta)", DEFAULT_POST_MESSAGES,
          playing));
  g_object_class_install_property (gobject_class, PROP_STATS_FILE,
      g_param_spec_string ("stats-file", "Statistics file",
          "CSV file to write the per-frame figures to (none if unset)", NULL,
          ready));

  g_object_class_install_property (gobject_class, PROP_WARP,
      g_param_spec_enum ("warp", "Warp",
          "Where the correction is applied. affine-meta: the pixels go on "
          "as they came, each buffer with a GstVideoAffineTransformationMeta "
          "holding the matrix the CPU warp would apply (border's zoom "
          "included), so that a GL sink (glimagesink, gtkglsink) warps on "
          "the GPU and the warp costs no CPU; what a correction beyond the zoom "
          "uncovers shows the sink's background, as border=black would "
          "(border=zoom or crop never uncovers any)",
          GST_TYPE_STABLEFLOW_WARP, DEFAULT_WARP, playing));

  gst_element_class_set_static_metadata (element_class,
      "StableFlow video stabilizer", "Filter/Effect/Video",
      "Removes camera shake in real time: a path planned over the frames "
      "ahead within a crop, or the thesis' spring-damper and Gaussian",
      "StableFlow developers");
  gst_element_class_add_static_pad_template (element_class,
      &gst_stableflow_sink_template);
  gst_element_class_add_static_pad_template (element_class,
      &gst_stableflow_src_template);

  trans_class->submit_input_buffer =
      GST_DEBUG_FUNCPTR (gst_stableflow_submit_input_buffer);
  trans_class->generate_output =
      GST_DEBUG_FUNCPTR (gst_stableflow_generate_output);
  trans_class->sink_event = GST_DEBUG_FUNCPTR (gst_stableflow_sink_event);
  trans_class->query = GST_DEBUG_FUNCPTR (gst_stableflow_query);
  trans_class->propose_allocation =
      GST_DEBUG_FUNCPTR (gst_stableflow_propose_allocation);
  trans_class->decide_allocation =
      GST_DEBUG_FUNCPTR (gst_stableflow_decide_allocation);
  trans_class->start = GST_DEBUG_FUNCPTR (gst_stableflow_start);
  trans_class->stop = GST_DEBUG_FUNCPTR (gst_stableflow_stop);
  filter_class->set_info = GST_DEBUG_FUNCPTR (gst_stableflow_set_info);
  filter_class->transform_frame =
      GST_DEBUG_FUNCPTR (gst_stableflow_transform_frame);

  gst_type_mark_as_plugin_api (GST_TYPE_STABLEFLOW_BORDER, (GstPluginAPIFlags) 0);
  gst_type_mark_as_plugin_api (GST_TYPE_STABLEFLOW_MOTION_MODEL,
      (GstPluginAPIFlags) 0);
  gst_type_mark_as_plugin_api (GST_TYPE_STABLEFLOW_DAMPING,
      (GstPluginAPIFlags) 0);
  gst_type_mark_as_plugin_api (GST_TYPE_STABLEFLOW_DENOISE,
      (GstPluginAPIFlags) 0);
  gst_type_mark_as_plugin_api (GST_TYPE_STABLEFLOW_SMOOTHER,
      (GstPluginAPIFlags) 0);
  gst_type_mark_as_plugin_api (GST_TYPE_STABLEFLOW_WARP, (GstPluginAPIFlags) 0);
}

static void
gst_stableflow_init (GstStableflow * self)
{
  self->k = DEFAULT_K;
  self->k_rotation = DEFAULT_K_ROTATION;
  self->k_follow = DEFAULT_K_FOLLOW;
  self->damping = DEFAULT_DAMPING;
  self->tripod = DEFAULT_TRIPOD;
  self->auto_tripod = DEFAULT_AUTO_TRIPOD;
  self->window = DEFAULT_WINDOW;
  self->smoother = DEFAULT_SMOOTHER;
  self->lookahead = DEFAULT_LOOKAHEAD;
  self->crop = DEFAULT_CROP;
  self->cutoff = DEFAULT_CUTOFF;
  self->fill_allowance = DEFAULT_FILL_ALLOWANCE;
  self->warp = DEFAULT_WARP;
  self->sigma = DEFAULT_SIGMA;
  self->border = DEFAULT_BORDER;
  self->max_shift = DEFAULT_MAX_SHIFT;
  self->max_angle = DEFAULT_MAX_ANGLE;
  self->analysis_width = DEFAULT_ANALYSIS_WIDTH;
  self->max_features = DEFAULT_MAX_FEATURES;
  self->motion_model = DEFAULT_MOTION_MODEL;
  self->post_messages = DEFAULT_POST_MESSAGES;
  self->state = new GstStableflowState ();

  /* A frame dropped for QoS would break the chain of motion estimates and
   * lose a frame; this element never drops (GstVideoFilter enables QoS). */
  gst_base_transform_set_qos_enabled (GST_BASE_TRANSFORM (self), FALSE);
}
