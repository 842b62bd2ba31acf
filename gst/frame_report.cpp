/* SPDX-License-Identifier: LGPL-2.1-or-later */
#include "frame_report.h"

#include <cmath>

namespace stableflow_gst {

namespace {

constexpr double kDegrees = 180.0 / 3.14159265358979323846;

GType
frame_meta_api (void)
{
  static GType type = 0;
  if (g_once_init_enter (&type)) {
    static const gchar *tags[] = { NULL };
    const GstMetaInfo *info = gst_meta_register_custom
        (STABLEFLOW_FRAME_META_NAME, tags, NULL, NULL, NULL);
    g_once_init_leave (&type, info->api);
  }
  return type;
}

}  // namespace

std::vector < FrameField >
frame_fields (const stableflow::FrameResult & r, double warp_seconds)
{
  const stableflow::Similarity & m = r.estimate.motion;
  return {
    {"frame", (double) r.index, true},
    {"motion-valid", r.estimate.valid ? 1.0 : 0.0, true},
    {"features", (double) r.estimate.features, true},
    {"inliers", (double) r.estimate.inliers, true},
    {"scene-cut", r.scene_cut ? 1.0 : 0.0, true},
    {"motion-dx", m.dx, false},
    {"motion-dy", m.dy, false},
    {"motion-angle", m.angle * kDegrees, false},
    {"motion-scale", std::exp (m.log_scale), false},
    {"measured-x", r.measured_path.dx, false},
    {"measured-y", r.measured_path.dy, false},
    {"measured-angle", r.measured_path.angle * kDegrees, false},
    {"physics-x", r.physics_path.dx, false},
    {"physics-y", r.physics_path.dy, false},
    {"physics-angle", r.physics_path.angle * kDegrees, false},
    {"smoothed-x", r.smoothed_path.dx, false},
    {"smoothed-y", r.smoothed_path.dy, false},
    {"smoothed-angle", r.smoothed_path.angle * kDegrees, false},
    {"correction-dx", r.correction.dx, false},
    {"correction-dy", r.correction.dy, false},
    {"correction-angle", r.correction.angle * kDegrees, false},
    {"correction-scale", std::exp (r.correction.log_scale), false},
    {"zoom", r.zoom, false},
    {"uncovered", r.uncovered, false},
    {"estimate-ms", r.estimate_seconds * 1e3, false},
    {"smooth-ms", r.smooth_seconds * 1e3, false},
    {"warp-ms", warp_seconds * 1e3, false},
    {"still-tracks", (double) r.estimate.still, true},
    {"still-cells", (double) r.estimate.still_cells, true},
    {"held-still", r.held_still ? 1.0 : 0.0, true},
  };
}

GstStructure *
frame_structure (const std::vector < FrameField > &fields, GstClockTime pts)
{
  GstStructure *s = gst_structure_new (STABLEFLOW_FRAME_STRUCTURE_NAME,
      "pts", G_TYPE_UINT64, (guint64) pts, NULL);
  for (const FrameField & f:fields) {
    if (f.integer)
      gst_structure_set (s, f.name, G_TYPE_INT, (gint) f.value, NULL);
    else
      gst_structure_set (s, f.name, G_TYPE_DOUBLE, f.value, NULL);
  }
  return s;
}

void
attach_frame_meta (GstBuffer * buffer, const GstStructure * s)
{
  (void) frame_meta_api ();
  GstCustomMeta *meta = gst_buffer_add_custom_meta (buffer,
      STABLEFLOW_FRAME_META_NAME);
  if (!meta)
    return;
  GstStructure *target = gst_custom_meta_get_structure (meta);
  const gint n = gst_structure_n_fields (s);
  for (gint i = 0; i < n; ++i) {
    const gchar *name = gst_structure_nth_field_name (s, i);
    gst_structure_set_value (target, name, gst_structure_get_value (s, name));
  }
}

void
write_csv_header (FILE * f, const std::vector < FrameField > &fields)
{
  fputs ("pts", f);
  for (const FrameField & field:fields)
    fprintf (f, ",%s", field.name);
  fputc ('\n', f);
}

void
write_csv_row (FILE * f, const std::vector < FrameField > &fields,
    GstClockTime pts)
{
  if (GST_CLOCK_TIME_IS_VALID (pts))
    fprintf (f, "%.6f", (double) pts / GST_SECOND);
  for (const FrameField & field:fields) {
    if (field.integer)
      fprintf (f, ",%d", (int) field.value);
    else
      fprintf (f, ",%.6g", field.value);
  }
  fputc ('\n', f);
}

}  // namespace stableflow_gst
