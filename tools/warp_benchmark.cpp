// The warp alone, side by side with OpenCV's warpAffine on the same I420
// planes in one run: ms per frame (three planes) and the ratio.
//
//   stableflow-warp-benchmark [--sizes 640x360,1280x720,1920x1080]
//                             [--frames 60] [--rounds 5]
//   stableflow-warp-benchmark --raw FILE --format i420|rgb --width W
//                             --height H --warp plane|opencv [--threads N]
//
// The second form warps every frame of a raw file by one fixed correction
// (that of tools/benchmark-speed's warpAffine row) and writes nothing: a
// process for benchmark-speed to time, with warp_plane (the element's
// warp) or cv::warpAffine on N OpenCV threads (default 1).
//
// Each round times every row over the same frames, rows interleaved, so a
// busy moment of the (shared, noisy) machine falls on all of them; the
// figure is the median round.  The corrections change every frame, as a
// stabilizer's do: rotation within 2 degrees, zoom 1.0-1.1, shifts of tens
// of pixels.  The last column is the largest difference from warpAffine's
// output over the run, in grey levels.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include "stableflow/fast_warp.h"
#include "stableflow/synthetic_scene.h"
#include "stableflow/warper.h"

using namespace stableflow;

namespace {

struct Frame {
  std::vector<cv::Mat> planes;  // Y, U, V
};

Frame make_frame(cv::Size luma) {
  const cv::Size chroma(luma.width / 2, luma.height / 2);
  return {{make_texture(luma, 1), make_texture(chroma, 2),
           make_texture(chroma, 3)}};
}

Frame blank_like(const Frame& f) {
  Frame out;
  for (const cv::Mat& p : f.planes) out.planes.emplace_back(p.size(), p.type());
  return out;
}

// Frame k's correction, per plane.
std::vector<cv::Matx23d> maps_of(int k, const Frame& f) {
  const cv::Size frame = f.planes[0].size();
  const double scale = frame.width / 640.0;
  Similarity c;
  c.angle = 2.0 * CV_PI / 180 * std::sin(k * 0.3);
  c.dx = 20 * scale * std::sin(k * 0.23);
  c.dy = 12 * scale * std::cos(k * 0.19);
  const double zoom = 1.05 + 0.05 * std::sin(k * 0.17);
  std::vector<cv::Matx23d> maps;
  for (const cv::Mat& p : f.planes)
    maps.push_back(plane_warp_matrix(c, zoom, frame, p.size()));
  return maps;
}

using PlaneWarp = std::function<void(const cv::Mat&, cv::Mat&, const cv::Matx23d&)>;

struct Row {
  std::string name;
  int threads;  // OpenCV's threads while it runs (fast_warp_parallel's too)
  PlaneWarp warp;
  std::vector<double> rounds;  // ms per frame
  double largest_difference = 0;
};

void warp_affine(const cv::Mat& src, cv::Mat& dst, const cv::Matx23d& m) {
  cv::warpAffine(src, dst, cv::Mat(m), dst.size(), cv::INTER_LINEAR,
                 cv::BORDER_REPLICATE);
}

double time_row(Row& row, const Frame& src, Frame& dst, int frames) {
  cv::setNumThreads(row.threads);
  const auto start = std::chrono::steady_clock::now();
  for (int k = 0; k < frames; ++k) {
    const std::vector<cv::Matx23d> maps = maps_of(k, src);
    for (size_t p = 0; p < src.planes.size(); ++p)
      row.warp(src.planes[p], dst.planes[p], maps[p]);
  }
  const std::chrono::duration<double, std::milli> spent =
      std::chrono::steady_clock::now() - start;
  return spent.count() / frames;
}

// The largest difference from warpAffine over the frames.
double largest_difference(Row& row, const Frame& src, int frames) {
  Frame ours = blank_like(src), theirs = blank_like(src);
  double largest = 0;
  for (int k = 0; k < frames; ++k) {
    const std::vector<cv::Matx23d> maps = maps_of(k, src);
    for (size_t p = 0; p < src.planes.size(); ++p) {
      row.warp(src.planes[p], ours.planes[p], maps[p]);
      warp_affine(src.planes[p], theirs.planes[p], maps[p]);
      double d;
      cv::minMaxLoc(cv::abs(ours.planes[p] - theirs.planes[p]) +
                        cv::abs(theirs.planes[p] - ours.planes[p]),
                    nullptr, &d);
      largest = std::max(largest, d);
    }
  }
  return largest;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

std::vector<cv::Size> parse_sizes(const std::string& text) {
  std::vector<cv::Size> sizes;
  size_t from = 0;
  while (from < text.size()) {
    size_t to = text.find(',', from);
    if (to == std::string::npos) to = text.size();
    int w = 0, h = 0;
    if (std::sscanf(text.substr(from, to - from).c_str(), "%dx%d", &w, &h) == 2)
      sizes.emplace_back(w, h);
    from = to + 1;
  }
  return sizes;
}

struct RawOptions {
  std::string path, format = "i420", warp = "plane";
  int width = 0, height = 0, threads = 1;
};

// benchmark-speed's warpAffine row: 0.5 degrees about the centre, zoom
// 1.05, a shift of (3.2, -1.7) pixels; halved in the chroma planes.
cv::Matx23d fixed_correction(cv::Size size, bool chroma) {
  cv::Mat m = cv::getRotationMatrix2D(
      cv::Point2f((size.width - 1) / 2.0f, (size.height - 1) / 2.0f), 0.5, 1.05);
  m.at<double>(0, 2) += chroma ? 1.6 : 3.2;
  m.at<double>(1, 2) += chroma ? -0.85 : -1.7;
  return cv::Matx23d(m);
}

// The planes of one frame of the raw file, as views into `frame`.
std::vector<cv::Mat> planes_of(std::vector<uchar>& frame, const RawOptions& o) {
  const int w = o.width, h = o.height;
  if (o.format == "rgb") return {cv::Mat(h, w, CV_8UC3, frame.data())};
  uchar* y = frame.data();
  uchar* u = y + w * h;
  uchar* v = u + (w / 2) * (h / 2);
  return {cv::Mat(h, w, CV_8UC1, y), cv::Mat(h / 2, w / 2, CV_8UC1, u),
          cv::Mat(h / 2, w / 2, CV_8UC1, v)};
}

int run_raw(const RawOptions& o) {
  cv::setNumThreads(o.threads);
  const size_t frame_bytes = o.format == "rgb"
                                 ? size_t(o.width) * o.height * 3
                                 : size_t(o.width) * o.height +
                                       2 * size_t(o.width / 2) * (o.height / 2);
  std::vector<uchar> in(frame_bytes), out(frame_bytes);
  std::vector<cv::Mat> src = planes_of(in, o), dst = planes_of(out, o);
  std::vector<cv::Matx23d> maps;
  for (size_t p = 0; p < src.size(); ++p)
    maps.push_back(fixed_correction(src[p].size(), p > 0));
  std::ifstream file(o.path, std::ios::binary);
  if (!file) {
    std::fprintf(stderr, "cannot read %s\n", o.path.c_str());
    return 1;
  }
  while (file.read(reinterpret_cast<char*>(in.data()), frame_bytes))
    for (size_t p = 0; p < src.size(); ++p) {
      if (o.warp == "opencv")
        warp_affine(src[p], dst[p], maps[p]);
      else
        warp_plane(src[p], dst[p], maps[p], BorderMode::kReplicate, cv::Scalar());
    }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string sizes = "640x360,1280x720,1920x1080";
  int frames = 60, rounds = 5;
  RawOptions raw;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string option = argv[i], value = argv[i + 1];
    if (option == "--sizes") sizes = value;
    else if (option == "--frames") frames = std::atoi(value.c_str());
    else if (option == "--rounds") rounds = std::atoi(value.c_str());
    else if (option == "--raw") raw.path = value;
    else if (option == "--format") raw.format = value;
    else if (option == "--width") raw.width = std::atoi(value.c_str());
    else if (option == "--height") raw.height = std::atoi(value.c_str());
    else if (option == "--warp") raw.warp = value;
    else if (option == "--threads") raw.threads = std::atoi(value.c_str());
    else {
      std::fprintf(stderr,
                   "usage: %s [--sizes WxH,...] [--frames N] [--rounds N]\n"
                   "       %s --raw FILE --format i420|rgb --width W --height H "
                   "--warp plane|opencv [--threads N]\n",
                   argv[0], argv[0]);
      return 2;
    }
  }
  if (!raw.path.empty()) return run_raw(raw);
  const int cores = cv::getNumberOfCPUs();
  std::printf("fast warp interior: %s; OpenCV threads for the multi-threaded row: %d\n\n",
              fast_warp_vectorized() ? "AVX2" : "scalar", cores);
  std::printf("| size | row | ms/frame (Y+U+V) | warpAffine 1 thread / row | max diff |\n");
  std::printf("|---|---|---|---|---|\n");
  for (const cv::Size size : parse_sizes(sizes)) {
    const Frame src = make_frame(size);
    Frame dst = blank_like(src);
    std::vector<Row> rows = {
        {"warpAffine, 1 thread", 1, warp_affine, {}},
        {"warpAffine, " + std::to_string(cores) + " threads", cores, warp_affine, {}},
        {"fast_warp", 1,
         [](const cv::Mat& s, cv::Mat& d, const cv::Matx23d& m) {
           fast_warp(s, d, m, true, 0);
         }, {}},
        {"fast_warp, " + std::to_string(cores) + " threads", cores,
         [](const cv::Mat& s, cv::Mat& d, const cv::Matx23d& m) {
           fast_warp_parallel(s, d, m, true, 0);
         }, {}},
        {"fast_warp, scalar interior", 1,
         [](const cv::Mat& s, cv::Mat& d, const cv::Matx23d& m) {
           fast_warp(s, d, m, true, 0, false);
         }, {}},
        {"warp_plane (the element's)", 1,
         [](const cv::Mat& s, cv::Mat& d, const cv::Matx23d& m) {
           warp_plane(s, d, m, BorderMode::kReplicate, cv::Scalar());
         }, {}},
    };
    for (Row& row : rows) time_row(row, src, dst, std::min(frames, 5));  // warm up
    for (int r = 0; r < rounds; ++r)
      for (Row& row : rows) row.rounds.push_back(time_row(row, src, dst, frames));
    cv::setNumThreads(1);
    const double reference = median(rows[0].rounds);
    for (Row& row : rows) {
      const double ms = median(row.rounds);
      std::printf("| %dx%d | %s | %.2f | %.2f | %.0f |\n", size.width, size.height,
                  row.name.c_str(), ms, reference / ms,
                  largest_difference(row, src, std::min(frames, 10)));
    }
  }
  return 0;
}
