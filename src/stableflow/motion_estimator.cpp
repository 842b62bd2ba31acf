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
// A cell whose best corner is under this share of the frame's best is
// taken for flat and gets none.
constexpr double kCellFloor = 0.002;
// Spread the corners: a minimum distance relative to the image keeps them
// from clustering on one textured thing.
double min_corner_distance(const cv::Size& size) {
  return std::max(4.0, std::min(size.width, size.height) / 40.0);
}

cv::Point2f frame_centre(const cv::Size& size) {
  return {(size.width - 1) * 0.5f, (size.height - 1) * 0.5f};
}

// The mask that keeps new corners away from the ones still tracked.
void mask_around(const std::vector<cv::Point2f>& corners, const cv::Size& size,
                 cv::Mat& mask) {
  const int radius = static_cast<int>(min_corner_distance(size));
  mask.create(size, CV_8U);
  mask.setTo(255);
  for (const cv::Point2f& p : corners)
    cv::circle(mask, p, radius, cv::Scalar(0), -1);
}

}  // namespace

CornerGrid::CornerGrid(const cv::Size& size, int columns, int rows)
    : size_(size),
      columns_(std::max(1, std::min(columns, size.width))),
      rows_(std::max(1, std::min(rows, size.height))) {}

// The cell whose rect() holds the pixel p is in: the largest column c with
// floor(c * width / columns) <= x, and the same for the row.
int CornerGrid::cell_of(const cv::Point2f& p) const {
  const int x = std::clamp(static_cast<int>(std::floor(p.x)), 0, size_.width - 1);
  const int y = std::clamp(static_cast<int>(std::floor(p.y)), 0, size_.height - 1);
  const int col = ((x + 1) * columns_ - 1) / size_.width;
  const int row = ((y + 1) * rows_ - 1) / size_.height;
  return row * columns_ + col;
}

cv::Rect CornerGrid::rect(int cell) const {
  const int col = cell % columns_, row = cell / columns_;
  const int x0 = col * size_.width / columns_;
  const int x1 = (col + 1) * size_.width / columns_;
  const int y0 = row * size_.height / rows_;
  const int y1 = (row + 1) * size_.height / rows_;
  return {x0, y0, x1 - x0, y1 - y0};
}

LkMotionEstimator::LkMotionEstimator(const LkEstimatorSettings& settings)
    : settings_(settings) {}

void LkMotionEstimator::reset() {
  previous_size_ = cv::Size();
  previous_pyramid_.clear();
  previous_corners_.clear();
}

// The strongest corners of the frame, topped up when fewer than 60% of
// max_features remain.
void LkMotionEstimator::replenish_corners(const cv::Mat& gray) {
  if (gray.cols < 8 || gray.rows < 8) return;
  const int wanted = settings_.max_features;
  if (previous_corners_.size() >= kReplenishShare * wanted) return;
  mask_around(previous_corners_, gray.size(), mask_);
  const int missing = wanted - static_cast<int>(previous_corners_.size());
  search_.find(search_.measure(gray), mask_, missing, settings_.quality,
               min_corner_distance(gray.size()), fresh_);
  previous_corners_.insert(previous_corners_.end(), fresh_.begin(),
                           fresh_.end());
}

// The corners are sought cell by cell, each cell with its share of
// max_features and a quality relative to its own best corner: a global
// search takes the strongest corners, which cluster on the most textured
// thing in view, and where that is a moving object (a hand turning a dark,
// glossy cup before a plain wall) every track then follows it and the
// camera seems to move with it.  A floor relative to the frame's best keeps
// flat cells (a white wall's noise) empty.
void seek_corners_by_cell(const cv::Mat& gray, int max_features,
                          double quality, CornerSearch& search,
                          std::vector<cv::Point2f>& corners, cv::Mat& mask,
                          std::vector<cv::Point2f>& fresh) {
  if (gray.cols < 8 || gray.rows < 8) return;
  const CornerGrid grid(gray.size());
  const int per_cell = std::max(1, max_features / grid.cells());
  std::vector<int> counts(grid.cells(), 0);
  for (const cv::Point2f& p : corners) ++counts[grid.cell_of(p)];
  // A short cell is searched every frame, even one that stayed short (a
  // plain wall's few marks): waiting 3 frames between searches there let
  // the cup clip's camera path wander 29 px RMS instead of 23.
  std::vector<unsigned char> short_cell(grid.cells(), 0);
  bool any = false;
  for (int c = 0; c < grid.cells(); ++c) {
    short_cell[c] = counts[c] < kReplenishShare * per_cell;
    any |= short_cell[c] != 0;
  }
  if (!any) return;

  const double min_distance = min_corner_distance(gray.size());
  mask_around(corners, gray.size(), mask);
  // One measure for the frame, each cell's corners picked from its part.
  const cv::Mat& measure = search.measure(gray);
  double frame_best = 0;
  cv::minMaxLoc(measure, nullptr, &frame_best);
  if (frame_best <= 0) return;
  for (int c = 0; c < grid.cells(); ++c) {
    if (!short_cell[c]) continue;
    const int missing = per_cell - counts[c];
    const cv::Rect cell = grid.rect(c);
    double cell_best = 0;
    cv::minMaxLoc(measure(cell), nullptr, &cell_best);
    const double floor = kCellFloor * frame_best;
    fresh.clear();
    if (cell_best >= floor) {
      const double relative =
          std::max(quality * cell_best, floor) / cell_best;
      search.find(measure(cell), mask(cell), missing, relative, min_distance,
                  fresh);
    }
    for (cv::Point2f p : fresh) corners.push_back(p + cv::Point2f(cell.x, cell.y));
  }
}

void build_pyramid(const cv::Mat& gray, std::vector<cv::Mat>& pyramid) {
  // tryReuseInputImage = false: the pyramid must own its pixels, since the
  // caller's image (a frame buffer, a scratch resize) changes after return.
  cv::buildOpticalFlowPyramid(gray, pyramid, kLkWindow, kPyramidLevels, true,
                              cv::BORDER_REFLECT_101, cv::BORDER_CONSTANT,
                              false);
}

void track_points(const std::vector<cv::Mat>& from_pyramid,
                  const std::vector<cv::Mat>& to_pyramid,
                  const std::vector<cv::Point2f>& points, double fb_max_error,
                  TrackScratch& scratch, std::vector<cv::Point2f>& landed,
                  std::vector<unsigned char>& kept) {
  kept.assign(points.size(), 0);
  landed.clear();
  if (points.empty()) return;
  const cv::TermCriteria criteria(
      cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 20, 0.03);
  cv::calcOpticalFlowPyrLK(from_pyramid, to_pyramid, points, landed,
                           scratch.status, scratch.errors, kLkWindow,
                           kPyramidLevels, criteria);
  cv::calcOpticalFlowPyrLK(to_pyramid, from_pyramid, landed, scratch.back,
                           scratch.back_status, scratch.errors, kLkWindow,
                           kPyramidLevels, criteria);
  const double max_fb2 = fb_max_error * fb_max_error;
  for (size_t i = 0; i < points.size(); ++i) {
    if (!scratch.status[i] || !scratch.back_status[i]) continue;
    const cv::Point2f d = scratch.back[i] - points[i];
    kept[i] = d.dot(d) <= max_fb2;
  }
}

MotionEstimate LkMotionEstimator::estimate(const cv::Mat& gray) {
  MotionEstimate result;
  if (gray.cols < 8 || gray.rows < 8) {
    reset();
    return result;
  }
  build_pyramid(gray, current_pyramid_);
  std::vector<cv::Point2f> inliers_here;
  if (previous_size_ == gray.size() && previous_corners_.size() >= 3) {
    track_points(previous_pyramid_, current_pyramid_, previous_corners_,
                 settings_.fb_max_error, track_scratch_, tracked_, status_);
    from_.clear();
    to_.clear();
    for (size_t i = 0; i < previous_corners_.size(); ++i) {
      if (!status_[i]) continue;
      from_.push_back(previous_corners_[i]);
      to_.push_back(tracked_[i]);
    }
    std::vector<unsigned char> mask;
    result = fit_motion(from_, to_, gray.size(), settings_, &mask);
    result.tracked = result.valid;
    count_still_tracks(from_, to_, nullptr, gray.size(), result);
    // The inliers, where they landed, are the next frame's corners: they
    // follow the background, and tracking them saves a corner search.  The
    // cells an object outvoted the background in are short of corners then,
    // and get new ones (replenish_corners).  Keeping every track instead
    // was measured worse: tracks at an object's edges slide with it and
    // crowd the background out (a square crossing a fixed camera: 0.3 px
    // of jitter added instead of 0.01).
    const cv::Rect inside(0, 0, gray.cols, gray.rows);
    for (size_t i = 0; i < mask.size(); ++i)
      if (mask[i] && inside.contains(cv::Point(to_[i])))
        inliers_here.push_back(to_[i]);
  }
  previous_corners_.swap(inliers_here);
  std::swap(previous_pyramid_, current_pyramid_);
  previous_size_ = gray.size();
  replenish_corners(gray);
  return result;
}

void count_still_tracks(const std::vector<cv::Point2f>& from,
                        const std::vector<cv::Point2f>& to,
                        const std::vector<unsigned char>* kept,
                        const cv::Size& size, MotionEstimate& estimate) {
  const CornerGrid grid(size);
  unsigned cells = 0;  // a bit a cell: the grid has 12
  estimate.still = 0;
  for (size_t i = 0; i < from.size(); ++i) {
    if ((kept && !(*kept)[i]) || !is_still_track(from[i], to[i])) continue;
    ++estimate.still;
    cells |= 1u << grid.cell_of(from[i]);
  }
  estimate.still_cells = 0;
  for (; cells; cells &= cells - 1) ++estimate.still_cells;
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
// under twice `width`, with no halving, takes area averaging (AreaShrinker
// on one channel; make_analysis_image makes packed colour gray first there):
// bilinear straight from the frame lost most of the corners of hard-edged
// scenes (a pinwheel at 640x360 kept 25-40 of over 100).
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
  const cv::Size size(width, height);
  if (source == &plane && AreaShrinker::handles(plane, size)) {
    scratch.area.shrink(plane, scratch.resized, size);
    return scratch.resized;
  }
  const int interpolation = source == &plane ? cv::INTER_AREA : cv::INTER_LINEAR;
  cv::resize(*source, scratch.resized, size, 0, 0, interpolation);
  return scratch.resized;
}

void to_gray(const cv::Mat& source, PixelOrder order, cv::Mat& gray) {
  switch (order) {
    case PixelOrder::kGray:
      gray = source;  // a header only: the estimator copies what it keeps
      break;
    case PixelOrder::kRGB: cv::cvtColor(source, gray, cv::COLOR_RGB2GRAY); break;
    case PixelOrder::kBGR: cv::cvtColor(source, gray, cv::COLOR_BGR2GRAY); break;
    case PixelOrder::kRGBA: cv::cvtColor(source, gray, cv::COLOR_RGBA2GRAY); break;
    case PixelOrder::kBGRA: cv::cvtColor(source, gray, cv::COLOR_BGRA2GRAY); break;
  }
}

}  // namespace

double make_analysis_image(const cv::Mat& plane, PixelOrder order,
                           int analysis_width, AnalysisScratch& scratch,
                           cv::Mat& gray) {
  double factor = 1.0;
  const cv::Mat* source = &plane;
  const bool shrinks = analysis_width > 0 && plane.cols > analysis_width;
  // Gray after the downscale, so that the conversion touches few pixels;
  // but packed colour with no halving to come goes gray first, so that its
  // one area step runs on one channel (AreaShrinker) instead of OpenCV's
  // general kernel on three or four (1.2-2 ms a frame more at 640x360).
  const bool gray_first =
      shrinks && order != PixelOrder::kGray && plane.cols < 2 * analysis_width;
  if (gray_first) {
    to_gray(plane, order, scratch.gray);
    source = &scratch.gray;
  }
  if (shrinks) {
    // The horizontal factor stands for both: rounding the height (and any
    // odd column or row dropped) moves a point by under one analysis pixel
    // across the whole frame.
    factor = static_cast<double>(plane.cols) / analysis_width;
    source = &shrink_to_width(*source, analysis_width, scratch);
  }
  to_gray(*source, gray_first ? PixelOrder::kGray : order, gray);
  return factor;
}

}  // namespace stableflow
