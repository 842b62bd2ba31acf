/* Known, repeatable camera shake for testing stabilizers.
 * SPDX-License-Identifier: LGPL-2.1-or-later
 */
/**
 * SECTION:element-shake
 * @title: shake
 *
 * Applies pseudo-random camera shake with known parameters: band-limited
 * translation and rotation (a sum of sinusoids with seeded phases) and
 * optional jolts, and optionally the noise a stabilizer must cope with
 * (Gaussian blur, additive white Gaussian noise, salt and pepper).  The same seed gives the same shake on any machine.  A
 * slight zoom keeps the shaken frame free of empty borders.  Each output
 * buffer carries the transform applied in a custom meta
 * (#GST_SHAKE_META_NAME), and `location` writes the same as CSV rows.
 *
 * ## Example launch line
 * |[
 * gst-launch-1.0 videotestsrc pattern=smpte ! shake translation=10 rotation=1 ! stableflow ! videoconvert ! autovideosink
 * ]|
 */

#include "gstshake.h"

#include <cstdio>
#include <memory>

#include "format_planes.h"
#include "stableflow/border.h"
#include "stableflow/noise.h"
#include "stableflow/shake.h"
#include "stableflow/warper.h"

GST_DEBUG_CATEGORY_STATIC (gst_shake_debug);
#define GST_CAT_DEFAULT gst_shake_debug

enum
{
  PROP_0,
  PROP_SEED,
  PROP_TRANSLATION,
  PROP_ROTATION,
  PROP_LOW_HZ,
  PROP_HIGH_HZ,
  PROP_JOLT_RATE,
  PROP_JOLT_AMPLITUDE,
  PROP_ZOOM,
  PROP_LOCATION,
  PROP_AWGN_SIGMA,
  PROP_SALT_PEPPER,
  PROP_BLUR_SIGMA,
  PROP_SWAY,
};

#define DEFAULT_SEED 1
#define DEFAULT_TRANSLATION 8.0
#define DEFAULT_ROTATION 0.5
#define DEFAULT_LOW_HZ 1.0
#define DEFAULT_HIGH_HZ 12.0
#define DEFAULT_SWAY 0.0
#define DEFAULT_JOLT_RATE 0.0
#define DEFAULT_JOLT_AMPLITUDE 20.0
#define DEFAULT_ZOOM TRUE

struct _GstShake
{
  GstVideoFilter parent;

  /* properties, under the object lock */
  guint64 seed;
  gdouble translation;
  gdouble rotation;
  gdouble low_hz;
  gdouble high_hz;
  gdouble sway;
  gdouble jolt_rate;
  gdouble jolt_amplitude;
  gboolean zoom;
  gchar *location;
  stableflow::NoiseSettings noise;

  /* streaming state */
  guint64 frame_count;
  FILE *csv;
};

#define VIDEO_CAPS GST_VIDEO_CAPS_MAKE (STABLEFLOW_VIDEO_FORMATS)

static GstStaticPadTemplate gst_shake_src_template =
GST_STATIC_PAD_TEMPLATE ("src", GST_PAD_SRC, GST_PAD_ALWAYS,
    GST_STATIC_CAPS (VIDEO_CAPS));
static GstStaticPadTemplate gst_shake_sink_template =
GST_STATIC_PAD_TEMPLATE ("sink", GST_PAD_SINK, GST_PAD_ALWAYS,
    GST_STATIC_CAPS (VIDEO_CAPS));

#define gst_shake_parent_class parent_class
G_DEFINE_TYPE (GstShake, gst_shake, GST_TYPE_VIDEO_FILTER);
GST_ELEMENT_REGISTER_DEFINE (shake, "shake", GST_RANK_NONE, GST_TYPE_SHAKE);

static GType
shake_meta_api_type (void)
{
  static GType type = 0;
  if (g_once_init_enter (&type)) {
    static const gchar *tags[] = { NULL };
    const GstMetaInfo *info =
        gst_meta_register_custom (GST_SHAKE_META_NAME, tags, NULL, NULL, NULL);
    g_once_init_leave (&type, info->api);
  }
  return type;
}

static stableflow::ShakeSettings
gst_shake_snapshot (GstShake * self, gboolean * zoom,
    stableflow::NoiseSettings * noise)
{
  stableflow::ShakeSettings s;
  GST_OBJECT_LOCK (self);
  s.seed = self->seed;
  s.translation = self->translation;
  s.rotation = self->rotation;
  s.low_hz = self->low_hz;
  s.high_hz = self->high_hz;
  s.sway = self->sway;
  s.jolt_rate = self->jolt_rate;
  s.jolt_amplitude = self->jolt_amplitude;
  *zoom = self->zoom;
  *noise = self->noise;
  GST_OBJECT_UNLOCK (self);
  return s;
}

/* The time of a frame: its PTS, else its number at the caps frame rate. */
static double
gst_shake_frame_time (GstShake * self, GstBuffer * buffer)
{
  if (GST_BUFFER_PTS_IS_VALID (buffer))
    return (double) GST_BUFFER_PTS (buffer) / GST_SECOND;
  const GstVideoInfo *info = &GST_VIDEO_FILTER (self)->in_info;
  const double fps = GST_VIDEO_INFO_FPS_N (info) > 0 ?
      (double) GST_VIDEO_INFO_FPS_N (info) / GST_VIDEO_INFO_FPS_D (info) : 30.0;
  return self->frame_count / fps;
}

static GstFlowReturn
gst_shake_transform_frame (GstVideoFilter * filter, GstVideoFrame * in,
    GstVideoFrame * out)
{
  GstShake *self = GST_SHAKE (filter);
  gboolean use_zoom;
  stableflow::NoiseSettings noise;
  const stableflow::ShakeSettings settings = gst_shake_snapshot (self,
      &use_zoom, &noise);
  const stableflow::ShakeGenerator generator (settings);
  const double t = gst_shake_frame_time (self, in->buffer);
  const stableflow::Similarity shake = generator.at (t);
  const int width = GST_VIDEO_FRAME_WIDTH (in);
  const int height = GST_VIDEO_FRAME_HEIGHT (in);

  double zoom = 1.0;
  if (use_zoom) {
    stableflow::CorrectionLimits worst;
    worst.shift_x = worst.shift_y = generator.max_translation ();
    worst.angle = generator.max_angle ();
    zoom = stableflow::crop_zoom (worst, width, height);
  }

  for (guint p = 0; p < GST_VIDEO_FRAME_N_PLANES (in); ++p) {
    const cv::Mat src = stableflow_gst::plane_view (in, p);
    cv::Mat dst = stableflow_gst::plane_view (out, p);
    const cv::Matx23d m = stableflow::plane_warp_matrix (shake, zoom,
        cv::Size (width, height), src.size ());
    stableflow::warp_plane (src, dst, m, stableflow::BorderMode::kReplicate,
        cv::Scalar ());
    if (noise.any ()) {
      /* A different, repeatable noise for each frame and plane. */
      const guint64 noise_seed = settings.seed * 1000003ull +
          self->frame_count * 16ull + p;
      stableflow::add_noise (dst, noise, noise_seed,
          (double) dst.cols / width);
    }
  }

  /* Ground truth, in the output frame's pixels. */
  GstCustomMeta *meta =
      gst_buffer_add_custom_meta (out->buffer, GST_SHAKE_META_NAME);
  if (meta) {
    gst_structure_set (gst_custom_meta_get_structure (meta),
        "dx", G_TYPE_DOUBLE, shake.dx * zoom,
        "dy", G_TYPE_DOUBLE, shake.dy * zoom,
        "angle", G_TYPE_DOUBLE, shake.angle,
        "zoom", G_TYPE_DOUBLE, zoom, NULL);
  }
  if (self->csv) {
    fprintf (self->csv, "%" G_GUINT64_FORMAT ",%.6f,%.6f,%.6f,%.8f,%.6f\n",
        self->frame_count, t, shake.dx * zoom, shake.dy * zoom, shake.angle,
        zoom);
  }
  self->frame_count++;
  return GST_FLOW_OK;
}

static gboolean
gst_shake_start (GstBaseTransform * trans)
{
  GstShake *self = GST_SHAKE (trans);
  self->frame_count = 0;
  (void) shake_meta_api_type ();
  GST_OBJECT_LOCK (self);
  gchar *location = g_strdup (self->location);
  GST_OBJECT_UNLOCK (self);
  if (location && *location) {
    self->csv = fopen (location, "w");
    if (!self->csv) {
      GST_ELEMENT_ERROR (self, RESOURCE, OPEN_WRITE,
          ("Could not open \"%s\" for writing.", location),
          GST_ERROR_SYSTEM);
      g_free (location);
      return FALSE;
    }
    fputs ("frame,time,dx,dy,angle,zoom\n", self->csv);
  }
  g_free (location);
  return TRUE;
}

static gboolean
gst_shake_stop (GstBaseTransform * trans)
{
  GstShake *self = GST_SHAKE (trans);
  if (self->csv) {
    fclose (self->csv);
    self->csv = NULL;
  }
  return TRUE;
}

static void
gst_shake_set_property (GObject * object, guint prop_id,
    const GValue * value, GParamSpec * pspec)
{
  GstShake *self = GST_SHAKE (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_SEED:
      self->seed = g_value_get_uint64 (value);
      break;
    case PROP_TRANSLATION:
      self->translation = g_value_get_double (value);
      break;
    case PROP_ROTATION:
      self->rotation = g_value_get_double (value);
      break;
    case PROP_LOW_HZ:
      self->low_hz = g_value_get_double (value);
      break;
    case PROP_HIGH_HZ:
      self->high_hz = g_value_get_double (value);
      break;
    case PROP_SWAY:
      self->sway = g_value_get_double (value);
      break;
    case PROP_JOLT_RATE:
      self->jolt_rate = g_value_get_double (value);
      break;
    case PROP_JOLT_AMPLITUDE:
      self->jolt_amplitude = g_value_get_double (value);
      break;
    case PROP_ZOOM:
      self->zoom = g_value_get_boolean (value);
      break;
    case PROP_LOCATION:
      g_free (self->location);
      self->location = g_value_dup_string (value);
      break;
    case PROP_AWGN_SIGMA:
      self->noise.awgn_sigma = g_value_get_double (value);
      break;
    case PROP_SALT_PEPPER:
      self->noise.salt_pepper = g_value_get_double (value);
      break;
    case PROP_BLUR_SIGMA:
      self->noise.blur_sigma = g_value_get_double (value);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_shake_get_property (GObject * object, guint prop_id, GValue * value,
    GParamSpec * pspec)
{
  GstShake *self = GST_SHAKE (object);

  GST_OBJECT_LOCK (self);
  switch (prop_id) {
    case PROP_SEED:
      g_value_set_uint64 (value, self->seed);
      break;
    case PROP_TRANSLATION:
      g_value_set_double (value, self->translation);
      break;
    case PROP_ROTATION:
      g_value_set_double (value, self->rotation);
      break;
    case PROP_LOW_HZ:
      g_value_set_double (value, self->low_hz);
      break;
    case PROP_HIGH_HZ:
      g_value_set_double (value, self->high_hz);
      break;
    case PROP_SWAY:
      g_value_set_double (value, self->sway);
      break;
    case PROP_JOLT_RATE:
      g_value_set_double (value, self->jolt_rate);
      break;
    case PROP_JOLT_AMPLITUDE:
      g_value_set_double (value, self->jolt_amplitude);
      break;
    case PROP_ZOOM:
      g_value_set_boolean (value, self->zoom);
      break;
    case PROP_LOCATION:
      g_value_set_string (value, self->location);
      break;
    case PROP_AWGN_SIGMA:
      g_value_set_double (value, self->noise.awgn_sigma);
      break;
    case PROP_SALT_PEPPER:
      g_value_set_double (value, self->noise.salt_pepper);
      break;
    case PROP_BLUR_SIGMA:
      g_value_set_double (value, self->noise.blur_sigma);
      break;
    default:
      G_OBJECT_WARN_INVALID_PROPERTY_ID (object, prop_id, pspec);
      break;
  }
  GST_OBJECT_UNLOCK (self);
}

static void
gst_shake_finalize (GObject * object)
{
  GstShake *self = GST_SHAKE (object);
  g_free (self->location);
  G_OBJECT_CLASS (parent_class)->finalize (object);
}

static void
gst_shake_class_init (GstShakeClass * klass)
{
  GObjectClass *gobject_class = G_OBJECT_CLASS (klass);
  GstElementClass *element_class = GST_ELEMENT_CLASS (klass);
  GstBaseTransformClass *trans_class = GST_BASE_TRANSFORM_CLASS (klass);
  GstVideoFilterClass *filter_class = GST_VIDEO_FILTER_CLASS (klass);
  const GParamFlags playing = (GParamFlags) (G_PARAM_READWRITE |
      G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_PLAYING);
  const GParamFlags ready = (GParamFlags) (G_PARAM_READWRITE |
      G_PARAM_STATIC_STRINGS | GST_PARAM_MUTABLE_READY);

  GST_DEBUG_CATEGORY_INIT (gst_shake_debug, "shake", 0,
      "Synthetic camera shake");

  gobject_class->set_property = gst_shake_set_property;
  gobject_class->get_property = gst_shake_get_property;
  gobject_class->finalize = gst_shake_finalize;

  g_object_class_install_property (gobject_class, PROP_SEED,
      g_param_spec_uint64 ("seed", "Seed",
          "Seed of the pseudo-random shake: the same seed, the same shake",
          0, G_MAXUINT64, DEFAULT_SEED, playing));
  g_object_class_install_property (gobject_class, PROP_TRANSLATION,
      g_param_spec_double ("translation", "Translation",
          "RMS displacement per axis, in pixels (clipped at 3x)", 0.0, 500.0,
          DEFAULT_TRANSLATION, playing));
  g_object_class_install_property (gobject_class, PROP_ROTATION,
      g_param_spec_double ("rotation", "Rotation",
          "RMS rotation, in degrees (clipped at 3x)", 0.0, 10.0,
          DEFAULT_ROTATION, playing));
  g_object_class_install_property (gobject_class, PROP_LOW_HZ,
      g_param_spec_double ("low-hz", "Lowest frequency",
          "Lowest frequency of the shake, in Hz (hand shake: about 1)",
          0.01, 100.0, DEFAULT_LOW_HZ, playing));
  g_object_class_install_property (gobject_class, PROP_HIGH_HZ,
      g_param_spec_double ("high-hz", "Highest frequency",
          "Highest frequency of the shake, in Hz (hand shake: about 12; "
          "vehicle vibration: above 10)", 0.01, 100.0, DEFAULT_HIGH_HZ,
          playing));
  g_object_class_install_property (gobject_class, PROP_SWAY,
      g_param_spec_double ("sway", "Sway",
          "Peak of a walker's sway added to the shake, in pixels per axis, "
          "at 0.5-2 Hz, where most of real handheld shake is (0: none)",
          0.0, 1000.0, DEFAULT_SWAY, playing));
  g_object_class_install_property (gobject_class, PROP_JOLT_RATE,
      g_param_spec_double ("jolt-rate", "Jolt rate",
          "Mean number of jolts a second (0: none)", 0.0, 1.0,
          DEFAULT_JOLT_RATE, playing));
  g_object_class_install_property (gobject_class, PROP_JOLT_AMPLITUDE,
      g_param_spec_double ("jolt-amplitude", "Jolt amplitude",
          "Peak displacement of a jolt, in pixels", 0.0, 500.0,
          DEFAULT_JOLT_AMPLITUDE, playing));
  g_object_class_install_property (gobject_class, PROP_ZOOM,
      g_param_spec_boolean ("zoom", "Zoom",
          "Zoom in just enough that the shaken frame has no empty border",
          DEFAULT_ZOOM, playing));
  g_object_class_install_property (gobject_class, PROP_LOCATION,
      g_param_spec_string ("location", "Location",
          "CSV file to write each frame's applied shake to (none if unset)",
          NULL, ready));

  g_object_class_install_property (gobject_class, PROP_AWGN_SIGMA,
      g_param_spec_double ("awgn-sigma", "AWGN sigma",
          "Standard deviation of additive white Gaussian noise, in 8-bit "
          "levels (0: none)", 0.0, 255.0, 0.0, playing));
  g_object_class_install_property (gobject_class, PROP_SALT_PEPPER,
      g_param_spec_double ("salt-pepper", "Salt and pepper",
          "Fraction of samples set to black or white (0: none)", 0.0, 1.0,
          0.0, playing));
  g_object_class_install_property (gobject_class, PROP_BLUR_SIGMA,
      g_param_spec_double ("blur-sigma", "Blur sigma",
          "Standard deviation of a Gaussian blur, in pixels (0: none)", 0.0,
          50.0, 0.0, playing));

  gst_element_class_set_static_metadata (element_class,
      "Camera shake generator", "Filter/Effect/Video",
      "Applies known, repeatable pseudo-random camera shake",
      "StableFlow developers");
  gst_element_class_add_static_pad_template (element_class,
      &gst_shake_sink_template);
  gst_element_class_add_static_pad_template (element_class,
      &gst_shake_src_template);

  trans_class->start = GST_DEBUG_FUNCPTR (gst_shake_start);
  trans_class->stop = GST_DEBUG_FUNCPTR (gst_shake_stop);
  filter_class->transform_frame = GST_DEBUG_FUNCPTR (gst_shake_transform_frame);
}

static void
gst_shake_init (GstShake * self)
{
  self->seed = DEFAULT_SEED;
  self->translation = DEFAULT_TRANSLATION;
  self->rotation = DEFAULT_ROTATION;
  self->low_hz = DEFAULT_LOW_HZ;
  self->high_hz = DEFAULT_HIGH_HZ;
  self->sway = DEFAULT_SWAY;
  self->jolt_rate = DEFAULT_JOLT_RATE;
  self->jolt_amplitude = DEFAULT_JOLT_AMPLITUDE;
  self->zoom = DEFAULT_ZOOM;
  /* Every frame must be shaken: dropping one would shift the truth. */
  gst_base_transform_set_qos_enabled (GST_BASE_TRANSFORM (self), FALSE);
}
