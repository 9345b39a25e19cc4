#pragma once
// Internal: ORB-SLAM's DistributeOctTree, spreading keypoints evenly over an image region.

#include <opencv2/core/types.hpp>
#include <vector>

namespace evp::slam::internal {

/// Reusable storage of DistributeQuadtree (one per extractor; not thread-safe).
struct QuadtreeBuffers {
  struct Node {
    float x0, x1, y0, y1;  // region, px
    int begin, end;        // range in `order`
  };
  std::vector<int> order;
  std::vector<Node> nodes;
  std::vector<int> expandable;
  std::vector<int> counts;
};

/// Selects at most `quota` of `keypoints` (positions inside [0, width] x [0, height]) spread
/// over the region: the region starts as round(width / height) square-ish nodes, nodes holding
/// more than one keypoint are split into four until there are at least `quota` nodes (the
/// fullest nodes split first once a full round would overshoot) or none can split; each node
/// keeps its strongest keypoint (by response); if more than `quota` nodes remain the strongest
/// `quota` survive. Writes the indices of the kept keypoints to `kept`. Deterministic.
void DistributeQuadtree(const std::vector<cv::KeyPoint>& keypoints, float width, float height,
                        int quota, QuadtreeBuffers* buffers, std::vector<int>* kept);

}  // namespace evp::slam::internal
