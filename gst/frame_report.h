/* Per-frame figures of stableflow: one list of named values that feeds the
 * element message, the buffer meta and the CSV file alike.
 * SPDX-License-Identifier: LGPL-2.1-or-later
 */
#pragma once

#include <gst/gst.h>

#include <cstdio>
#include <vector>

#include "stableflow/types.h"

namespace stableflow_gst {

/* Name of the custom meta on each output buffer, and of the structure in it
 * and in the element messages. */
#define STABLEFLOW_FRAME_META_NAME "StableflowFrameMeta"
#define STABLEFLOW_FRAME_STRUCTURE_NAME "stableflow-frame"

struct FrameField
{
  const char *name;
  double value;
  bool integer;
};

/* Translations in pixels, angles in degrees, scales as factors, times in
 * milliseconds. */
std::vector < FrameField > frame_fields (const stableflow::FrameResult & r,
    double warp_seconds);

/* "stableflow-frame" with a "pts" (GstClockTime) and the fields. */
GstStructure *frame_structure (const std::vector < FrameField > &fields,
    GstClockTime pts);

void attach_frame_meta (GstBuffer * buffer, const GstStructure * s);

void write_csv_header (FILE * f, const std::vector < FrameField > &fields);
void write_csv_row (FILE * f, const std::vector < FrameField > &fields,
    GstClockTime pts);

}  // namespace stableflow_gst
