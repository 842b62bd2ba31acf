/* A bounded, seeded fuzz test for stableflow: random caps (accepted and
 * refused), buffers of random sizes, contents and timestamps, events in
 * random order and property changes while streaming.  A model of the
 * element's contract (docs/usage.md, "Timing, latency, events") predicts
 * what every push, event and query must give and which buffers come out:
 *
 * - a buffer accepted (GST_FLOW_OK) comes out exactly once, in order, with
 *   its PTS, DTS, duration and offset, unless a FLUSH_STOP arrives while
 *   the element still holds it;
 * - the element holds exactly min((window - 1) / 2, frames since it last
 *   reset) frames; EOS, SEGMENT and new caps push out everything held;
 * - an output is the size of its caps, or, for a buffer too short to map,
 *   that same buffer unchanged;
 * - the per-frame meta and messages hold no NaN or infinity.
 *
 * The seed is printed; STABLEFLOW_FUZZ_SEED repeats a run,
 * STABLEFLOW_FUZZ_ITERATIONS and STABLEFLOW_FUZZ_SECONDS bound it (actions
 * and wall time; whichever comes first), STABLEFLOW_FUZZ_VERBOSE=1 prints
 * every action.
 * SPDX-License-Identifier: LGPL-2.1-or-later
 */
/* C++ and OpenCV headers first: check's fail() macros clash with
 * iostream members of the same name. */
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <deque>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "stableflow/synthetic_scene.h"

#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>
#include <gst/video/video.h>
#include <glib/gstdio.h>
#include <unistd.h>

namespace {

/* ---- bounds and seed ---- */

guint64
env_number (const gchar * name, guint64 fallback)
{
  const gchar *s = g_getenv (name);
  if (!s || !*s)
    return fallback;
  return g_ascii_strtoull (s, NULL, 10);
}

class Rng
{
public:
  explicit Rng (guint64 seed):gen_ (seed)
  {
  }
  /* 0 .. n - 1 */
  guint below (guint n)
  {
    return std::uniform_int_distribution < guint > (0, n - 1) (gen_);
  }
  gint range (gint lo, gint hi)
  {
    return std::uniform_int_distribution < gint > (lo, hi) (gen_);
  }
  double uniform (double lo, double hi)
  {
    return std::uniform_real_distribution < double >(lo, hi) (gen_);
  }
  bool chance (double p)
  {
    return uniform (0.0, 1.0) < p;
  }
  template < typename T, size_t N > const T & pick (const T (&a)[N])
  {
    return a[below (N)];
  }
  template < typename T > T one (std::initializer_list < T > l)
  {
    return *(l.begin () + below ((guint) l.size ()));
  }
  guint64 next ()
  {
    return gen_ ();
  }
private:
  std::mt19937_64 gen_;
};

/* The last actions, printed when a check fails, with the seed: enough to
 * see what led there and to repeat it. */
struct Trace
{
  guint64 seed = 0;
  std::deque < std::string > last;
  bool verbose = false;         /* STABLEFLOW_FUZZ_VERBOSE: print every action */
  void add (std::string s)
  {
    if (verbose)
      g_print ("  %s\n", s.c_str ());
    last.push_back (std::move (s));
    if (last.size () > 40)
      last.pop_front ();
  }
  void dump () const
  {
    g_printerr ("stableflow fuzz failed; repeat with STABLEFLOW_FUZZ_SEED=%"
        G_GUINT64_FORMAT ". Last actions:\n", seed);
    for (const std::string & s:last)
      g_printerr ("  %s\n", s.c_str ());
  }
};

Trace trace;

#define FUZZ_CHECK(cond, ...) \
  do { \
    if (!(cond)) { \
      trace.dump (); \
      ck_abort_msg (__VA_ARGS__); \
    } \
  } while (0)

std::string
strf (const gchar * format, ...) G_GNUC_PRINTF (1, 2);

std::string
strf (const gchar * format, ...)
{
  va_list args;
  va_start (args, format);
  gchar *s = g_strdup_vprintf (format, args);
  va_end (args);
  std::string out (s);
  g_free (s);
  return out;
}

/* ---- caps ---- */

const gchar *const kFormats[] = {
  "GRAY8", "I420", "YV12", "NV12", "NV21", "Y42B", "Y444", "RGB", "BGR",
  "RGBA", "BGRA", "RGBx", "BGRx",
};

struct CapsChoice
{
  std::string text;
  bool acceptable;
};

CapsChoice
random_caps (Rng & rng, bool allow_large)
{
  struct Size
  {
    gint w, h;
  };
  /* Odd and extreme sizes within the template, a few large ones. */
  static const Size sizes[] = {
    {9, 9}, {17, 9}, {9, 17}, {16, 16}, {17, 16}, {16, 17}, {17, 23},
    {31, 17}, {33, 33}, {100, 16}, {16, 100}, {64, 48}, {160, 120},
    {161, 121}, {320, 240}, {321, 179}, {4097, 16}, {16, 4097},
  };
  static const Size large[] = { {640, 480}, {1280, 720}, {32766, 16},
    {16, 32766}
  };
  /* Below or above the template's range: refused at negotiation. */
  static const Size refused[] = {
    {1, 2}, {2, 1}, {1, 1}, {8, 9}, {9, 8}, {8, 8},
    {32767, 16}, {16, 32767},
  };
  struct Rate
  {
    gint n, d;
  };
  static const Rate rates[] = {
    {0, 1}, {30, 1}, {25, 1}, {30000, 1001}, {60, 1}, {1, 1}, {120, 1},
    {24000, 1001}, {5, 2},
  };
  const Rate rate = rng.pick (rates);
  const gchar *format = rng.pick (kFormats);
  Size size = rng.pick (sizes);
  bool acceptable = true;
  const gchar *extra = "";
  const guint kind = rng.below (20);
  if (kind == 0 && allow_large) {
    size = rng.pick (large);
  } else if (kind == 1) {
    size = { rng.range (9, 400), rng.range (9, 300) };
  } else if (kind == 2 || kind == 3) {
    size = rng.pick (refused);
    acceptable = false;
  } else if (kind == 4) {
    format = rng.chance (0.5) ? "GRAY16_LE" : "UYVY";
    acceptable = false;
  } else if (kind == 5) {
    extra = ",interlace-mode=interleaved";
    acceptable = false;
  }
  return { strf ("video/x-raw,format=%s,width=%d,height=%d,framerate=%d/%d%s",
        format, size.w, size.h, rate.n, rate.d, extra), acceptable };
}

/* ---- buffers ---- */

guint64
hash_bytes (GstBuffer * buf)
{
  GstMapInfo map;
  guint64 h = 1469598103934665603ull;   /* FNV-1a */
  if (!gst_buffer_map (buf, &map, GST_MAP_READ))
    return 0;
  for (gsize i = 0; i < map.size; ++i)
    h = (h ^ map.data[i]) * 1099511628211ull;
  gst_buffer_unmap (buf, &map);
  return h;
}

const cv::Mat &
scene ()
{
  static const cv::Mat texture = stableflow::make_texture (cv::Size (640, 480),
      3);
  return texture;
}

enum class Content
{ kNoise, kFlat, kBlack, kTexture };

/* Fills every plane of a mapped frame: noise, one flat value, black, or a
 * moving textured view (which gives the estimator real motion). */
void
fill_frame (GstVideoFrame * frame, Content content, Rng & rng, guint index)
{
  const GstVideoFormatInfo *finfo = frame->info.finfo;
  cv::Mat view;
  if (content == Content::kTexture) {
    stableflow::Similarity camera;
    camera.dx = 3.0 * std::sin (index * 0.7) + rng.uniform (-1, 1);
    camera.dy = 3.0 * std::cos (index * 0.5) + rng.uniform (-1, 1);
    camera.angle = rng.uniform (-0.01, 0.01);
    stableflow::render_view (scene (), camera,
        cv::Size (GST_VIDEO_FRAME_WIDTH (frame),
            GST_VIDEO_FRAME_HEIGHT (frame)), view);
  }
  const guint8 flat = (guint8) rng.below (256);
  cv::RNG noise (rng.next ());
  for (guint p = 0; p < GST_VIDEO_FRAME_N_PLANES (frame); ++p) {
    gint comps[GST_VIDEO_MAX_COMPONENTS];
    gst_video_format_info_component (finfo, p, comps);
    const gint w = GST_VIDEO_FRAME_COMP_WIDTH (frame, comps[0]);
    const gint h = GST_VIDEO_FRAME_COMP_HEIGHT (frame, comps[0]);
    const gint ps = GST_VIDEO_FORMAT_INFO_PSTRIDE (finfo, comps[0]);
    cv::Mat plane (h, w * ps, CV_8U, GST_VIDEO_FRAME_PLANE_DATA (frame, p),
        GST_VIDEO_FRAME_PLANE_STRIDE (frame, p));
    const bool chroma = GST_VIDEO_FORMAT_INFO_IS_YUV (finfo) && p > 0;
    switch (content) {
      case Content::kNoise:
        noise.fill (plane, cv::RNG::UNIFORM, 0, 256);
        break;
      case Content::kFlat:
        plane.setTo (flat);
        break;
      case Content::kBlack:
        plane.setTo (chroma ? 128 : (GST_VIDEO_FORMAT_INFO_IS_YUV (finfo) ?
                16 : 0));
        break;
      case Content::kTexture:
        for (gint y = 0; y < h; ++y)
          for (gint x = 0; x < w; ++x)
            for (gint c = 0; c < ps; ++c)
              plane.at < guint8 > (y, x * ps + c) = chroma ? 128 :
                  view.at < guint8 > (y * view.rows / h, x * view.cols / w);
        break;
    }
  }
}

/* ---- the model ---- */

struct Expected
{
  guint64 id;
  GstClockTime pts, dts, duration;
  gsize size;
  bool mapped;
  bool delta;
  guint64 hash;                 /* of a buffer that goes on unchanged */
};

gint
odd_window (gint window)
{
  return window % 2 == 0 ? window + 1 : window;
}

GstClockTime
caps_duration (const GstVideoInfo & info)
{
  if (GST_VIDEO_INFO_FPS_N (&info) > 0 && GST_VIDEO_INFO_FPS_D (&info) > 0)
    return gst_util_uint64_scale_int (GST_SECOND, GST_VIDEO_INFO_FPS_D (&info),
        GST_VIDEO_INFO_FPS_N (&info));
  return GST_CLOCK_TIME_NONE;
}

struct Totals
{
  guint64 actions = 0, episodes = 0, pushed = 0, accepted = 0, out = 0,
      flushed = 0, refused_caps = 0, short_buffers = 0, messages = 0;
  gint longest_run = 0;         /* the highest frame index in a meta */
};

/* One harness, one element, from NULL to teardown. */
class Episode
{
public:
  Episode (Rng & rng, Totals & totals):rng_ (rng), totals_ (totals)
  {
    static const gint windows[] = { 1, 2, 3, 4, 5, 9, 15, 15, 31, 99 };
    window_ = rng_.pick (windows);
    /* Half the episodes stream long runs of frames between events, so
     * that the window fills and the steady state is reached. */
    calm_ = rng_.chance (0.5);
    delay_ = (odd_window (window_) - 1) / 2;
    GstElement *element = gst_element_factory_make ("stableflow", NULL);
    fail_unless (element != NULL);
    g_object_set (element, "window", window_, NULL);
    if (rng_.chance (0.2)) {
      gchar *name = g_strdup_printf ("stableflow-fuzz-%d.csv", (int) getpid ());
      stats_file_ = g_build_filename (g_get_tmp_dir (), name, NULL);
      g_free (name);
      g_object_set (element, "stats-file", stats_file_, NULL);
    }
    trace.add (strf ("episode: window=%d stats-file=%s%s", window_,
            stats_file_ ? "yes" : "no", calm_ ? ", calm" : ""));
    for (guint i = rng_.below (4); i > 0; --i)
      change_property (element);
    h_ = gst_harness_new_with_element (element, "sink", "src");
    gst_object_unref (element);
    bus_ = gst_bus_new ();
    gst_element_set_bus (h_->element, bus_);
    ++totals_.episodes;
  }

  ~Episode ()
  {
    gst_element_set_bus (h_->element, NULL);
    gst_object_unref (bus_);
    gst_harness_teardown (h_);
    if (stats_file_) {
      /* A header and a row a rendered frame, once any was rendered. */
      gchar *text = NULL;
      guint rows = 0;
      if (g_file_get_contents (stats_file_, &text, NULL, NULL)) {
        gchar **lines = g_strsplit (g_strstrip (text), "\n", -1);
        rows = *text ? g_strv_length (lines) : 0;
        if (rows > 0)
          FUZZ_CHECK (g_str_has_prefix (lines[0], "pts,frame,"),
              "stats file header is %s", lines[0]);
        g_strfreev (lines);
        g_free (text);
      }
      FUZZ_CHECK (rows == (rendered_ ? rendered_ + 1 : 0),
          "stats file has %u lines for %u rendered frames", rows, rendered_);
      g_unlink (stats_file_);
      g_free (stats_file_);
    }
  }

  /* One random action and the checks that follow it. */
  void step ()
  {
    ++totals_.actions;
    const guint r = rng_.below (100);
    if (eos_) {
      /* After EOS only a flush brings the pad back; data is refused. */
      if (r < 50)
        push_buffer ();
      else if (r < 70)
        flush (rng_.chance (0.8));
      else if (r < 90)
        change_property (h_->element);
      else
        check_latency ();
    } else if (flushing_) {
      if (r < 30)
        push_buffer ();
      else if (r < 60)
        flush_stop ();
      else if (r < 70)
        serialized_event_while_flushing ();
      else if (r < 80)
        flush_start ();
      else
        change_property (h_->element);
    } else if (!negotiated_) {
      /* No caps yet or the last ones refused: only new caps help.  A
       * stream starts with caps (GStreamer requires caps and a segment
       * before data). */
      if (!caps_sent_ || r < 40)
        set_caps ();
      else if (r < 70)
        push_buffer ();
      else if (r < 80)
        flush (true);
      else if (r < 90)
        change_property (h_->element);
      else
        check_latency ();
    } else if (calm_ && rng_.chance (0.9)) {
      push_buffer ();
    } else {
      if (r < 60)
        push_buffer ();
      else if (r < 72)
        change_property (h_->element);
      else if (r < 78)
        set_caps ();
      else if (r < 83)
        push_segment ();
      else if (r < 87)
        push_eos ();
      else if (r < 91)
        flush (rng_.chance (0.7));
      else if (r < 93)
        flush_stop ();          /* without a FLUSH_START */
      else if (r < 95)
        try_window_while_playing ();
      else
        check_latency ();
    }
    collect ();
  }

  /* Ends the stream with EOS when it can: everything held comes out. */
  void finish ()
  {
    if (!eos_ && !flushing_ && negotiated_ && rng_.chance (0.7))
      push_eos ();
    collect ();
  }

private:
  /* ---- actions ---- */

  void set_caps ()
  {
    const CapsChoice c = random_caps (rng_, window_ <= 31);
    trace.add (strf ("caps %s (%s)", c.text.c_str (),
            c.acceptable ? "acceptable" : "refused"));
    GstCaps *caps = gst_caps_from_string (c.text.c_str ());
    fail_unless (caps != NULL);
    caps_sent_ = true;
    GstPad *sink = gst_element_get_static_pad (h_->element, "sink");
    FUZZ_CHECK (gst_pad_query_accept_caps (sink, caps) == (gboolean)
        c.acceptable, "caps %s %s", c.text.c_str (), c.acceptable ?
        "refused" : "accepted");
    if (c.acceptable) {
      fail_unless (gst_video_info_from_caps (&info_, caps));
      keep_quick (h_->element, GST_VIDEO_INFO_WIDTH (&info_),
          GST_VIDEO_INFO_HEIGHT (&info_));
      /* Pushes the caps and a segment; asserts that both are taken. */
      gst_harness_set_src_caps (h_, gst_caps_ref (caps));
      negotiated_ = true;
      segment_ = true;
      expect_drained ("caps");
    } else {
      /* A sticky event is reported handled once stored on the pad, even
       * when the peer refused it: what tells is the peer's caps. */
      gst_pad_push_event (h_->srcpad, gst_event_new_caps (caps));
      negotiated_ = false;
      ++totals_.refused_caps;
    }
    GstCaps *current = gst_pad_get_current_caps (sink);
    FUZZ_CHECK ((current && gst_caps_is_equal (current, caps)) ==
        c.acceptable, "caps %s: the element has %" GST_PTR_FORMAT,
        c.text.c_str (), current);
    if (current)
      gst_caps_unref (current);
    gst_caps_unref (caps);
    gst_object_unref (sink);
  }

  void push_segment ()
  {
    GstSegment segment;
    gst_segment_init (&segment, GST_FORMAT_TIME);
    if (rng_.chance (0.5)) {
      segment.start = rng_.below (10) * GST_SECOND;
      segment.time = segment.start;
      segment.position = segment.start;
      segment.rate = rng_.chance (0.8) ? 1.0 : 2.0;
    }
    trace.add ("segment");
    FUZZ_CHECK (gst_harness_push_event (h_, gst_event_new_segment (&segment)),
        "segment refused");
    segment_ = true;
    expect_drained ("segment");
  }

  /* Data needs a segment first, as after a FLUSH_STOP: upstream sends one.
   * Refused (and kept for later) while the caps are refused. */
  void ensure_segment ()
  {
    if (segment_ || flushing_ || eos_)
      return;
    GstSegment segment;
    gst_segment_init (&segment, GST_FORMAT_TIME);
    trace.add ("segment before data");
    const gboolean taken = gst_pad_push_event (h_->srcpad,
        gst_event_new_segment (&segment));
    /* Stored, and so reported handled, even where refused caps keep it
     * from the element. */
    FUZZ_CHECK (taken, "segment refused");
    segment_ = true;
    if (negotiated_)
      expect_drained ("segment");
  }

  void push_eos ()
  {
    trace.add ("eos");
    FUZZ_CHECK (gst_harness_push_event (h_, gst_event_new_eos ()),
        "EOS refused");
    eos_ = true;
    expect_drained ("EOS");
  }

  void flush_start ()
  {
    trace.add ("flush-start");
    FUZZ_CHECK (gst_harness_push_event (h_, gst_event_new_flush_start ()),
        "FLUSH_START refused");
    flushing_ = true;
  }

  void flush_stop ()
  {
    const bool reset_time = rng_.chance (0.5);
    trace.add (strf ("flush-stop reset-time=%d", reset_time));
    FUZZ_CHECK (gst_harness_push_event (h_,
            gst_event_new_flush_stop (reset_time)), "FLUSH_STOP refused");
    /* Held frames are dropped, nothing more comes out of them. */
    collect ();
    totals_.flushed += pending_.size ();
    pending_.clear ();
    since_reset_ = 0;
    flushing_ = false;
    eos_ = false;
    segment_ = false;           /* a flush takes the segment away */
  }

  void flush (bool with_segment)
  {
    flush_start ();
    if (rng_.chance (0.5))
      push_buffer ();           /* refused while flushing */
    flush_stop ();
    if (with_segment && negotiated_)
      push_segment ();
  }

  /* Serialized events while flushing are refused and change nothing. */
  void serialized_event_while_flushing ()
  {
    GstSegment segment;
    gst_segment_init (&segment, GST_FORMAT_TIME);
    const bool eos = rng_.chance (0.5);
    trace.add (eos ? "eos while flushing" : "segment while flushing");
    GstEvent *event = eos ? gst_event_new_eos () :
        gst_event_new_segment (&segment);
    FUZZ_CHECK (!gst_harness_push_event (h_, event),
        "a serialized event was taken while flushing");
  }

  void push_buffer ()
  {
    ensure_segment ();
    const guint64 id = next_id_++;
    /* The frame size of the last caps taken (the element keeps them while
     * newer ones are refused). */
    const gsize frame_size = info_.finfo ? GST_VIDEO_INFO_SIZE (&info_) : 0;
    const GstClockTime nominal = info_.finfo ? caps_duration (info_) :
        GST_CLOCK_TIME_NONE;

    /* Size: mostly a whole frame, sometimes short (down to nothing) or
     * long. */
    gsize size = frame_size;
    const guint size_kind = rng_.below (10);
    if (frame_size == 0 || size_kind == 0)
      size = rng_.below (frame_size > 0 ? (guint) frame_size : 4096);
    else if (size_kind == 1)
      size = frame_size + 1 + rng_.below (4096);
    const bool mappable = negotiated_ && size >= frame_size;

    GstBuffer *buf = size > 0 ? gst_buffer_new_allocate (NULL, size, NULL) :
        gst_buffer_new ();
    static const Content contents[] = { Content::kNoise, Content::kFlat,
      Content::kBlack, Content::kTexture, Content::kTexture
    };
    const Content content = rng_.pick (contents);
    GstVideoFrame frame;
    if (mappable && gst_video_frame_map (&frame, &info_, buf, GST_MAP_WRITE)) {
      fill_frame (&frame, content, rng_, (guint) id);
      gst_video_frame_unmap (&frame);
    } else if (size > 0) {
      GstMapInfo map;
      fail_unless (gst_buffer_map (buf, &map, GST_MAP_WRITE));
      cv::Mat bytes (1, (int) map.size, CV_8U, map.data);
      if (content == Content::kNoise)
        cv::RNG (rng_.next ()).fill (bytes, cv::RNG::UNIFORM, 0, 256);
      else
        bytes.setTo (rng_.below (256));
      gst_buffer_unmap (buf, &map);
    }

    /* Timestamps: in step, missing, repeated, backwards, a jump, random. */
    const GstClockTime step = GST_CLOCK_TIME_IS_VALID (nominal) ? nominal :
        GST_SECOND / 30;
    GstClockTime pts;
    switch (rng_.below (12)) {
      case 0:
        pts = GST_CLOCK_TIME_NONE;
        break;
      case 1:
        pts = last_pts_;
        break;
      case 2:
        pts = last_pts_ > step ? last_pts_ - step : 0;
        break;
      case 3:
        pts = last_pts_ + rng_.range (2, 20) * GST_SECOND;
        break;
      case 4:
        pts = rng_.next () % (1000 * GST_SECOND);
        break;
      default:
        pts = last_pts_ + step;
        break;
    }
    if (GST_CLOCK_TIME_IS_VALID (pts))
      last_pts_ = pts;
    GST_BUFFER_PTS (buf) = pts;
    GST_BUFFER_DTS (buf) = rng_.chance (0.5) ? pts : GST_CLOCK_TIME_NONE;
    GST_BUFFER_DURATION (buf) = rng_.chance (0.8) ? nominal :
        (rng_.chance (0.5) ? GST_CLOCK_TIME_NONE : rng_.below (GST_SECOND));
    /* The offset names the buffer, so that outputs can be told apart even
     * when their timestamps are equal or missing. */
    GST_BUFFER_OFFSET (buf) = id;
    GST_BUFFER_OFFSET_END (buf) = id + 1;
    const bool delta = rng_.chance (0.5);
    if (delta)
      GST_BUFFER_FLAG_SET (buf, GST_BUFFER_FLAG_DELTA_UNIT);
    if (rng_.chance (0.05))
      GST_BUFFER_FLAG_SET (buf, GST_BUFFER_FLAG_DISCONT);

    Expected e { id, GST_BUFFER_PTS (buf), GST_BUFFER_DTS (buf),
      GST_BUFFER_DURATION (buf), mappable ? frame_size : size, mappable,
      delta, mappable ? 0 : hash_bytes (buf)
    };
    static const gchar *const content_names[] = { "noise", "flat", "black",
      "texture"
    };
    trace.add (strf ("buffer %" G_GUINT64_FORMAT ": %" G_GSIZE_FORMAT
            " bytes (frame %" G_GSIZE_FORMAT "), %s, pts %" GST_TIME_FORMAT,
            id, size, frame_size, content_names[(int) content],
            GST_TIME_ARGS (pts)));

    GstFlowReturn expected = GST_FLOW_OK;
    if (flushing_)
      expected = GST_FLOW_FLUSHING;
    else if (eos_)
      expected = GST_FLOW_EOS;
    else if (!negotiated_)
      expected = GST_FLOW_NOT_NEGOTIATED;

    ++totals_.pushed;
    const GstFlowReturn ret = gst_harness_push (h_, buf);
    FUZZ_CHECK (ret == expected, "buffer %" G_GUINT64_FORMAT ": push gave %s, "
        "expected %s", id, gst_flow_get_name (ret),
        gst_flow_get_name (expected));
    if (ret != GST_FLOW_OK)
      return;
    ++totals_.accepted;
    if (!mappable)
      ++totals_.short_buffers;
    pending_.push_back (e);
    ++since_reset_;
    collect ();
    /* Nothing comes out until (window - 1) / 2 frames followed it. */
    const gsize held = std::min < gsize > (delay_, since_reset_);
    FUZZ_CHECK (pending_.size () == held, "after buffer %" G_GUINT64_FORMAT
        " the element holds %zu frames, expected %zu (window %d)", id,
        pending_.size (), held, window_);
  }

  void change_property (GstElement * element)
  {
    static const gchar *const names[] = { "k", "k-rotation", "k-follow",
      "damping",
      "sigma", "border", "max-shift", "max-angle", "analysis-width",
      "max-features", "motion-model", "denoise", "post-messages",
      "fill-allowance"
    };
    const gchar *name = rng_.pick (names);
    std::string value;
    const std::string n = name;
    if (n == "k" || n == "k-rotation")
      value = strf ("%g", rng_.chance (0.3) ? rng_.one < double > ({0.01, 1000.0}) : std::exp (rng_.uniform (std::log (0.01),
                  std::log (1000.0))));
    else if (n == "k-follow")
      value = strf ("%g", rng_.chance (0.3) ? rng_.one < double > ({0.0, 1000.0}) : std::exp (rng_.uniform (std::log (0.01),
                  std::log (1000.0))));
    else if (n == "damping")
      value = rng_.chance (0.5) ? "path" : "rest";
    else if (n == "sigma")
      value = strf ("%g", rng_.chance (0.3) ? rng_.one < double > ({0.1, 100.0}) : rng_.uniform (0.1, 100.0));
    else if (n == "border")
      value = rng_.one < const gchar * > ({"black", "replicate", "crop", "zoom", "fill"});
    else if (n == "max-shift")
      value = strf ("%g", rng_.one < double > ({0.0, 0.01, 0.05, 0.5, 0.999, 1.0, 20.0, 16384.0,
                      rng_.uniform (0.0, 16384.0)}));
    else if (n == "max-angle")
      value = strf ("%g", rng_.one < double > ({0.0, 1.0, 45.0, rng_.uniform (0.0, 45.0)}));
    else if (n == "fill-allowance")
      value = strf ("%g", rng_.one < double > ({0.0, 0.1, rng_.uniform (0.0, 0.1)}));
    else if (n == "analysis-width") {
      value = strf ("%d", rng_.one < gint > ({0, 1, 8, 16, 160, 480, 8192,
                  rng_.range (0, 8192)}));
      analysis_width_ = atoi (value.c_str ());
    } else if (n == "max-features")
      value = strf ("%d", rng_.one < gint > ({10, 200, 5000,
                  rng_.range (10, 5000)}));
    else if (n == "motion-model")
      value = rng_.one < const gchar * > ({"translation", "rigid", "similarity"});
    else if (n == "denoise") {
      value = rng_.one < const gchar * > ({"none", "median", "gaussian", "bilateral", "nlmeans"});
      nlmeans_ = value == "nlmeans";
    } else
      value = rng_.chance (0.5) ? "true" : "false";
    trace.add (strf ("%s=%s", name, value.c_str ()));
    gst_util_set_object_arg (G_OBJECT (element), name, value.c_str ());
    if (info_.finfo)
      keep_quick (element, GST_VIDEO_INFO_WIDTH (&info_),
          GST_VIDEO_INFO_HEIGHT (&info_));
  }

  /* Non-local means takes seconds a frame on a large analysis image (and
   * far more under valgrind): it is tried on small ones only, so that the
   * run covers many actions. */
  void keep_quick (GstElement * element, gint width, gint height)
  {
    const double scale = analysis_width_ > 0 && width > analysis_width_ ?
        (double) analysis_width_ / width : 1.0;
    const double pixels = width * scale * std::max (1.0, height * scale);
    if (nlmeans_ && pixels > 80000) {
      trace.add ("denoise=median (non-local means on a large image is slow)");
      g_object_set (element, "denoise", 1 /* median */ , NULL);
      nlmeans_ = false;
    }
  }

  /* Refused while playing: it fixes the latency and the frames held. */
  void try_window_while_playing ()
  {
    trace.add ("window change while playing");
    g_object_set (h_->element, "window", window_ > 1 ? window_ - 1 : 3, NULL);
    gint window;
    g_object_get (h_->element, "window", &window, NULL);
    FUZZ_CHECK (window == window_, "window changed while playing: %d",
        window);
  }

  void check_latency ()
  {
    const GstClockTime frame = info_.finfo &&
        GST_CLOCK_TIME_IS_VALID (caps_duration (info_)) ?
        caps_duration (info_) : GST_SECOND / 30;
    const GstClockTime latency = gst_harness_query_latency (h_);
    trace.add (strf ("latency %" GST_TIME_FORMAT, GST_TIME_ARGS (latency)));
    FUZZ_CHECK (latency == delay_ * frame, "latency %" GST_TIME_FORMAT
        ", expected %d frames of %" GST_TIME_FORMAT, GST_TIME_ARGS (latency),
        delay_, GST_TIME_ARGS (frame));
  }

  /* ---- checks ---- */

  void expect_drained (const gchar * what)
  {
    collect ();
    FUZZ_CHECK (pending_.empty (), "%zu frames still held after %s",
        pending_.size (), what);
    since_reset_ = 0;
  }

  static void check_finite (const GstStructure * s, const gchar * where)
  {
    for (gint i = 0; i < gst_structure_n_fields (s); ++i) {
      const gchar *field = gst_structure_nth_field_name (s, i);
      const GValue *v = gst_structure_get_value (s, field);
      if (G_VALUE_HOLDS_DOUBLE (v))
        FUZZ_CHECK (std::isfinite (g_value_get_double (v)),
            "%s: %s is %f", where, field, g_value_get_double (v));
    }
  }

  /* Takes every buffer and message out and checks it against the model. */
  void collect ()
  {
    GstBuffer *buf;
    while ((buf = gst_harness_try_pull (h_))) {
      FUZZ_CHECK (!pending_.empty (), "buffer %" G_GUINT64_FORMAT
          " (pts %" GST_TIME_FORMAT ") came out unexpectedly",
          GST_BUFFER_OFFSET (buf), GST_TIME_ARGS (GST_BUFFER_PTS (buf)));
      const Expected e = pending_.front ();
      pending_.pop_front ();
      FUZZ_CHECK (GST_BUFFER_OFFSET (buf) == e.id, "buffer %" G_GUINT64_FORMAT
          " came out where %" G_GUINT64_FORMAT " was due",
          GST_BUFFER_OFFSET (buf), e.id);
      FUZZ_CHECK (GST_BUFFER_PTS (buf) == e.pts, "buffer %" G_GUINT64_FORMAT
          ": pts %" GST_TIME_FORMAT ", expected %" GST_TIME_FORMAT, e.id,
          GST_TIME_ARGS (GST_BUFFER_PTS (buf)), GST_TIME_ARGS (e.pts));
      FUZZ_CHECK (GST_BUFFER_DTS (buf) == e.dts, "buffer %" G_GUINT64_FORMAT
          ": dts changed", e.id);
      FUZZ_CHECK (GST_BUFFER_DURATION (buf) == e.duration,
          "buffer %" G_GUINT64_FORMAT ": duration changed", e.id);
      FUZZ_CHECK (GST_BUFFER_FLAG_IS_SET (buf, GST_BUFFER_FLAG_DELTA_UNIT) ==
          e.delta, "buffer %" G_GUINT64_FORMAT ": delta flag changed", e.id);
      FUZZ_CHECK (gst_buffer_get_size (buf) == e.size,
          "buffer %" G_GUINT64_FORMAT ": %" G_GSIZE_FORMAT " bytes, expected %"
          G_GSIZE_FORMAT, e.id, gst_buffer_get_size (buf), e.size);
      GstCustomMeta *meta = gst_buffer_get_custom_meta (buf,
          "StableflowFrameMeta");
      if (e.mapped) {
        FUZZ_CHECK (meta != NULL, "buffer %" G_GUINT64_FORMAT " has no meta",
            e.id);
        const GstStructure *s = gst_custom_meta_get_structure (meta);
        check_finite (s, "meta");
        gdouble zoom = 0;
        FUZZ_CHECK (gst_structure_get_double (s, "zoom", &zoom) && zoom >= 1.0,
            "buffer %" G_GUINT64_FORMAT ": zoom %f", e.id, zoom);
        gint index = -1;
        FUZZ_CHECK (gst_structure_get_int (s, "frame", &index) && index >= 0,
            "buffer %" G_GUINT64_FORMAT ": frame index %d", e.id, index);
        totals_.longest_run = std::max (totals_.longest_run, index + 1);
        ++rendered_;
      } else {
        FUZZ_CHECK (meta == NULL, "buffer %" G_GUINT64_FORMAT
            " was not a whole frame but has a meta", e.id);
        FUZZ_CHECK (hash_bytes (buf) == e.hash, "buffer %" G_GUINT64_FORMAT
            " was not a whole frame and did not go on unchanged", e.id);
      }
      ++totals_.out;
      gst_buffer_unref (buf);
    }
    GstEvent *event;
    while ((event = gst_harness_try_pull_event (h_)))
      gst_event_unref (event);
    GstMessage *msg;
    while ((msg = gst_bus_pop (bus_))) {
      const GstStructure *s = gst_message_get_structure (msg);
      if (GST_MESSAGE_TYPE (msg) == GST_MESSAGE_ELEMENT && s &&
          gst_structure_has_name (s, "stableflow-frame")) {
        check_finite (s, "message");
        ++totals_.messages;
      }
      gst_message_unref (msg);
    }
  }

  Rng & rng_;
  Totals & totals_;
  GstHarness *h_ = NULL;
  GstBus *bus_ = NULL;
  gint window_ = 15;
  gint delay_ = 7;
  gchar *stats_file_ = NULL;
  bool calm_ = false;
  bool caps_sent_ = false;
  bool negotiated_ = false;
  bool segment_ = false;
  bool flushing_ = false;
  bool eos_ = false;
  bool nlmeans_ = false;
  gint analysis_width_ = 480;
  GstVideoInfo info_ = { };     /* the last caps taken */
  std::deque < Expected > pending_;     /* accepted, not yet out */
  gsize since_reset_ = 0;
  guint64 next_id_ = 1;
  GstClockTime last_pts_ = 0;
  guint rendered_ = 0;
};

}  // namespace

GST_START_TEST (test_fuzz)
{
  const guint64 seed = env_number ("STABLEFLOW_FUZZ_SEED",
      (guint64) g_get_real_time () ^ ((guint64) getpid () << 32));
  const guint64 iterations = env_number ("STABLEFLOW_FUZZ_ITERATIONS", 3000);
  const guint64 seconds = env_number ("STABLEFLOW_FUZZ_SECONDS", 20);
  trace.seed = seed;
  trace.verbose = env_number ("STABLEFLOW_FUZZ_VERBOSE", 0) != 0;
  g_print ("stableflow fuzz: seed %" G_GUINT64_FORMAT " (STABLEFLOW_FUZZ_SEED"
      " repeats it), at most %" G_GUINT64_FORMAT " actions or %"
      G_GUINT64_FORMAT " s\n", seed, iterations, seconds);

  Rng rng (seed);
  Totals totals;
  const auto start = std::chrono::steady_clock::now ();
  const auto deadline = start + std::chrono::seconds (seconds);
  while (totals.actions < iterations &&
      std::chrono::steady_clock::now () < deadline) {
    Episode episode (rng, totals);
    for (guint n = rng.range (5, 150); n > 0 && totals.actions < iterations &&
        std::chrono::steady_clock::now () < deadline; --n) {
      const auto before = std::chrono::steady_clock::now ();
      episode.step ();
      /* Slow actions are worth knowing about: they bound the run's time. */
      const double t = std::chrono::duration < double >
          (std::chrono::steady_clock::now () - before).count ();
      if (t > 0.5)
        g_print ("stableflow fuzz: %.1f s for: %s\n", t,
            trace.last.back ().c_str ());
    }
    episode.finish ();
  }
  const double took = std::chrono::duration < double >
      (std::chrono::steady_clock::now () - start).count ();
  g_print ("stableflow fuzz: %" G_GUINT64_FORMAT " actions in %"
      G_GUINT64_FORMAT " episodes, %.1f s: %" G_GUINT64_FORMAT " buffers "
      "pushed, %" G_GUINT64_FORMAT " accepted (%" G_GUINT64_FORMAT
      " not whole frames), %" G_GUINT64_FORMAT " out, %" G_GUINT64_FORMAT
      " dropped by flushes, %" G_GUINT64_FORMAT " caps refused, %"
      G_GUINT64_FORMAT " messages, longest run %d frames\n", totals.actions,
      totals.episodes, took, totals.pushed, totals.accepted,
      totals.short_buffers, totals.out, totals.flushed, totals.refused_caps,
      totals.messages, totals.longest_run);
  /* The run must have streamed, not only been refused. */
  fail_unless (totals.out > 0, "no buffer came out");
}

GST_END_TEST;

static Suite *
fuzz_suite (void)
{
  Suite *s = suite_create ("stableflow-fuzz");
  TCase *tc = tcase_create ("fuzz");
  suite_add_tcase (s, tc);
  tcase_set_timeout (tc, 120);
  tcase_add_test (tc, test_fuzz);
  return s;
}

GST_CHECK_MAIN (fuzz);
