// Prints how much known synthetic shake the stabilizer core leaves (see
// src/stableflow/synthetic_eval.h for the clip and the measure).
//
//   stableflow-synthetic-eval [--option value ...]
// Clip: --width --height --fps --seconds --seed --shake (peak px)
//       --rotation (peak degrees) --low-hz --high-hz --pan-speed (px/s)
//       --sway (peak px of a 0.5-2 Hz sway on top of the shake)
//       --object 0|1 --object-side (share of the height)
// Stabilizer: --k --k-rotation --k-follow --damping intent|path|rest --tripod 0|1
//       --auto-tripod 0|1 (default 1) --window --sigma
//       --max-shift --max-angle --analysis-width --max-features --border zoom|fill|crop|black|replicate
//       --model translation|rigid|similarity
//       --smoother physics|plan --crop (share given up) --cutoff-hz
//       --fill-allowance (share of the width)
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>

#include "stableflow/synthetic_eval.h"

using namespace stableflow;

namespace {

struct Options {
  std::map<std::string, std::string> values;
  double num(const char* key, double fallback) const {
    auto it = values.find(key);
    return it == values.end() ? fallback : std::atof(it->second.c_str());
  }
  std::string str(const char* key, const char* fallback) const {
    auto it = values.find(key);
    return it == values.end() ? fallback : it->second;
  }
};

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; i += 2) {
    if (std::strncmp(argv[i], "--", 2) != 0 || i + 1 >= argc) {
      std::fprintf(stderr, "usage: %s [--option value ...]\n", argv[0]);
      return 2;
    }
    o.values[argv[i] + 2] = argv[i + 1];
  }

  SyntheticClip clip;
  clip.width = static_cast<int>(o.num("width", clip.width));
  clip.height = static_cast<int>(o.num("height", clip.height));
  clip.fps = o.num("fps", clip.fps);
  clip.seconds = o.num("seconds", clip.seconds);
  clip.pan_speed = o.num("pan-speed", clip.pan_speed);
  clip.shake.seed = static_cast<std::uint64_t>(o.num("seed", 1));
  // Peaks are given; the generator clips at 3x its RMS.
  const double peak_px = o.num("shake", 15), peak_deg = o.num("rotation", 1.5);
  clip.shake.translation = peak_px / 3.0;
  clip.shake.rotation = peak_deg / 3.0;
  clip.shake.low_hz = o.num("low-hz", 1);
  clip.shake.high_hz = o.num("high-hz", 12);
  clip.shake.sway = o.num("sway", 0);
  clip.moving_object = o.num("object", 0) != 0;
  clip.object_side = o.num("object-side", clip.object_side);

  StabilizerSettings s;
  s.spring.k = o.num("k", s.spring.k);
  s.spring.k_rotation = o.num("k-rotation", s.spring.k_rotation);
  s.spring.k_follow = o.num("k-follow", s.spring.k_follow);
  s.tripod = o.num("tripod", 0) != 0;
  s.auto_tripod = o.num("auto-tripod", 1) != 0;
  const std::string damping = o.str("damping", "intent");
  s.spring.anchor = damping == "rest"   ? DamperAnchor::kRest
                     : damping == "path" ? DamperAnchor::kPath
                                         : DamperAnchor::kIntent;
  s.smoother = o.str("smoother", "physics") == "plan" ? Smoother::kPlan
                                                       : Smoother::kPhysics;
  s.crop = o.num("crop", s.crop);
  s.cutoff_hz = o.num("cutoff-hz", s.cutoff_hz);
  s.fill_allowance = o.num("fill-allowance", s.fill_allowance);
  s.window = static_cast<int>(o.num("window", s.window));
  s.sigma = o.num("sigma", s.sigma);
  s.max_shift = o.num("max-shift", s.max_shift);
  s.max_angle = o.num("max-angle", s.max_angle);
  s.analysis_width =
      static_cast<int>(o.num("analysis-width", s.analysis_width));
  s.max_features = static_cast<int>(o.num("max-features", s.max_features));
  const std::string border = o.str("border", "");
  if (border == "black") s.border = BorderMode::kBlack;
  if (border == "replicate") s.border = BorderMode::kReplicate;
  if (border == "fill") s.border = BorderMode::kFill;
  if (border == "crop") s.border = BorderMode::kCrop;
  if (border == "zoom") s.border = BorderMode::kZoom;
  const std::string model = o.str("model", "rigid");
  s.model = model == "translation"  ? MotionModel::kTranslation
            : model == "similarity" ? MotionModel::kSimilarity
                                    : MotionModel::kRigid;

  const SyntheticScore r = run_synthetic(clip, s);
  std::printf("clip %dx%d %.0f fps, %d frames, shake peak %.1f px / %.2f deg "
              "at %.1f-%.1f Hz, pan %.1f px/s\n",
              clip.width, clip.height, clip.fps, r.frames_in, peak_px, peak_deg,
              clip.shake.low_hz, clip.shake.high_hz, clip.pan_speed);
  std::printf("frames_out %d\n", r.frames_out);
  if (r.frames_out != r.frames_in) return 1;
  std::printf("jitter_in_px %.3f\njitter_out_px %.3f\n", r.jitter_in_px,
              r.jitter_out_px);
  std::printf("jitter_in_deg %.4f\njitter_out_deg %.4f\n", r.jitter_in_deg,
              r.jitter_out_deg);
  std::printf("reduction_px_percent %.1f\nreduction_deg_percent %.1f\n",
              100 * r.reduction_px(), 100 * r.reduction_deg());
  std::printf("drift_max_px %.2f\ndrift_max_deg %.3f\nzoom_max %.4f\n"
              "cropping %.4f\n",
              r.drift_max_px, r.drift_max_deg, r.zoom, r.cropping);
  std::printf("wander_in_px %.2f\nwander_out_px %.2f\n", r.wander_in_px,
              r.wander_out_px);
  std::printf("uncovered_percent %.2f\n", 100 * r.uncovered);
  return 0;
}
