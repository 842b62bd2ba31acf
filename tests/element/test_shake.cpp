/* Element tests for shake: repeatable, carries its truth, adds the noise
 * asked for.
 * SPDX-License-Identifier: LGPL-2.1-or-later
 */
#include <cmath>
#include <string>
#include <vector>

#include "stableflow/shake.h"

#include <gst/check/gstcheck.h>
#include <gst/check/gstharness.h>

/* Runs `frames` frames of a textured test pattern through shake with the
 * given settings and returns the output bytes and the metas' dx. */
static std::vector < std::string >
run_shake (const gchar * settings, guint frames, std::vector < double >*dx)
{
  gchar *launch = g_strdup_printf ("shake %s", settings);
  GstHarness *h = gst_harness_new_parse (launch);
  g_free (launch);
  gst_harness_add_src_parse (h, "videotestsrc pattern=pinwheel ! capsfilter caps="
      "video/x-raw,format=I420,width=320,height=240,framerate=30/1", FALSE);
  std::vector < std::string > out;
  for (guint i = 0; i < frames; ++i) {
    fail_unless_equals_int (gst_harness_push_from_src (h), GST_FLOW_OK);
    GstBuffer *buf = gst_harness_pull (h);
    GstMapInfo map;
    fail_unless (gst_buffer_map (buf, &map, GST_MAP_READ));
    out.emplace_back ((const char *) map.data, map.size);
    gst_buffer_unmap (buf, &map);
    GstCustomMeta *meta = gst_buffer_get_custom_meta (buf,
        "StableflowShakeMeta");
    fail_unless (meta != NULL);
    gdouble v;
    fail_unless (gst_structure_get_double (gst_custom_meta_get_structure
            (meta), "dx", &v));
    if (dx)
      dx->push_back (v);
    gst_buffer_unref (buf);
  }
  gst_harness_teardown (h);
  return out;
}

GST_START_TEST (test_same_seed_same_bytes)
{
  const gchar *s = "seed=5 translation=6 rotation=0.5 awgn-sigma=8 "
      "salt-pepper=0.02 blur-sigma=0.8";
  const std::vector < std::string > a = run_shake (s, 12, NULL);
  const std::vector < std::string > b = run_shake (s, 12, NULL);
  for (guint i = 0; i < a.size (); ++i)
    fail_unless (a[i] == b[i], "frame %u differs between two runs", i);
  const std::vector < std::string > c =
      run_shake ("seed=6 translation=6 rotation=0.5 awgn-sigma=8 "
      "salt-pepper=0.02 blur-sigma=0.8", 12, NULL);
  fail_if (a[5] == c[5], "another seed gave the same frame");
}

GST_END_TEST;

GST_START_TEST (test_meta_is_the_applied_shake)
{
  std::vector < double >dx;
  run_shake ("seed=3 translation=5 rotation=0 zoom=false", 20, &dx);
  stableflow::ShakeSettings s;
  s.seed = 3;
  s.translation = 5;
  s.rotation = 0;
  const stableflow::ShakeGenerator generator (s);
  for (guint i = 0; i < dx.size (); ++i) {
    /* The shake is a function of the PTS, which videotestsrc rounds to ns. */
    const double t =
        (double) gst_util_uint64_scale (i, GST_SECOND, 30) / GST_SECOND;
    fail_unless (std::fabs (dx[i] - generator.at (t).dx) < 1e-9,
        "frame %u: meta says %f, generator %f", i, dx[i], generator.at (t).dx);
  }
}

GST_END_TEST;

GST_START_TEST (test_noise_is_added_only_when_asked)
{
  const std::vector < std::string > clean = run_shake ("translation=0 "
      "rotation=0 zoom=false", 3, NULL);
  /* No shake and no noise: the frame passes bit-exact. */
  GstHarness *h = gst_harness_new_parse ("identity");
  gst_harness_add_src_parse (h, "videotestsrc pattern=pinwheel ! capsfilter caps="
      "video/x-raw,format=I420,width=320,height=240,framerate=30/1", FALSE);
  gst_harness_push_from_src (h);
  GstBuffer *ref = gst_harness_pull (h);
  GstMapInfo map;
  gst_buffer_map (ref, &map, GST_MAP_READ);
  const std::string reference ((const char *) map.data, map.size);
  gst_buffer_unmap (ref, &map);
  gst_buffer_unref (ref);
  gst_harness_teardown (h);
  fail_unless (clean[0] == reference);

  const std::vector < std::string > noisy = run_shake ("translation=0 "
      "rotation=0 zoom=false awgn-sigma=10", 1, NULL);
  /* The RMS difference is near the sigma asked for (clipping lowers it). */
  double sum2 = 0;
  for (size_t i = 0; i < 320 * 240; ++i) {
    const double d = (double) (guint8) noisy[0][i] - (guint8) reference[i];
    sum2 += d * d;
  }
  const double rms = std::sqrt (sum2 / (320 * 240));
  fail_unless (rms > 7.0 && rms < 11.0, "AWGN RMS %f", rms);
}

GST_END_TEST;

static Suite *
shake_suite (void)
{
  Suite *s = suite_create ("shake");
  TCase *tc = tcase_create ("general");
  suite_add_tcase (s, tc);
  tcase_add_test (tc, test_same_seed_same_bytes);
  tcase_add_test (tc, test_meta_is_the_applied_shake);
  tcase_add_test (tc, test_noise_is_added_only_when_asked);
  return s;
}

GST_CHECK_MAIN (shake);
