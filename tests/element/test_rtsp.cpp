/* stableflow behind a live RTSP camera: a real RTSP server on loopback
 * serves shaky H.264 (videotestsrc ! shake ! x264enc), a client pipeline
 * receives, decodes and stabilizes it, and the test checks the live rate,
 * the latency, that every frame into stableflow comes out, that the output
 * is steadier than the input, and that the client gets going again after
 * the camera goes away and comes back.
 *
 * The server runs in a child process (this binary with --serve PORT), so
 * that "the camera goes away" is a process killed with all its sockets, as
 * when a real camera loses power or reboots.
 * SPDX-License-Identifier: LGPL-2.1-or-later
 */
/* C++ and OpenCV headers first: check's fail() macros clash with
 * iostream members of the same name. */
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>

#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gst/check/gstcheck.h>
#include <gst/base/gstbasesink.h>
#include <gst/rtsp-server/rtsp-server.h>
#include <gst/video/video.h>

#define FPS 30
#define FRAME_DURATION (GST_SECOND / FPS)
/* stableflow's default window of 15 holds (15 - 1) / 2 frames. */
#define DELAY_FRAMES 7
#define MOUNT "/shaky"

/* The camera: a textured, moving-free scene (pinwheel has corners all
 * over), shaken with known band-limited jitter and no rotation, so that the
 * test's own phase correlation measures the motion; zero-latency H.264 with
 * a key frame every half second, so that a client (re)joining decodes
 * soon. */
static const char *kCameraLaunch =
    "( videotestsrc is-live=true pattern=pinwheel "
    "! video/x-raw,width=320,height=240,framerate=30/1 "
    "! shake seed=5 translation=4 rotation=0 "
    "! videoconvert ! video/x-raw,format=I420 "
    "! x264enc tune=zerolatency speed-preset=ultrafast key-int-max=15 "
    "! rtph264pay name=pay0 pt=96 config-interval=-1 )";

/* ---- the server process ---- */

static gboolean
quit_on_stdin (GIOChannel *, GIOCondition, gpointer loop)
{
  /* The test closed our stdin or died: a server must not outlive it. */
  g_main_loop_quit ((GMainLoop *) loop);
  return G_SOURCE_REMOVE;
}

static int
serve (const char *port)
{
  GMainLoop *loop = g_main_loop_new (NULL, FALSE);
  GstRTSPServer *server = gst_rtsp_server_new ();
  gst_rtsp_server_set_address (server, "127.0.0.1");
  gst_rtsp_server_set_service (server, port);
  GstRTSPMountPoints *mounts = gst_rtsp_server_get_mount_points (server);
  GstRTSPMediaFactory *factory = gst_rtsp_media_factory_new ();
  gst_rtsp_media_factory_set_launch (factory, kCameraLaunch);
  gst_rtsp_mount_points_add_factory (mounts, MOUNT, factory);
  g_object_unref (mounts);
  if (gst_rtsp_server_attach (server, NULL) == 0) {
    fprintf (stderr, "server: could not listen on port %s\n", port);
    return 1;
  }
  /* Port 0 asked the system for a free one: tell the test which. */
  printf ("%d\n", gst_rtsp_server_get_bound_port (server));
  fflush (stdout);
  GIOChannel *in = g_io_channel_unix_new (STDIN_FILENO);
  g_io_add_watch (in, (GIOCondition) (G_IO_IN | G_IO_HUP | G_IO_ERR),
      quit_on_stdin, loop);
  g_main_loop_run (loop);
  g_io_channel_unref (in);
  g_object_unref (server);
  g_main_loop_unref (loop);
  return 0;
}

/* The test's handle on a server process. */
struct Server
{
  GPid pid = 0;
  gint to_child = -1;
  int port = 0;

  /* Starts a server on `port` (0: any free one); false if it did not say
   * it was listening within 10 s. */
  bool start (int wanted)
  {
    gchar *port_arg = g_strdup_printf ("%d", wanted);
    /* This very binary, in server mode. */
    gchar *argv[] = { (gchar *) "/proc/self/exe", (gchar *) "--serve",
      port_arg, NULL
    };
    gint from_child = -1;
    GError *error = NULL;
    const gboolean spawned = g_spawn_async_with_pipes (NULL, argv, NULL,
        G_SPAWN_DO_NOT_REAP_CHILD, NULL, NULL, &pid, &to_child, &from_child,
        NULL, &error);
    g_free (port_arg);
    if (!spawned) {
      GST_ERROR ("could not start the server: %s", error->message);
      g_error_free (error);
      return false;
    }
    char line[32] = { 0 };
    size_t got = 0;
    const gint64 deadline = g_get_monotonic_time () + 10 * G_USEC_PER_SEC;
    while (got < sizeof line - 1 && !strchr (line, '\n')) {
      const gint64 left = deadline - g_get_monotonic_time ();
      struct pollfd p = { from_child, POLLIN, 0 };
      if (left <= 0 || poll (&p, 1, (int) (left / 1000)) <= 0)
        break;
      const ssize_t n = read (from_child, line + got, sizeof line - 1 - got);
      if (n <= 0)
        break;
      got += n;
    }
    close (from_child);
    port = atoi (line);
    if (port <= 0) {
      stop ();
      return false;
    }
    return true;
  }

  /* Kills it at once, as a camera losing power. */
  void stop ()
  {
    if (pid > 0) {
      kill (pid, SIGKILL);
      waitpid (pid, NULL, 0);
      g_spawn_close_pid (pid);
      pid = 0;
    }
    if (to_child >= 0) {
      close (to_child);
      to_child = -1;
    }
  }

  ~Server ()
  {
    stop ();
  }
};

/* ---- the client ---- */

struct Frame
{
  GstClockTime pts;
  gint64 arrival_us;            /* monotonic, at stableflow's src pad */
  cv::Mat luma;                 /* a copy, for the test's own estimate */
};

/* The per-frame figures of stableflow's meta that the checks use. */
struct Figures
{
  gint frame = -1;
  gint motion_valid = 0;
  double motion_dx = 0, motion_dy = 0;
  double measured_x = 0, measured_y = 0;
  double correction_dx = 0, correction_dy = 0;
};

/* What crossed stableflow's pads, recorded by probes (streaming thread)
 * and read by the test (its own thread) under the lock. */
struct Record
{
  std::mutex lock;
  std::vector < Frame > in, out;
  std::vector < Figures > figures;
  int missing_meta = 0;
  int stream_starts = 0;
  int flushes = 0;
  bool eos_out = false;

  void clear ()
  {
    std::lock_guard < std::mutex > g (lock);
    in.clear ();
    out.clear ();
    figures.clear ();
    missing_meta = stream_starts = flushes = 0;
    eos_out = false;
  }
  size_t n_in ()
  {
    std::lock_guard < std::mutex > g (lock);
    return in.size ();
  }
  size_t n_out ()
  {
    std::lock_guard < std::mutex > g (lock);
    return out.size ();
  }
};

/* Frames kept for the test's own motion estimate (of ~150 per run). */
#define KEEP_LUMA 200

static cv::Mat
copy_luma (GstPad * pad, GstBuffer * buf)
{
  GstCaps *caps = gst_pad_get_current_caps (pad);
  GstVideoInfo info;
  cv::Mat out;
  if (caps && gst_video_info_from_caps (&info, caps)) {
    GstVideoFrame frame;
    if (gst_video_frame_map (&frame, &info, buf, GST_MAP_READ)) {
      /* I420 from the decoder: plane 0 is the luma. */
      cv::Mat (GST_VIDEO_FRAME_HEIGHT (&frame), GST_VIDEO_FRAME_WIDTH (&frame),
          CV_8UC1, GST_VIDEO_FRAME_PLANE_DATA (&frame, 0),
          GST_VIDEO_FRAME_PLANE_STRIDE (&frame, 0)).copyTo (out);
      gst_video_frame_unmap (&frame);
    }
  }
  if (caps)
    gst_caps_unref (caps);
  return out;
}

static double
field (const GstStructure * s, const char *name)
{
  gdouble v = 0;
  fail_unless (gst_structure_get_double (s, name, &v), "no %s", name);
  return v;
}

static GstPadProbeReturn
on_sink_pad (GstPad * pad, GstPadProbeInfo * info, gpointer data)
{
  Record *rec = (Record *) data;
  if (info->type & GST_PAD_PROBE_TYPE_BUFFER) {
    GstBuffer *buf = GST_PAD_PROBE_INFO_BUFFER (info);
    std::lock_guard < std::mutex > g (rec->lock);
    rec->in.push_back ({GST_BUFFER_PTS (buf), g_get_monotonic_time (),
            rec->in.size () < KEEP_LUMA ? copy_luma (pad, buf) : cv::Mat ()});
  } else if (info->type & GST_PAD_PROBE_TYPE_EVENT_BOTH) {
    GstEvent *ev = GST_PAD_PROBE_INFO_EVENT (info);
    std::lock_guard < std::mutex > g (rec->lock);
    if (GST_EVENT_TYPE (ev) == GST_EVENT_STREAM_START)
      rec->stream_starts++;
    else if (GST_EVENT_TYPE (ev) == GST_EVENT_FLUSH_STOP)
      rec->flushes++;
  }
  return GST_PAD_PROBE_OK;
}

static GstPadProbeReturn
on_src_pad (GstPad * pad, GstPadProbeInfo * info, gpointer data)
{
  Record *rec = (Record *) data;
  if (info->type & GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM) {
    if (GST_EVENT_TYPE (GST_PAD_PROBE_INFO_EVENT (info)) == GST_EVENT_EOS) {
      std::lock_guard < std::mutex > g (rec->lock);
      rec->eos_out = true;
    }
    return GST_PAD_PROBE_OK;
  }
  GstBuffer *buf = GST_PAD_PROBE_INFO_BUFFER (info);
  Figures f;
  GstCustomMeta *meta = gst_buffer_get_custom_meta (buf,
      "StableflowFrameMeta");
  std::lock_guard < std::mutex > g (rec->lock);
  if (meta) {
    const GstStructure *s = gst_custom_meta_get_structure (meta);
    gst_structure_get_int (s, "frame", &f.frame);
    gst_structure_get_int (s, "motion-valid", &f.motion_valid);
    f.motion_dx = field (s, "motion-dx");
    f.motion_dy = field (s, "motion-dy");
    f.measured_x = field (s, "measured-x");
    f.measured_y = field (s, "measured-y");
    f.correction_dx = field (s, "correction-dx");
    f.correction_dy = field (s, "correction-dy");
  } else {
    rec->missing_meta++;
  }
  rec->figures.push_back (f);
  rec->out.push_back ({GST_BUFFER_PTS (buf), g_get_monotonic_time (),
          rec->out.size () < KEEP_LUMA ? copy_luma (pad, buf) : cv::Mat ()});
  return GST_PAD_PROBE_OK;
}

static void
link_to_depay (GstElement *, GstPad * pad, GstElement * depay)
{
  GstPad *sinkpad = gst_element_get_static_pad (depay, "sink");
  if (!gst_pad_is_linked (sinkpad))
    gst_pad_link (pad, sinkpad);
  gst_object_unref (sinkpad);
}

struct Client
{
  GstElement *pipeline = NULL;
  GstElement *stableflow = NULL;
  GstElement *sink = NULL;
  GstBus *bus = NULL;
  Record rec;
  GstMessage *error = NULL;     /* the first error since the last clear */
  bool warned = false;          /* a warning since then */
  bool eos = false;

  explicit Client (int port)
  {
    /* TCP interleaved: what crosses firewalls to real cameras, and on
     * loopback the same every run.  fakesink stands for a display: it
     * renders on the clock, and max-lateness drops what comes later than
     * 20 ms past its time, as video sinks do, so a latency reported too
     * small shows up as frames dropped there.  QoS is off on it, so that
     * nothing upstream drops frames either. */
    gchar *launch = g_strdup_printf ("rtspsrc name=src "
        "location=rtsp://127.0.0.1:%d" MOUNT " protocols=tcp latency=100 "
        "rtph264depay name=depay ! avdec_h264 ! videoconvert "
        "! stableflow name=sf "
        "! fakesink name=sink sync=true qos=false max-lateness=20000000", port);
    GError *err = NULL;
    pipeline = gst_parse_launch (launch, &err);
    g_free (launch);
    fail_unless (pipeline != NULL && err == NULL,
        "could not make the client (rtspsrc, rtph264depay, avdec_h264: "
        "gstreamer1.0-plugins-good and gstreamer1.0-libav): %s",
        err ? err->message : "?");
    /* rtspsrc makes new pads each time it connects; a link made by
     * gst_parse_launch would hold for the first only. */
    GstElement *src = gst_bin_get_by_name (GST_BIN (pipeline), "src");
    GstElement *depay = gst_bin_get_by_name (GST_BIN (pipeline), "depay");
    g_signal_connect_object (src, "pad-added", G_CALLBACK (link_to_depay),
        depay, (GConnectFlags) 0);
    gst_object_unref (src);
    gst_object_unref (depay);
    stableflow = gst_bin_get_by_name (GST_BIN (pipeline), "sf");
    sink = gst_bin_get_by_name (GST_BIN (pipeline), "sink");
    GstPad *sinkpad = gst_element_get_static_pad (stableflow, "sink");
    GstPad *srcpad = gst_element_get_static_pad (stableflow, "src");
    gst_pad_add_probe (sinkpad, (GstPadProbeType) (GST_PAD_PROBE_TYPE_BUFFER
            | GST_PAD_PROBE_TYPE_EVENT_BOTH), on_sink_pad, &rec, NULL);
    gst_pad_add_probe (srcpad, (GstPadProbeType) (GST_PAD_PROBE_TYPE_BUFFER
            | GST_PAD_PROBE_TYPE_EVENT_DOWNSTREAM), on_src_pad, &rec, NULL);
    gst_object_unref (sinkpad);
    gst_object_unref (srcpad);
    bus = gst_element_get_bus (pipeline);
  }

  ~Client ()
  {
    gst_element_set_state (pipeline, GST_STATE_NULL);
    if (error)
      gst_message_unref (error);
    gst_object_unref (bus);
    gst_object_unref (sink);
    gst_object_unref (stableflow);
    gst_object_unref (pipeline);
  }

  void play ()
  {
    if (error)
      gst_message_unref (error);
    error = NULL;
    warned = false;
    eos = false;
    fail_if (gst_element_set_state (pipeline, GST_STATE_PLAYING) ==
        GST_STATE_CHANGE_FAILURE);
  }

  /* Handles the bus until `done` holds or `seconds` pass; says whether it
   * held.  Every wait of the test is one of these: none can hang. */
  bool wait_for (double seconds, const std::function < bool () > &done)
  {
    const gint64 deadline = g_get_monotonic_time () +
        (gint64) (seconds * G_USEC_PER_SEC);
    while (!done ()) {
      if (g_get_monotonic_time () >= deadline)
        return false;
      GstMessage *msg = gst_bus_timed_pop (bus, 20 * GST_MSECOND);
      if (!msg)
        continue;
      switch (GST_MESSAGE_TYPE (msg)) {
        case GST_MESSAGE_ERROR:
          if (!error) {
            GError *e = NULL;
            gchar *dbg = NULL;
            gst_message_parse_error (msg, &e, &dbg);
            GST_INFO ("client error from %s: %s (%s)",
                GST_MESSAGE_SRC_NAME (msg), e->message, dbg);
            g_error_free (e);
            g_free (dbg);
            error = gst_message_ref (msg);
          }
          break;
        case GST_MESSAGE_WARNING:{
          GError *e = NULL;
          gst_message_parse_warning (msg, &e, NULL);
          GST_INFO ("client warning from %s: %s", GST_MESSAGE_SRC_NAME (msg),
              e->message);
          g_error_free (e);
          warned = true;
          break;
        }
        case GST_MESSAGE_EOS:
          eos = true;
          break;
        case GST_MESSAGE_LATENCY:
          /* What an application does: have the pipeline redistribute it. */
          gst_bin_recalculate_latency (GST_BIN (pipeline));
          break;
        default:
          break;
      }
      gst_message_unref (msg);
    }
    return true;
  }

  guint64 sink_dropped ()
  {
    GstStructure *stats = NULL;
    g_object_get (sink, "stats", &stats, NULL);
    guint64 dropped = 0;
    gst_structure_get_uint64 (stats, "dropped", &dropped);
    gst_structure_free (stats);
    return dropped;
  }
};

/* ---- checks ---- */

static void
shift (const cv::Mat & a, const cv::Mat & b, cv::Point2d * d)
{
  /* Central half: away from the crop's and the shake's borders. */
  const cv::Rect centre (a.cols / 4, a.rows / 4, a.cols / 2, a.rows / 2);
  cv::Mat fa, fb;
  a (centre).convertTo (fa, CV_64F);
  b (centre).convertTo (fb, CV_64F);
  *d = cv::phaseCorrelate (fa, fb);
}

/* RMS frame-to-frame shift of the frames from `first` on, measured by the
 * test itself (phase correlation), independent of stableflow's tracker. */
static double
rms_shift (const std::vector < Frame > &frames, size_t first)
{
  double sum2 = 0;
  int n = 0;
  for (size_t i = first + 1; i < frames.size (); ++i) {
    if (frames[i].luma.empty () || frames[i - 1].luma.empty ())
      break;
    cv::Point2d d;
    shift (frames[i - 1].luma, frames[i].luma, &d);
    sum2 += d.dot (d);
    ++n;
  }
  fail_unless (n >= 30, "only %d frame pairs to measure", n);
  return std::sqrt (sum2 / n);
}

/* Every frame into stableflow came out, in order, with its timestamp, and
 * no more than its delay is held; with `drained`, none is held. */
static void
check_every_frame_out (Record & rec, bool drained)
{
  std::lock_guard < std::mutex > g (rec.lock);
  const size_t n_in = rec.in.size (), n_out = rec.out.size ();
  fail_unless (n_out <= n_in, "%zu out of %zu in", n_out, n_in);
  for (size_t i = 0; i < n_out; ++i) {
    fail_unless (rec.out[i].pts == rec.in[i].pts,
        "frame %zu out has PTS %" GST_TIME_FORMAT ", in %" GST_TIME_FORMAT,
        i, GST_TIME_ARGS (rec.out[i].pts), GST_TIME_ARGS (rec.in[i].pts));
  }
  if (drained) {
    fail_unless (n_in == n_out, "%zu in, %zu out", n_in, n_out);
  } else {
    /* The probes run on the streaming thread: between the two a frame may
     * be in stableflow's hands. */
    fail_unless (n_in - n_out <= DELAY_FRAMES + 1, "%zu in, %zu out",
        n_in, n_out);
  }
  fail_unless_equals_int (rec.missing_meta, 0);
}

/* Output rate over the frames from `first` on, frames per second of wall
 * time. */
static double
live_rate (Record & rec, size_t first)
{
  std::lock_guard < std::mutex > g (rec.lock);
  const size_t last = rec.out.size () - 1;
  fail_unless (last > first + 30);
  return (double) (last - first) * G_USEC_PER_SEC /
      (rec.out[last].arrival_us - rec.out[first].arrival_us);
}

static GstClockTime
latency_of (GstPad * pad, bool peer)
{
  GstQuery *q = gst_query_new_latency ();
  fail_unless (peer ? gst_pad_peer_query (pad, q) : gst_pad_query (pad, q));
  gboolean live;
  GstClockTime min, max;
  gst_query_parse_latency (q, &live, &min, &max);
  fail_unless (live, "the client's stream is not live");
  gst_query_unref (q);
  return min;
}

/* ---- the test ---- */

GST_START_TEST (test_live_rtsp_camera)
{
  Server server;
  fail_unless (server.start (0), "the RTSP server did not start");
  GST_INFO ("server on port %d", server.port);
  Client client (server.port);
  Record & rec = client.rec;

  /* Run 1: receive, stabilize, 150 frames (5 s at the live rate). */
  client.play ();
  fail_unless (client.wait_for (20, [&] {
            return client.error || rec.n_out () >= 150;}),
      "only %zu frames in 20 s", rec.n_out ());
  fail_unless (client.error == NULL, "client error while streaming");
  check_every_frame_out (rec, false);

  /* About the live rate, once going (the first second includes the
   * window filling and the jitterbuffer's wait). */
  const double rate = live_rate (rec, 30);
  GST_INFO ("run 1: %.1f frames/s out of stableflow", rate);
  fail_unless (rate > 0.8 * FPS && rate < 1.2 * FPS, "%.1f frames/s", rate);

  /* Latency: stableflow adds its 7 frames to what is upstream of it, and
   * the pipeline's answer (what it configures its sink with) has it. */
  GstPad *sf_sink = gst_element_get_static_pad (client.stableflow, "sink");
  GstPad *sf_src = gst_element_get_static_pad (client.stableflow, "src");
  const GstClockTime upstream = latency_of (sf_sink, true);
  const GstClockTime with_ours = latency_of (sf_src, false);
  gst_object_unref (sf_sink);
  gst_object_unref (sf_src);
  fail_unless_equals_uint64 (with_ours - upstream,
      DELAY_FRAMES * FRAME_DURATION);
  GstQuery *q = gst_query_new_latency ();
  fail_unless (gst_element_query (client.pipeline, q));
  GstClockTime pipeline_min;
  gst_query_parse_latency (q, NULL, &pipeline_min, NULL);
  gst_query_unref (q);
  const GstClockTime configured =
      gst_base_sink_get_latency (GST_BASE_SINK (client.sink));
  GST_INFO ("latency: upstream %" GST_TIME_FORMAT ", with stableflow %"
      GST_TIME_FORMAT ", pipeline %" GST_TIME_FORMAT ", sink configured %"
      GST_TIME_FORMAT, GST_TIME_ARGS (upstream), GST_TIME_ARGS (with_ours),
      GST_TIME_ARGS (pipeline_min), GST_TIME_ARGS (configured));
  fail_unless (pipeline_min >= with_ours);
  fail_unless (configured >= with_ours);
  /* With that latency the frames reach the sink in time: a display would
   * have shown every one. */
  const guint64 late = client.sink_dropped ();
  GST_INFO ("run 1: %" G_GUINT64_FORMAT " of %zu frames late at the sink",
      late, rec.n_out ());
  fail_unless (late * 20 <= rec.n_out (), "%" G_GUINT64_FORMAT
      " frames came too late to show", late);

  /* Steadier: the test's own measure of the frame-to-frame shift, of the
   * frames into and out of stableflow once the window has filled. */
  {
    const double before = rms_shift (rec.in, DELAY_FRAMES);
    const double after = rms_shift (rec.out, DELAY_FRAMES);
    GST_INFO ("run 1: frame-to-frame shift %.2f px in, %.2f px out "
        "(phase correlation)", before, after);
    fail_unless (before > 1.0, "the camera's shake is too weak: %.2f", before);
    fail_unless (after < 0.3 * before, "%.2f px out of %.2f in", after,
        before);
  }
  /* And the element's own figures say the same: the output's motion is the
   * measured motion plus the change of correction. */
  {
    std::lock_guard < std::mutex > g (rec.lock);
    double in2 = 0, out2 = 0;
    int n = 0;
    for (size_t i = DELAY_FRAMES + 1; i < rec.figures.size (); ++i) {
      const Figures & a = rec.figures[i - 1], &b = rec.figures[i];
      fail_unless_equals_int (b.frame, a.frame + 1);
      if (!b.motion_valid)
        continue;
      const double ox = b.motion_dx + b.correction_dx - a.correction_dx;
      const double oy = b.motion_dy + b.correction_dy - a.correction_dy;
      in2 += b.motion_dx * b.motion_dx + b.motion_dy * b.motion_dy;
      out2 += ox * ox + oy * oy;
      ++n;
    }
    fail_unless (n > 100, "motion known in only %d frames", n);
    GST_INFO ("run 1: stableflow's figures: %.2f px in, %.2f px out",
        std::sqrt (in2 / n), std::sqrt (out2 / n));
    fail_unless (out2 < 0.3 * 0.3 * in2);
  }

  /* The camera goes away mid-stream, and comes back on the same address. */
  const size_t out_before_outage = rec.n_out ();
  server.stop ();
  const gint64 outage = g_get_monotonic_time ();
  /* rtspsrc tells the application: an error, or (1.22, TCP) a warning
   * that the server closed the connection, after which it waits. */
  fail_unless (client.wait_for (5, [&] {
            return client.error || client.warned;}),
      "the client did not notice the server going away in 5 s");
  GST_INFO ("after the outage: %s, %zu frames since",
      client.error ? "error" : "warning", rec.n_out () - out_before_outage);
  check_every_frame_out (rec, false);
  fail_unless (server.start (server.port), "the server did not come back");

  /* What an application does then: restart the pipeline. */
  fail_unless (gst_element_set_state (client.pipeline, GST_STATE_NULL) ==
      GST_STATE_CHANGE_SUCCESS);
  rec.clear ();
  client.play ();
  fail_unless (client.wait_for (20, [&] {
            return client.error || rec.n_out () >= 90;}),
      "only %zu frames in 20 s after the restart", rec.n_out ());
  fail_unless (client.error == NULL, "client error after the restart");
  GST_INFO ("frames again %.1f s after the outage",
      (g_get_monotonic_time () - outage) / 1e6);
  {
    /* stableflow started afresh: a new stream, and its figures begin
     * again at frame 0, with no motion measured against a frame of the
     * old stream. */
    std::lock_guard < std::mutex > g (rec.lock);
    fail_unless (rec.stream_starts >= 1);
    fail_unless_equals_int (rec.figures[0].frame, 0);
    fail_unless_equals_int (rec.figures[0].motion_valid, 0);
    fail_unless (rec.figures[0].measured_x == 0
        && rec.figures[0].measured_y == 0);
  }
  check_every_frame_out (rec, false);
  const double rate2 = live_rate (rec, rec.n_out () - 45);
  GST_INFO ("after the outage: %.1f frames/s", rate2);
  fail_unless (rate2 > 0.8 * FPS && rate2 < 1.2 * FPS, "%.1f frames/s", rate2);

  /* End of stream: every frame held comes out, none is lost. */
  gst_element_send_event (client.pipeline, gst_event_new_eos ());
  fail_unless (client.wait_for (10, [&] {
            return client.eos || client.error;}), "no EOS in 10 s");
  fail_unless (client.error == NULL);
  check_every_frame_out (rec, true);
}

GST_END_TEST;

static Suite *
rtsp_suite (void)
{
  Suite *s = suite_create ("stableflow-rtsp");
  TCase *tc = tcase_create ("live");
  /* The whole run takes ~15 s; a stuck one is cut well before meson's. */
  tcase_set_timeout (tc, 60);
  tcase_add_test (tc, test_live_rtsp_camera);
  suite_add_tcase (s, tc);
  return s;
}

int
main (int argc, char **argv)
{
  if (argc == 3 && strcmp (argv[1], "--serve") == 0) {
    gst_init (NULL, NULL);
    return serve (argv[2]);
  }
  gst_check_init (&argc, &argv);
  return gst_check_run_suite (rtsp_suite (), "stableflow-rtsp", __FILE__);
}
