#pragma once
/// Monocular map initialisation (ORB-SLAM's MonocularInitialization): keep a reference frame,
/// match each new frame to it, and reconstruct the two views when the motion allows.

#include <Eigen/Geometry>

#include <optional>
#include <vector>

#include "evp/common/options.h"
#include "evp/slam/data/frame.h"
#include "evp/slam/match/matcher_options.h"
#include "evp/slam/solve/two_view_reconstruction.h"

namespace evp::slam {

struct InitializerOptions {
  int min_keypoints = 100;    ///< a frame with fewer keypoints cannot start or complete initialisation
  int min_matches = 100;      ///< fewer matches to the reference frame: restart with a new reference
  int max_reference_age_frames = 30;  ///< replace a reference frame that failed this long
  TwoViewOptions two_view;    ///< reconstruction (H/F) thresholds
  int min_map_points = 100;   ///< the initial map must keep this many points after bundle adjustment
  uint32_t seed = 0x5eed;     ///< RANSAC seed (deterministic runs)

  template <class V>
  void Fields(V& v) {
    v("min_keypoints", min_keypoints, "keypoints");
    v("min_matches", min_matches, "matches");
    v("max_reference_age_frames", max_reference_age_frames, "frames");
    v("two_view", two_view, "");
    v("min_map_points", min_map_points, "points");
    v("seed", seed, "");
  }
  void Check() const {
    EVP_CONFIG_CHECK(min_keypoints >= 8, "init.min_keypoints >= 8");
    EVP_CONFIG_CHECK(min_matches >= 8, "init.min_matches >= 8");
    EVP_CONFIG_CHECK(max_reference_age_frames >= 1, "init.max_reference_age_frames >= 1");
    EVP_CONFIG_CHECK(min_map_points >= 8, "init.min_map_points >= 8");
    two_view.Check();
  }
};

/// A successful two-view initialisation: frame 1 (the reference) at the origin.
struct InitialTwoView {
  Frame reference;
  Eigen::Isometry3d cam2_from_cam1;
  /// (keypoint in reference, keypoint in current, point in cam1) of every triangulated match.
  struct Match {
    int index1, index2;
    Eigen::Vector3d point_in_cam1;
  };
  std::vector<Match> matches;
};

/// The state machine of initialisation. One thread (the tracker's).
class Initializer {
 public:
  Initializer(const InitializerOptions& options, const MatcherOptions& matcher)
      : options_(options), matcher_(matcher) {}

  /// Offers a frame. Returns a reconstruction once the current frame and the reference frame
  /// explain each other; otherwise the frame may become the new reference.
  std::optional<InitialTwoView> Add(const Frame& frame);
  void Reset() { reference_.reset(); }
  bool has_reference() const { return reference_.has_value(); }
  /// Why the last Add did not initialise (for logs).
  const char* last_failure() const { return last_failure_; }

 private:
  InitializerOptions options_;
  MatcherOptions matcher_;
  std::optional<Frame> reference_;
  std::vector<cv::Point2f> prev_matched_;
  int attempts_ = 0;
  const char* last_failure_ = "";
};

}  // namespace evp::slam
