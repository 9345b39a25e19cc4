#include "evp/slam/module/initializer.h"

#include "evp/slam/match/init_matcher.h"

namespace evp::slam {

std::optional<InitialTwoView> Initializer::Add(const Frame& frame) {
  const int n = frame.features->size();
  if (!reference_) {
    if (n < options_.min_keypoints) {
      last_failure_ = "too few keypoints for a reference frame";
      return std::nullopt;
    }
    reference_ = frame;
    prev_matched_.clear();
    for (const auto& kp : frame.features->keypoints()) prev_matched_.push_back(kp.pt);
    attempts_ = 0;
    last_failure_ = "new reference frame";
    return std::nullopt;
  }
  if (n < options_.min_keypoints) {
    last_failure_ = "too few keypoints";
    reference_.reset();
    return std::nullopt;
  }
  std::vector<int> matches12;
  const int num = MatchForInitialization(matcher_, reference_->features->view(),
                                         frame.features->view(), &prev_matched_, &matches12);
  if (num < options_.min_matches || ++attempts_ > options_.max_reference_age_frames) {
    last_failure_ = num < options_.min_matches ? "too few matches to the reference frame"
                                               : "reference frame too old";
    reference_.reset();
    return Add(frame);  // becomes the new reference
  }
  std::vector<Eigen::Vector2d> px1, px2;
  std::vector<double> sigma;
  std::vector<std::pair<int, int>> pairs;
  const auto& scales = reference_->features->scales();
  for (int i = 0; i < static_cast<int>(matches12.size()); ++i) {
    if (matches12[i] < 0) continue;
    const auto& k1 = reference_->features->keypoint(i);
    const auto& k2 = frame.features->keypoint(matches12[i]);
    px1.emplace_back(k1.pt.x, k1.pt.y);
    px2.emplace_back(k2.pt.x, k2.pt.y);
    sigma.push_back(scales.scale[k1.octave]);
    pairs.emplace_back(i, matches12[i]);
  }
  TwoViewFailure failure = TwoViewFailure::kNone;
  const auto rec = ReconstructTwoView(options_.two_view, frame.features->intrinsics(), px1, px2,
                                      sigma, options_.seed, &failure);
  if (!rec) {
    last_failure_ = "two-view reconstruction failed";
    return std::nullopt;
  }
  InitialTwoView out;
  out.reference = *reference_;
  out.cam2_from_cam1 = rec->cam2_from_cam1;
  for (std::size_t m = 0; m < pairs.size(); ++m) {
    if (!rec->triangulated[m]) continue;
    out.matches.push_back({pairs[m].first, pairs[m].second, rec->points_in_cam1[m]});
  }
  reference_.reset();
  return out;
}

}  // namespace evp::slam
