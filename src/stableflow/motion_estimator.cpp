#include "motion_estimator.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>
#include <algorithm>
#include <cmath>

namespace stableflow {

namespace {

constexpr int kPyramidLevels = 3;
// 11x11 at 3 levels follows up to about 40 analysis pixels a frame (a tenth
// of the frame's width) and costs 40% less than 15x15, with the same
// residual jitter on the synthetic clips (docs/benchmarks.md).
const cv::Size kLkWindow(11, 11);
// Corners are topped up when fewer than this share of max_features remain.
constexpr double kReplenishShare = 0.6;

cv::Point2f frame_centre(const cv::Size& size) {
  return {(size.width - 1) * 0.5f, (size.height - 1) * 0.5f};
}

}  // namespace

LkMotionEstimator::LkMotionEstimator(const LkEstimatorSettings& settings)
    : settings_(settings) {}

void LkMotionEstimator::reset() {
  previous_size_ = cv::Size();
  previous_pyramid_.clear();
  previous_corners_.clear();
}

void LkMotionEstimator::replenish_corners(const cv::Mat& gray) {
  const int wanted = settings_.max_features;
  if (previous_corners_.size() >= kReplenishShare * wanted) return;
  if (gray.cols < 8 || gray.rows < 8) return;
  // Spread the corners: a minimum distance relative to the image keeps them
  // from clustering on one textured object, which RANSAC would then follow;
  // the mask keeps new corners away from the ones still tracked.
  const double min_distance =
      std::max(4.0, std::min(gray.cols, gray.rows) / 40.0);
  mask_.create(gray.size(), CV_8U);
  mask_.setTo(255);
  for (const cv::Point2f& p : previous_corners_)
    cv::circle(mask_, p, static_cast<int>(min_distance), cv::Scalar(0), -1);
  const int missing = wanted - static_cast<int>(previous_corners_.size());
  cv::goodFeaturesToTrack(gray, fresh_, missing, settings_.quality,
                          min_distance, mask_);
  previous_corners_.insert(previous_corners_.end(), fresh_.begin(),
                           fresh_.end());
}

MotionEstimate LkMotionEstimator::estimate(const cv::Mat& gray) {
  MotionEstimate result;
  if (gray.cols < 8 || gray.rows < 8) {
    reset();
    return result;
  }
  // tryReuseInputImage = false: the pyramid must own its pixels, since the
  // caller's image (a frame buffer, a scratch resize) changes after return.
  cv::buildOpticalFlowPyramid(gray, current_pyramid_, kLkWindow,
                              kPyramidLevels, true, cv::BORDER_REFLECT_101,
                              cv::BORDER_CONSTANT, false);
  std::vector<cv::Point2f> inliers_here;
  if (previous_size_ == gray.size() && previous_corners_.size() >= 3) {
    const cv::TermCriteria criteria(
        cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.03);
    cv::calcOpticalFlowPyrLK(previous_pyramid_, current_pyramid_,
                             previous_corners_, tracked_, status_, errors_,
                             kLkWindow, kPyramidLevels, criteria);
    cv::calcOpticalFlowPyrLK(current_pyramid_, previous_pyramid_, tracked_,
                             back_tracked_, back_status_, errors_, kLkWindow,
                             kPyramidLevels, criteria);
    from_.clear();
    to_.clear();
    const double max_fb2 = settings_.fb_max_error * settings_.fb_max_error;
    for (size_t i = 0; i < previous_corners_.size(); ++i) {
      if (!status_[i] || !back_status_[i]) continue;
      const cv::Point2f d = back_tracked_[i] - previous_corners_[i];
      if (d.dot(d) > max_fb2) continue;
      from_.push_back(previous_corners_[i]);
      to_.push_back(tracked_[i]);
    }
    std::vector<unsigned char> mask;
    result = fit_motion(from_, to_, gray.size(), settings_, &mask);
    // The inliers, where they landed, are the next frame's corners: they
    // follow the background, and tracking them saves a corner search.
    const cv::Rect inside(0, 0, gray.cols, gray.rows);
    for (size_t i = 0; i < mask.size(); ++i)
      if (mask[i] && inside.contains(cv::Point(to_[i]))) inliers_here.push_back(to_[i]);
  }
  previous_corners_.swap(inliers_here);
  std::swap(previous_pyramid_, current_pyramid_);
  previous_size_ = gray.size();
  replenish_corners(gray);
  return result;
}

MotionEstimate fit_similarity(const std::vector<cv::Point2f>& from,
                              const std::vector<cv::Point2f>& to,
                              const cv::Size& size, MotionModel model,
                              double ransac_threshold, int min_inliers,
                              std::vector<unsigned char>* inliers_out) {
  MotionEstimate result;
  result.features = static_cast<int>(from.size());
  // No mask left from an earlier fit (fit_motion's tight one) if this fails.
  if (inliers_out) inliers_out->assign(from.size(), 0);
  if (from.size() < 3 || from.size() != to.size()) return result;

  // Centre the coordinates so that the fitted translation is the motion of
  // the frame centre and the rotation is about it, as the warp applies it.
  const cv::Point2f c = frame_centre(size);
  std::vector<cv::Point2f> a(from.size()), b(to.size());
  for (size_t i = 0; i < from.size(); ++i) {
    a[i] = from[i] - c;
    b[i] = to[i] - c;
  }
  std::vector<unsigned char> inlier_mask;
  const cv::Mat m = cv::estimateAffinePartial2D(
      a, b, inlier_mask, cv::RANSAC, ransac_threshold, 2000, 0.995, 10);
  if (m.empty()) return result;
  if (inliers_out) *inliers_out = inlier_mask;
  result.inliers = cv::countNonZero(inlier_mask);
  if (result.inliers < min_inliers) return result;

  const double ca = m.at<double>(0, 0), sa = m.at<double>(1, 0);
  if (!std::isfinite(ca) || !std::isfinite(sa)) return result;
  Similarity& motion = result.motion;
  if (model == MotionModel::kTranslation) {
    // Translation alone: the mean displacement of the RANSAC inliers.
    double sx = 0, sy = 0;
    for (size_t i = 0; i < a.size(); ++i) {
      if (!inlier_mask[i]) continue;
      sx += b[i].x - a[i].x;
      sy += b[i].y - a[i].y;
    }
    motion.dx = sx / result.inliers;
    motion.dy = sy / result.inliers;
  } else {
    motion.dx = m.at<double>(0, 2);
    motion.dy = m.at<double>(1, 2);
    motion.angle = std::atan2(sa, ca);
    if (model == MotionModel::kSimilarity)
      motion.log_scale = std::log(std::hypot(ca, sa));
  }
  result.valid = true;
  return result;
}

MotionEstimate fit_motion(const std::vector<cv::Point2f>& from,
                          const std::vector<cv::Point2f>& to,
                          const cv::Size& size,
                          const LkEstimatorSettings& settings,
                          std::vector<unsigned char>* inliers_out) {
  const MotionEstimate tight =
      fit_similarity(from, to, size, settings.model, settings.ransac_threshold,
                     settings.min_inliers, inliers_out);
  // A tight fit that keeps a small share of the tracks may have found a
  // crisp object in front of a background whose tracks are noisy (blur,
  // noise): the loose fit then finds the background's larger group.
  const bool enough = tight.valid && tight.inliers * 3 >= tight.features;
  if (enough || tight.features < settings.min_inliers) return tight;
  std::vector<unsigned char> loose_mask;
  const MotionEstimate loose = fit_similarity(
      from, to, size, settings.model, settings.loose_ransac_threshold,
      settings.min_inliers, &loose_mask);
  if (tight.valid && loose.inliers <= tight.inliers) return tight;
  if (inliers_out) inliers_out->swap(loose_mask);
  return loose;
}

namespace {

// OpenCV's INTER_AREA has a fast path only for an exact halving: at any other
// ratio it runs a general kernel about ten times slower (1280 to 480 pixels
// wide cost more than the whole motion estimate). So halve with INTER_AREA,
// which averages (anti-aliasing and lowering noise), while the result stays
// at least `width` wide, and cover the last factor, under 2, bilinearly,
// which aliases fine detail a little: measured, the same jitter on the
// generated and real clips, at a tenth of INTER_AREA's cost there. A frame
// under twice `width`, with no halving, takes INTER_AREA (under 1 ms at
// 640 wide): bilinear straight from the frame lost most of the corners of
// hard-edged scenes (a pinwheel at 640x360 kept 25-40 of over 100).
const cv::Mat& shrink_to_width(const cv::Mat& plane, int width,
                               AnalysisScratch& scratch) {
  const cv::Mat* source = &plane;
  constexpr int kMaxHalvings = sizeof(scratch.halves) / sizeof(scratch.halves[0]);
  for (int i = 0; i < kMaxHalvings && source->cols >= 2 * width && source->rows >= 2;
       ++i) {
    // An odd last column or row is dropped, so that pixel j of the half
    // covers pixels 2j and 2j+1 exactly and the factor stays exactly 2.
    const cv::Mat even =
        (*source)(cv::Rect(0, 0, source->cols & ~1, source->rows & ~1));
    cv::Mat& half = scratch.halves[i];
    cv::resize(even, half, cv::Size(even.cols / 2, even.rows / 2), 0, 0,
               cv::INTER_AREA);
    source = &half;
  }
  if (source->cols == width) return *source;
  const double rest = static_cast<double>(source->cols) / width;
  const int height =
      std::max(1, static_cast<int>(std::lround(source->rows / rest)));
  const int interpolation = source == &plane ? cv::INTER_AREA : cv::INTER_LINEAR;
  cv::resize(*source, scratch.resized, cv::Size(width, height), 0, 0,
             interpolation);
  return scratch.resized;
}

}  // namespace

double make_analysis_image(const cv::Mat& plane, PixelOrder order,
                           int analysis_width, AnalysisScratch& scratch,
                           cv::Mat& gray) {
  double factor = 1.0;
  const cv::Mat* source = &plane;
  if (analysis_width > 0 && plane.cols > analysis_width) {
    // The horizontal factor stands for both: rounding the height (and any
    // odd column or row dropped) moves a point by under one analysis pixel
    // across the whole frame.
    factor = static_cast<double>(plane.cols) / analysis_width;
    source = &shrink_to_width(plane, analysis_width, scratch);
  }
  switch (order) {
    case PixelOrder::kGray:
      gray = *source;  // a header only: the estimator copies what it keeps
      break;
    case PixelOrder::kRGB: cv::cvtColor(*source, gray, cv::COLOR_RGB2GRAY); break;
    case PixelOrder::kBGR: cv::cvtColor(*source, gray, cv::COLOR_BGR2GRAY); break;
    case PixelOrder::kRGBA: cv::cvtColor(*source, gray, cv::COLOR_RGBA2GRAY); break;
    case PixelOrder::kBGRA: cv::cvtColor(*source, gray, cv::COLOR_BGRA2GRAY); break;
  }
  return factor;
}

}  // namespace stableflow
