#include "fixed_camera_estimator.h"

#include <algorithm>
#include <cmath>

namespace stableflow {

namespace {

// Analysis px: a track within this of the pose agrees with it and grows
// older; one further than kStray is not background and is dropped.
constexpr double kAgree = 1.0;
constexpr double kStray = 2.0;
// Analysis px: the band a pose is settled in (settled()) and its width:
// each track within kSettleBand weighs as a Gaussian of its distance of
// this width, so the pose moves to the densest group near where it starts
// (the background, whose tracks agree with their pose to about 0.1 px
// measured against their homes), not to the mean of everything within
// reach (the background and a cup moving 0.3 px a frame beside it).
constexpr double kSettleBand = 0.5;
constexpr double kSettleWidth = 0.15;
constexpr int kSettleRounds = 8;
// Analysis px: RANSAC's inlier band, and the band a pose's group is
// counted in.  A pose halfway between two groups is within the band of
// both when they are less than twice it apart, so it is kept tight.
constexpr double kGroupBand = 0.3;
// Groups of tracks fitted, one after the other, in search of the camera's.
constexpr int kMaxGroups = 4;
// Frames a track has agreed with the pose before it counts as background
// (half a second at 30 fps: longer than an object passing keeps still).
constexpr int kTrustedAge = 15;
// Tracks within kGroupBand of the settled pose: so many mean the camera is
// there, however many others move.
constexpr int kMinStill = 6;
// Trusted tracks that must agree on a new pose for the camera to have
// moved there.
constexpr int kMinTrusted = 6;
// Analysis px a frame: a camera moving slower than this (its recent motion,
// smoothed) is looked for where it was first; a faster one among RANSAC's
// groups.  A shaken camera's motions cancel in the mean, and then the
// settling must find the whole background from a few tracks that stayed
// (near the centre of a turn): it grows onto it (test_synthetic's hand
// shake on a tripod).
constexpr double kStillSpeed = 0.3;
// Analysis px: the furthest a pose may move in a frame on tracks none of
// which is trusted yet.
constexpr double kUntrustedStep = 1.5;
// Share of each frame's motion the recent motion takes in: about a third of
// a second's memory at 30 fps.  At 0.3 the pose's own catching up after a
// hold (a step) shut the still test for a while: cup.mp4's correction
// changed by 0.226 px a frame against 0.167.
constexpr double kVelocityRate = 0.1;
// The refit replaces the held pose only where it fits the tracks this much
// better, as Fisher's F of the residuals (the improvement per parameter
// over the residual variance): under 0.1% of still frames pass by chance,
// and with 50 tracks a move of 0.8 of the residuals' spread passes.
constexpr double kSignificance = 10.0;

// Frames from one corner search to the next, while the tracks are at
// least kReplenishShare (motion_estimator.h) of max_features.
constexpr int kSearchEvery = 2;

cv::Point2f image_centre(const cv::Size& size) {
  return {(size.width - 1) * 0.5f, (size.height - 1) * 0.5f};
}

int parameters_of(MotionModel model) {
  switch (model) {
    case MotionModel::kTranslation: return 2;
    case MotionModel::kRigid: return 3;
    case MotionModel::kSimilarity: return 4;
  }
  return 3;
}

}  // namespace

cv::Point2f apply_pose(const Similarity& pose, const cv::Point2f& p,
                       const cv::Point2f& centre) {
  const double s = std::exp(pose.log_scale);
  const double c = s * std::cos(pose.angle), n = s * std::sin(pose.angle);
  const double x = p.x - centre.x, y = p.y - centre.y;
  return {static_cast<float>(centre.x + c * x - n * y + pose.dx),
          static_cast<float>(centre.y + n * x + c * y + pose.dy)};
}

cv::Point2f unapply_pose(const Similarity& pose, const cv::Point2f& p,
                         const cv::Point2f& centre) {
  const double s = std::exp(-pose.log_scale);
  const double c = s * std::cos(pose.angle), n = s * std::sin(pose.angle);
  const double x = p.x - centre.x - pose.dx, y = p.y - centre.y - pose.dy;
  return {static_cast<float>(centre.x + c * x + n * y),
          static_cast<float>(centre.y - n * x + c * y)};
}

FixedCameraEstimator::FixedCameraEstimator(const LkEstimatorSettings& settings)
    : settings_(settings) {}

void FixedCameraEstimator::reset() {
  pose_ = velocity_ = Similarity();
  tracks_.clear();
  frames_since_search_ = 0;
  previous_size_ = cv::Size();
  previous_pyramid_.clear();
}

Similarity FixedCameraEstimator::reduced(const Similarity& pose) const {
  Similarity p = pose;
  if (settings_.model != MotionModel::kSimilarity) p.log_scale = 0.0;
  if (settings_.model == MotionModel::kTranslation) p.angle = 0.0;
  return p;
}

MotionEstimate FixedCameraEstimator::estimate(const cv::Mat& gray) {
  MotionEstimate result;
  if (gray.cols < 8 || gray.rows < 8) {
    reset();
    return result;
  }
  if (previous_size_ != gray.size()) {
    // A new size: nothing seen before says where the background is.
    pose_ = velocity_ = Similarity();
    tracks_.clear();
  }
  build_pyramid(gray, current_pyramid_);
  if (previous_size_ == gray.size() && !tracks_.empty()) {
    track(gray.size());
    count_still_tracks(points_, landed_, &kept_, gray.size(), result);
    result.features = static_cast<int>(tracks_.size());
    // The pose may hold while an object hides the background: the picture
    // goes on as long as its tracks do.
    result.tracked = result.features >= settings_.min_inliers;
    const Candidate chosen = choose(gray.size());
    if (chosen.valid) {
      result.motion = chosen.pose - pose_;
      result.inliers = chosen.count;
      result.valid = true;
      pose_ = chosen.pose;
    }
    velocity_ = velocity_ + (result.motion - velocity_) * kVelocityRate;
    // Unknown, the pose holds: a fixed camera stays where it was.
    update_tracks(pose_, gray.size());
  }
  std::swap(previous_pyramid_, current_pyramid_);
  previous_size_ = gray.size();
  seed_corners(gray);
  return result;
}

// Each track into the new frame; those lost, or gone out of the image, end.
void FixedCameraEstimator::track(const cv::Size& size) {
  points_.clear();
  for (const Track& t : tracks_) points_.push_back(t.at);
  track_points(previous_pyramid_, current_pyramid_, points_,
               settings_.fb_max_error, scratch_, landed_, kept_);
  const cv::Rect2f inside(0, 0, size.width - 1, size.height - 1);
  size_t n = 0;
  for (size_t i = 0; i < tracks_.size(); ++i) {
    if (!kept_[i] || !inside.contains(landed_[i])) continue;
    tracks_[n] = tracks_[i];
    tracks_[n].at = landed_[i];
    ++n;
  }
  tracks_.resize(n);
  // The fits of this frame read the pairs as two lists.
  homes_.resize(n);
  ats_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    homes_[i] = tracks_[i].home;
    ats_[i] = tracks_[i].at;
  }
}

FixedCameraEstimator::Candidate FixedCameraEstimator::score(
    const Similarity& pose, const cv::Size& size, double band) const {
  Candidate c;
  c.pose = pose;
  c.agree.assign(tracks_.size(), 0);
  const cv::Point2f centre = image_centre(size);
  for (size_t i = 0; i < tracks_.size(); ++i) {
    const cv::Point2f d = apply_pose(pose, tracks_[i].home, centre) - tracks_[i].at;
    if (d.dot(d) > band * band) continue;
    c.agree[i] = 1;
    ++c.count;
    c.trusted += tracks_[i].age >= kTrustedAge;
  }
  return c;
}

namespace {

// Weighted least squares over the picked pairs, about the image centre:
// the similarity, or for a rigid model Procrustes' rotation (the
// similarity's angle) with the translation of the weighted means;
// translation alone: the mean displacement.
Similarity least_squares(const std::vector<cv::Point2f>& from,
                         const std::vector<cv::Point2f>& to,
                         const std::vector<double>& weight,
                         const std::vector<unsigned char>& pick,
                         const cv::Point2f& centre, MotionModel model) {
  double n = 0, fx = 0, fy = 0, tx = 0, ty = 0;
  for (size_t i = 0; i < from.size(); ++i) {
    if (!pick[i]) continue;
    const double w = weight[i];
    n += w;
    fx += w * (from[i].x - centre.x);
    fy += w * (from[i].y - centre.y);
    tx += w * (to[i].x - centre.x);
    ty += w * (to[i].y - centre.y);
  }
  Similarity s;
  if (n <= 0) return s;
  fx /= n, fy /= n, tx /= n, ty /= n;
  if (model == MotionModel::kTranslation) {
    s.dx = tx - fx;
    s.dy = ty - fy;
    return s;
  }
  double dot = 0, cross = 0, norm = 0;
  for (size_t i = 0; i < from.size(); ++i) {
    if (!pick[i]) continue;
    const double ax = from[i].x - centre.x - fx, ay = from[i].y - centre.y - fy;
    const double bx = to[i].x - centre.x - tx, by = to[i].y - centre.y - ty;
    const double w = weight[i];
    dot += w * (ax * bx + ay * by);
    cross += w * (ax * by - ay * bx);
    norm += w * (ax * ax + ay * ay);
  }
  s.angle = std::atan2(cross, dot);
  const double scale = model == MotionModel::kSimilarity && norm > 0
                           ? std::hypot(dot, cross) / norm
                           : 1.0;
  s.log_scale = std::log(scale);
  const double c = scale * std::cos(s.angle), k = scale * std::sin(s.angle);
  s.dx = tx - (c * fx - k * fy);
  s.dy = ty - (k * fx + c * fy);
  return s;
}

}  // namespace

// The pose moved from `start` to the densest group of tracks near it: a
// weighted least squares, repeated, each track within kSettleBand weighing
// as a Gaussian of its distance (kSettleWidth) times its age (old tracks up
// to kTrustedAge times a new one: a new corner on a moving object agrees
// with any pose it is born under, for a frame or two).  The group is the
// tracks within kGroupBand of where it ends.
FixedCameraEstimator::Candidate FixedCameraEstimator::settled(
    const Similarity& start, const cv::Size& size) const {
  const std::vector<cv::Point2f>& homes = homes_;
  const std::vector<cv::Point2f>& ats = ats_;
  const cv::Point2f centre = image_centre(size);
  std::vector<double>& weight = weight_;
  std::vector<unsigned char>& near = near_;
  weight.resize(tracks_.size());
  near.resize(tracks_.size());
  Similarity pose = start;
  for (int round = 0; round < kSettleRounds; ++round) {
    int n = 0;
    for (size_t i = 0; i < tracks_.size(); ++i) {
      const cv::Point2f d = apply_pose(pose, homes[i], centre) - ats[i];
      const double r2 = d.dot(d);
      near[i] = r2 <= kSettleBand * kSettleBand;
      n += near[i];
      weight[i] = std::min(tracks_[i].age + 1, kTrustedAge) *
                  std::exp(-0.5 * r2 / (kSettleWidth * kSettleWidth));
    }
    if (n <= parameters_of(settings_.model)) break;
    const Similarity next = reduced(
        least_squares(homes, ats, weight, near, centre, settings_.model));
    const bool converged = std::fabs(next.dx - pose.dx) < 1e-4 &&
                           std::fabs(next.dy - pose.dy) < 1e-4 &&
                           std::fabs(next.angle - pose.angle) < 1e-6;
    pose = next;
    if (converged) break;
  }
  Candidate c = score(pose, size, kGroupBand);
  c.valid = c.count > parameters_of(settings_.model);
  return c;
}

// RANSAC's best pose over the picked tracks (all where empty), scored.
FixedCameraEstimator::Candidate FixedCameraEstimator::ransac_candidate(
    const std::vector<unsigned char>& pick, const cv::Size& size) const {
  std::vector<cv::Point2f>& homes = picked_homes_;
  std::vector<cv::Point2f>& ats = picked_ats_;
  homes.clear();
  ats.clear();
  for (size_t i = 0; i < tracks_.size(); ++i) {
    if (!pick.empty() && !pick[i]) continue;
    homes.push_back(homes_[i]);
    ats.push_back(ats_[i]);
  }
  Candidate c;
  if (static_cast<int>(homes.size()) < kMinTrusted) return c;
  const MotionEstimate fit = fit_similarity(homes, ats, size, settings_.model,
                                            kGroupBand, kMinTrusted);
  if (!fit.valid) return c;
  c = score(fit.motion, size, kGroupBand);
  c.valid = true;
  return c;
}

// How far a pose is from another, in analysis px at the image's edge.
double FixedCameraEstimator::distance_from_pose(const Similarity& pose,
                                               const cv::Size& size) const {
  const double turn = (pose.angle - pose_.angle) * 0.5 * size.width;
  return std::sqrt((pose.dx - pose_.dx) * (pose.dx - pose_.dx) +
                   (pose.dy - pose_.dy) * (pose.dy - pose_.dy) + turn * turn);
}

// Where the camera was first (moved by its recent motion), if it has
// been moving slowly; else a new pose: of the groups RANSAC finds one
// after the other, the one most trusted tracks agree on, or where no track
// is trusted yet (the stream's start) the one nearer the previous pose (a
// fixed camera moves less than what moves before it).
FixedCameraEstimator::Candidate FixedCameraEstimator::choose(
    const cv::Size& size) const {
  if (std::hypot(velocity_.dx, velocity_.dy) < kStillSpeed) {
    Candidate still = settled(pose_ + velocity_, size);
    if (still.valid && still.count >= kMinStill) {
      still.pose = held_or_refitted(still, size);
      return still;
    }
  }
  bool any_trusted = false;
  for (const Track& t : tracks_) any_trusted |= t.age >= kTrustedAge;
  const auto enough = [&](const Candidate& c) {
    return c.valid && (any_trusted ? c.trusted >= kMinTrusted
                                   : c.count >= settings_.min_inliers);
  };
  // An object's tracks, born at different times, make groups of their own
  // (each agrees on where the object has gone since its birth): the
  // background may be the third or fourth group RANSAC finds.
  Candidate best;
  std::vector<unsigned char> rest(tracks_.size(), 1);
  for (int group = 0; group < kMaxGroups; ++group) {
    Candidate c = ransac_candidate(rest, size);
    if (!c.valid) break;
    for (size_t i = 0; i < tracks_.size(); ++i) rest[i] &= !c.agree[i];
    if (!enough(c)) continue;
    const bool better =
        !best.valid ||
        (any_trusted ? c.trusted > best.trusted
                     : distance_from_pose(c.pose, size) <
                           distance_from_pose(best.pose, size));
    if (better) best = std::move(c);
  }
  if (!enough(best)) return Candidate();
  // Untrusted, a group is taken only near where the camera was (a fixed
  // camera creeps, what jumps is in front of it) or if it holds most of
  // the tracks (a camera shaken from the start).
  if (!any_trusted && distance_from_pose(best.pose, size) > kUntrustedStep &&
      2 * best.count < static_cast<int>(tracks_.size()))
    return Candidate();
  const Candidate fit = settled(best.pose, size);
  return fit.valid ? fit : best;
}

// The previous pose, unless the fit of the tracks that agree with it is
// clearly better (kSignificance, on the same tracks).
Similarity FixedCameraEstimator::held_or_refitted(const Candidate& fit,
                                                  const cv::Size& size) const {
  const int p = parameters_of(settings_.model);
  if (fit.count <= p + 1) return pose_;
  const cv::Point2f centre = image_centre(size);
  double held = 0, fitted = 0;
  for (size_t i = 0; i < tracks_.size(); ++i) {
    if (!fit.agree[i]) continue;
    const cv::Point2f a = apply_pose(pose_, tracks_[i].home, centre) - tracks_[i].at;
    const cv::Point2f b = apply_pose(fit.pose, tracks_[i].home, centre) - tracks_[i].at;
    held += a.dot(a);
    fitted += b.dot(b);
  }
  const double variance = std::max(fitted / (fit.count - p), 1e-12);
  const double f = (held - fitted) / p / variance;
  return f > kSignificance ? fit.pose : pose_;
}

// Tracks that agree with the pose grow older; those that strayed far from
// it end (an object's); the doubtful keep their age (a pose a pixel off for
// a frame must not cost the background its trust).
void FixedCameraEstimator::update_tracks(const Similarity& pose,
                                         const cv::Size& size) {
  const cv::Point2f centre = image_centre(size);
  size_t n = 0;
  for (size_t i = 0; i < tracks_.size(); ++i) {
    Track t = tracks_[i];
    const cv::Point2f d = apply_pose(pose, t.home, centre) - t.at;
    const double r2 = d.dot(d);
    if (r2 > kStray * kStray) continue;
    if (r2 <= kAgree * kAgree) ++t.age;
    tracks_[n++] = t;
  }
  tracks_.resize(n);
}

// New corners where the cells are short of them, each at home where the
// current pose takes it back to.
void FixedCameraEstimator::seed_corners(const cv::Mat& gray) {
  // A still camera's cells keep their corners, and the search is a large
  // part of the estimate's cost: every other frame, unless the tracks thin
  // out (docs/benchmarks.md, "A still camera found without being told").
  if (++frames_since_search_ < kSearchEvery &&
      tracks_.size() >= kReplenishShare * settings_.max_features)
    return;
  frames_since_search_ = 0;
  points_.clear();
  for (const Track& t : tracks_) points_.push_back(t.at);
  const size_t old = points_.size();
  seek_corners_by_cell(gray, settings_.max_features, settings_.quality,
                       search_, points_, mask_, fresh_);
  const cv::Point2f centre = image_centre(gray.size());
  for (size_t i = old; i < points_.size(); ++i)
    tracks_.push_back({points_[i], unapply_pose(pose_, points_[i], centre), 0});
}

}  // namespace stableflow
