// A fixed camera's motion (a tripod, a mast, a wall mount): where the camera
// is now against the background it has shown, rather than frame to frame.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "corner_search.h"
#include "motion_estimator.h"
#include "types.h"

namespace stableflow {

// Each corner is tracked frame to frame, but what it tells is where it is
// against its home: where it would be had the camera never moved (its first
// position, taken back through the camera's pose of that frame).  The pose
// (reference to current frame) is fitted to the homes, so errors do not add
// up, and the camera is told from a moving object by these cues:
//  - still first: a camera that has been moving slowly is looked for where
//    it was, and settled onto the densest group of tracks near there (a
//    Gaussian-weighted fit, so a cup moving 0.3 px a frame beside the wall
//    does not drag the wall's pose); enough tracks there and that is the
//    camera, however many others move;
//  - the background stays: a corner that strays from the pose is dropped,
//    so an object's corners come and go while the background's grow old;
//    a new pose (a sway, a knock) is taken only from the old ones, and
//    before any is old, only within a step of the old pose;
//  - no change without cause: the settled pose replaces the held one only
//    where it fits the tracks clearly better (a test on the residuals
//    against their noise), so a still camera's pose does not move at all.
// estimate() returns the pose's change since the previous frame, so that
// the sum of the motions (the stabilizer's measured path) is the pose.
class FixedCameraEstimator final : public MotionEstimator {
 public:
  explicit FixedCameraEstimator(const LkEstimatorSettings& settings = {});
  void configure(const LkEstimatorSettings& settings) { settings_ = settings; }
  MotionEstimate estimate(const cv::Mat& gray) override;
  void reset() override;
  // The camera's pose against the background (analysis pixels about the
  // image centre): maps a home to where it is seen now.
  const Similarity& pose() const { return pose_; }

 private:
  struct Track {
    cv::Point2f at;    // where it is in the current image
    cv::Point2f home;  // where it would be with the pose at identity
    int age = 0;       // frames it has agreed with the pose
  };
  // A pose that may be the camera's, with the tracks that agree with it.
  struct Candidate {
    Similarity pose;
    std::vector<unsigned char> agree;
    int count = 0;    // tracks that agree
    int trusted = 0;  // of them, those old enough to be background
    bool valid = false;
  };

  void track(const cv::Size& size);
  Candidate score(const Similarity& pose, const cv::Size& size,
                  double band) const;
  Candidate settled(const Similarity& start, const cv::Size& size) const;
  Candidate ransac_candidate(const std::vector<unsigned char>& pick,
                             const cv::Size& size) const;
  Candidate choose(const cv::Size& size) const;
  double distance_from_pose(const Similarity& pose, const cv::Size& size) const;
  Similarity held_or_refitted(const Candidate& fit,
                              const cv::Size& size) const;
  void update_tracks(const Similarity& pose, const cv::Size& size);
  void seed_corners(const cv::Mat& gray);
  Similarity reduced(const Similarity& pose) const;

  LkEstimatorSettings settings_;
  Similarity pose_;
  Similarity velocity_;  // the pose's recent change a frame, smoothed
  std::vector<Track> tracks_;
  cv::Size previous_size_;
  std::vector<cv::Mat> previous_pyramid_, current_pyramid_;
  // Scratch kept between calls.
  std::vector<cv::Point2f> points_, landed_, fresh_;
  std::vector<unsigned char> kept_;
  // This frame's tracks as two lists (track() fills them), and the fits'
  // scratch: mutable, as the const fits reuse it instead of allocating.
  std::vector<cv::Point2f> homes_, ats_;
  mutable std::vector<cv::Point2f> picked_homes_, picked_ats_;
  mutable std::vector<double> weight_;
  mutable std::vector<unsigned char> near_;
  TrackScratch scratch_;
  cv::Mat mask_;
  CornerSearch search_;
  int frames_since_search_ = 0;
};

// The point a similarity about `centre` takes p to, and back.
cv::Point2f apply_pose(const Similarity& pose, const cv::Point2f& p,
                       const cv::Point2f& centre);
cv::Point2f unapply_pose(const Similarity& pose, const cv::Point2f& p,
                         const cv::Point2f& centre);

}  // namespace stableflow
