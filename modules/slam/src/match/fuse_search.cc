#include "evp/slam/match/fuse_search.h"

#include "evp/slam/match/projection_matcher.h"

namespace evp::slam {
namespace {
// ORB-SLAM's margin on a point's scale-invariance distance range when predicting visibility.
constexpr double kMinDistanceMargin = 0.8;
constexpr double kMaxDistanceMargin = 1.2;
}  // namespace

std::vector<FuseMatch> SearchFuseMatches(const Map& map, KeyFrameId target,
                                         const std::vector<MapPointId>& points,
                                         const MatcherOptions& matcher, double min_view_cos) {
  std::vector<FuseMatch> out;
  const KeyFrame* kf = map.keyframe(target);
  if (!kf) return out;
  const auto& f = *kf->features;
  const Eigen::Vector3d center = kf->CenterInWorld();
  std::vector<ProjectionQuery> queries;
  std::vector<MapPointId> ids;
  cv::Mat descriptors;
  for (MapPointId id : points) {
    const MapPoint* mp = map.point(id);
    if (!mp || mp->descriptor.empty() || mp->observations.count(target)) continue;
    const Eigen::Vector3d pc = kf->cam_from_world * mp->position_in_world;
    if (pc.z() <= 0) continue;
    const Eigen::Vector2d uv = f.intrinsics().Project(pc);
    if (!f.bounds().Contains(uv.x(), uv.y())) continue;
    const Eigen::Vector3d ray = mp->position_in_world - center;
    const double dist = ray.norm();
    if (dist < kMinDistanceMargin * mp->min_distance ||
        dist > kMaxDistanceMargin * mp->max_distance) {
      continue;
    }
    if (ray.dot(mp->normal) < min_view_cos * dist) continue;
    const int level = f.scales().PredictLevel(dist, mp->max_distance);
    queries.push_back(MakeFuseQuery(matcher, f.scales(), static_cast<float>(uv.x()),
                                    static_cast<float>(uv.y()), level));
    ids.push_back(id);
    descriptors.push_back(mp->descriptor);
  }
  if (queries.empty()) return out;
  std::vector<int> found;
  SearchForFuse(matcher, f.scales(), queries, descriptors, f.view(), &found);
  for (std::size_t q = 0; q < found.size(); ++q) {
    if (found[q] >= 0) out.push_back({ids[q], found[q]});
  }
  return out;
}

}  // namespace evp::slam
