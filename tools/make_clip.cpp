// Writes a synthetic shaky clip with its ground truth, for benchmarks and
// for comparing stabilizers: a camera panning over a scene (a generated
// texture or a photo), shaken by the seeded ShakeGenerator, optionally with
// a moving object and noise.  The truth CSV has the same columns as the
// shake element's (frame,time,dx,dy,angle,zoom) plus the intended pan.
//
//   stableflow-make-clip OUT.avi TRUTH.csv [--option value ...]
// Options: --width --height --fps --seconds --seed --shake (peak px)
//          --rotation (peak degrees) --low-hz --high-hz --pan-speed (px/s)
//          --sway (peak px of a 0.5-2 Hz sway on top of the shake)
//          --scene image.jpg --object 0|1 --object-side (share of the
//          height) --awgn --salt-pepper --blur
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "stableflow/synthetic_eval.h"

using namespace stableflow;

int main(int argc, char** argv) {
  if (argc < 3 || (argc - 3) % 2) {
    std::fprintf(stderr, "usage: %s OUT.avi TRUTH.csv [--option value ...]\n",
                 argv[0]);
    return 2;
  }
  std::map<std::string, std::string> o;
  for (int i = 3; i + 1 < argc; i += 2) o[argv[i] + 2] = argv[i + 1];
  auto num = [&](const char* k, double d) {
    return o.count(k) ? std::atof(o[k].c_str()) : d;
  };

  SyntheticClip clip;
  clip.width = static_cast<int>(num("width", 640));
  clip.height = static_cast<int>(num("height", 360));
  clip.fps = num("fps", 30);
  clip.seconds = num("seconds", 10);
  clip.pan_speed = num("pan-speed", 20);
  clip.shake.seed = static_cast<std::uint64_t>(num("seed", 1));
  clip.shake.translation = num("shake", 15) / 3.0;  // peak -> RMS
  clip.shake.rotation = num("rotation", 1.5) / 3.0;
  clip.shake.low_hz = num("low-hz", 1);
  clip.shake.high_hz = num("high-hz", 12);
  clip.shake.sway = num("sway", 0);
  clip.moving_object = num("object", 0) != 0;
  clip.object_side = num("object-side", clip.object_side);
  clip.noise.awgn_sigma = num("awgn", 0);
  clip.noise.salt_pepper = num("salt-pepper", 0);
  clip.noise.blur_sigma = num("blur", 0);

  cv::Mat scene;
  if (o.count("scene")) {
    scene = cv::imread(o["scene"], cv::IMREAD_GRAYSCALE);
    if (scene.empty()) {
      std::fprintf(stderr, "cannot read %s\n", o["scene"].c_str());
      return 1;
    }
  }
  const SyntheticVideo video(clip, scene);
  cv::VideoWriter writer(argv[1], cv::VideoWriter::fourcc('F', 'F', 'V', '1'),
                         clip.fps, cv::Size(clip.width, clip.height), true);
  if (!writer.isOpened()) {
    std::fprintf(stderr, "cannot write %s\n", argv[1]);
    return 1;
  }
  FILE* truth = std::fopen(argv[2], "w");
  if (!truth) {
    std::fprintf(stderr, "cannot write %s\n", argv[2]);
    return 1;
  }
  std::fputs("frame,time,dx,dy,angle,zoom,intended_x\n", truth);
  cv::Mat gray, bgr;
  for (int i = 0; i < video.frames(); ++i) {
    const Similarity s = video.render(i, gray);
    cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
    writer.write(bgr);
    std::fprintf(truth, "%d,%.6f,%.6f,%.6f,%.8f,1,%.6f\n", i, i / clip.fps,
                 s.dx, s.dy, s.angle, -video.pan_at(i));
  }
  std::fclose(truth);
  return 0;
}
