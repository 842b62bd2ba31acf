// Frame-to-frame motion estimation: corners, pyramidal Lucas-Kanade with a
// forward-backward check, and RANSAC fitting of a similarity transform.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "area_resize.h"
#include "corner_search.h"
#include "types.h"

namespace stableflow {

// A grid over an image: cells for spreading corners over the frame and for
// measuring how much of it a group of tracks covers.
class CornerGrid {
 public:
  CornerGrid(const cv::Size& size, int columns = 4, int rows = 3);
  int cells() const { return columns_ * rows_; }
  int cell_of(const cv::Point2f& p) const;  // clamped into the grid
  cv::Rect rect(int cell) const;

 private:
  cv::Size size_;
  int columns_, rows_;
};

// One job: given consecutive gray analysis images, say how the camera moved.
class MotionEstimator {
 public:
  virtual ~MotionEstimator() = default;
  // Motion from the previously given image to this one, in the pixels of
  // the images given.  The first image after reset() yields an invalid
  // estimate (there is nothing to compare it with).
  virtual MotionEstimate estimate(const cv::Mat& gray) = 0;
  virtual void reset() = 0;
};

struct LkEstimatorSettings {
  int max_features = 200;     // corners kept, at most
  double quality = 0.01;      // corner quality relative to the best corner
  int min_inliers = 10;       // fewer RANSAC inliers: motion unknown
  double fb_max_error = 1.0;  // forward-backward disagreement allowed, px
  // Reprojection error of an inlier, analysis px. Tight, because a model
  // halfway between the background and an object moving up to twice this
  // a frame is within it of both groups, and RANSAC, which counts inliers,
  // then prefers the average (1.5 let a slow object carry a fixed camera).
  double ransac_threshold = 0.6;
  // Tried when the tight fit finds too few inliers, or under a third of the
  // tracks (noise or blur spreading them): see fit_motion.
  double loose_ransac_threshold = 1.5;
  MotionModel model = MotionModel::kRigid;
  // The camera is fixed (tripod, mast): the stabilizer measures it with
  // FixedCameraEstimator (fixed_camera_estimator.h), against its
  // background.  This estimator takes the largest group of tracks for the
  // camera: measured better on handheld footage (docs/algorithm.md, 1).
  bool fixed_camera = false;
};

// Lucas-Kanade's buffers, kept between frames so that steady state
// allocates nothing.
struct TrackScratch {
  std::vector<cv::Point2f> back;
  std::vector<unsigned char> status, back_status;
  std::vector<float> errors;
};

// The image pyramid Lucas-Kanade tracks on (it owns its pixels).
void build_pyramid(const cv::Mat& gray, std::vector<cv::Mat>& pyramid);

// Tracks points from one pyramid into the other and back: `landed` holds
// where each point went, `kept` whether it was found both ways and came
// back to within fb_max_error px of where it started.
void track_points(const std::vector<cv::Mat>& from_pyramid,
                  const std::vector<cv::Mat>& to_pyramid,
                  const std::vector<cv::Point2f>& points, double fb_max_error,
                  TrackScratch& scratch, std::vector<cv::Point2f>& landed,
                  std::vector<unsigned char>& kept);

// Corners are topped up when fewer than this share of max_features (or of
// a cell's part of it) remain.
constexpr double kReplenishShare = 0.6;

// A track that moved less than this from one analysis image to the next
// (analysis px) is still: the tracking's own noise on a fixed camera is a
// few hundredths of a pixel, and a hand holds no camera that still for long.
constexpr double kStillTrackMotion = 0.25;
inline bool is_still_track(const cv::Point2f& from, const cv::Point2f& to) {
  const cv::Point2f d = to - from;
  return d.dot(d) < kStillTrackMotion * kStillTrackMotion;
}

// Counts the still tracks among from -> to pairs (those `kept`, if given)
// into estimate.still and the cells of CornerGrid's default grid they lie
// in into estimate.still_cells.
void count_still_tracks(const std::vector<cv::Point2f>& from,
                        const std::vector<cv::Point2f>& to,
                        const std::vector<unsigned char>* kept,
                        const cv::Size& size, MotionEstimate& estimate);

// Appends corners to `corners` cell by cell over a grid (CornerGrid's),
// in the cells that hold under 60% of their share of max_features, each
// cell's quality relative to its own best corner (see the source for why);
// new corners keep clear of the old.  `mask` and `fresh` are scratch.
void seek_corners_by_cell(const cv::Mat& gray, int max_features,
                          double quality, CornerSearch& search,
                          std::vector<cv::Point2f>& corners, cv::Mat& mask,
                          std::vector<cv::Point2f>& fresh);

class LkMotionEstimator final : public MotionEstimator {
 public:
  explicit LkMotionEstimator(const LkEstimatorSettings& settings = {});
  void configure(const LkEstimatorSettings& settings) { settings_ = settings; }
  MotionEstimate estimate(const cv::Mat& gray) override;
  void reset() override;

 private:
  void replenish_corners(const cv::Mat& gray);

  LkEstimatorSettings settings_;
  cv::Size previous_size_;
  // Image pyramids of the previous and the current frame: each is built
  // once and serves two trackings (forward from it, backward into it).
  std::vector<cv::Mat> previous_pyramid_, current_pyramid_;
  // Corners of the previous frame: the inliers tracked into it, topped up
  // by a corner search (goodFeaturesToTrack's) when they thin out.
  std::vector<cv::Point2f> previous_corners_;
  // Scratch kept between calls so that steady state allocates nothing.
  std::vector<cv::Point2f> tracked_;
  std::vector<unsigned char> status_;
  TrackScratch track_scratch_;
  std::vector<cv::Point2f> from_, to_, fresh_;
  cv::Mat mask_;
  CornerSearch search_;
};

// fit_similarity at the tight threshold, then at the loose one if the tight
// fit found too few inliers or kept under a third of the tracks (the loose
// fit's answer is taken if it keeps more).
MotionEstimate fit_motion(const std::vector<cv::Point2f>& from,
                          const std::vector<cv::Point2f>& to,
                          const cv::Size& size,
                          const LkEstimatorSettings& settings,
                          std::vector<unsigned char>* inliers_out);

// Fits a similarity between point sets (centred on the frame) with RANSAC
// and reduces it to the given motion model.  Exposed for tests and tools.
MotionEstimate fit_similarity(const std::vector<cv::Point2f>& from,
                              const std::vector<cv::Point2f>& to,
                              const cv::Size& size, MotionModel model,
                              double ransac_threshold, int min_inliers,
                              std::vector<unsigned char>* inliers = nullptr);

// Turns one plane of a frame into the gray analysis image: downscaled to at
// most analysis_width pixels wide (never upscaled), then converted to gray
// if it has colour (a colour frame under twice that width the other way
// round, so that its one area step runs on one channel).  Returns the
// factor from analysis pixels to frame pixels.
// The scratch images are kept by the caller so that no frame allocates.
enum class PixelOrder { kGray, kRGB, kBGR, kRGBA, kBGRA };
struct AnalysisScratch {
  // One image a halving: sharing two between levels would reallocate one
  // each frame once there are three levels (3840 wide and up).
  cv::Mat halves[8];
  cv::Mat resized;
  AreaShrinker area;  // a frame under twice the analysis width, one channel
  cv::Mat gray;       // such a frame in packed colour, made gray first
};
double make_analysis_image(const cv::Mat& plane, PixelOrder order,
                           int analysis_width, AnalysisScratch& scratch,
                           cv::Mat& gray);

}  // namespace stableflow
