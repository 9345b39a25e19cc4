#include "quadtree.h"

#include <algorithm>
#include <cmath>

namespace evp::slam::internal {
namespace {

using Node = QuadtreeBuffers::Node;

// Nodes narrower and shorter than this are never split (guards against coincident points).
constexpr float kMinNodeSidePx = 1e-3f;

// Splits node `i` into its non-empty quadrants: the first replaces node i, the others are
// appended. Returns the number of nodes added (children - 1).
int Split(const std::vector<cv::KeyPoint>& kps, int i, QuadtreeBuffers* b) {
  const Node n = b->nodes[i];
  const float mx = 0.5f * (n.x0 + n.x1);
  const float my = 0.5f * (n.y0 + n.y1);
  int* first = b->order.data() + n.begin;
  int* last = b->order.data() + n.end;
  int* top_end = std::partition(first, last, [&](int k) { return kps[k].pt.y < my; });
  int* tl_end = std::partition(first, top_end, [&](int k) { return kps[k].pt.x < mx; });
  int* bl_end = std::partition(top_end, last, [&](int k) { return kps[k].pt.x < mx; });
  const Node children[4] = {
      {n.x0, mx, n.y0, my, n.begin, static_cast<int>(tl_end - b->order.data())},
      {mx, n.x1, n.y0, my, static_cast<int>(tl_end - b->order.data()),
       static_cast<int>(top_end - b->order.data())},
      {n.x0, mx, my, n.y1, static_cast<int>(top_end - b->order.data()),
       static_cast<int>(bl_end - b->order.data())},
      {mx, n.x1, my, n.y1, static_cast<int>(bl_end - b->order.data()), n.end}};
  bool replaced = false;
  int added = 0;
  for (const Node& c : children) {
    if (c.end == c.begin) continue;
    if (!replaced) {
      b->nodes[i] = c;
      replaced = true;
    } else {
      b->nodes.push_back(c);
      ++added;
    }
  }
  return added;
}

bool Expandable(const Node& n) {
  return n.end - n.begin > 1 && (n.x1 - n.x0 > kMinNodeSidePx || n.y1 - n.y0 > kMinNodeSidePx);
}

}  // namespace

void DistributeQuadtree(const std::vector<cv::KeyPoint>& kps, float width, float height, int quota,
                        QuadtreeBuffers* b, std::vector<int>* kept) {
  kept->clear();
  const int n_kps = static_cast<int>(kps.size());
  if (n_kps == 0 || quota <= 0 || !(width > 0.0f) || !(height > 0.0f)) return;
  if (n_kps <= quota) {
    // Every node would end with a single keypoint: all are kept.
    kept->resize(n_kps);
    for (int i = 0; i < n_kps; ++i) (*kept)[i] = i;
    return;
  }

  // Initial nodes: a row (wide region) or a column (tall region) of near-square nodes.
  const int cols = std::max(1, static_cast<int>(std::lround(width / height)));
  const int rows = std::max(1, static_cast<int>(std::lround(height / width)));
  const float node_w = width / cols;
  const float node_h = height / rows;
  const int n_init = cols * rows;
  auto init_of = [&](const cv::KeyPoint& kp) {
    const int c = std::clamp(static_cast<int>(kp.pt.x / node_w), 0, cols - 1);
    const int r = std::clamp(static_cast<int>(kp.pt.y / node_h), 0, rows - 1);
    return r * cols + c;
  };
  b->counts.assign(n_init + 1, 0);
  for (const cv::KeyPoint& kp : kps) ++b->counts[init_of(kp) + 1];
  for (int i = 0; i < n_init; ++i) b->counts[i + 1] += b->counts[i];
  b->order.resize(n_kps);
  {
    std::vector<int> fill(b->counts.begin(), b->counts.end() - 1);
    for (int k = 0; k < n_kps; ++k) b->order[fill[init_of(kps[k])]++] = k;
  }
  b->nodes.clear();
  for (int i = 0; i < n_init; ++i) {
    if (b->counts[i + 1] == b->counts[i]) continue;
    const int c = i % cols, r = i / cols;
    b->nodes.push_back({c * node_w, (c + 1) * node_w, r * node_h, (r + 1) * node_h, b->counts[i],
                        b->counts[i + 1]});
  }

  while (static_cast<int>(b->nodes.size()) < quota) {
    b->expandable.clear();
    for (int i = 0; i < static_cast<int>(b->nodes.size()); ++i) {
      if (Expandable(b->nodes[i])) b->expandable.push_back(i);
    }
    if (b->expandable.empty()) break;
    if (b->nodes.size() + 3 * b->expandable.size() < static_cast<std::size_t>(quota)) {
      for (int i : b->expandable) Split(kps, i, b);
      continue;
    }
    // A full round would overshoot: split the fullest nodes first until the quota is met.
    std::stable_sort(b->expandable.begin(), b->expandable.end(), [&](int a, int c) {
      return b->nodes[a].end - b->nodes[a].begin > b->nodes[c].end - b->nodes[c].begin;
    });
    for (int i : b->expandable) {
      Split(kps, i, b);
      if (static_cast<int>(b->nodes.size()) >= quota) break;
    }
  }

  // Strongest keypoint of every node (ties: the lower index).
  for (const Node& n : b->nodes) {
    int best = b->order[n.begin];
    for (int j = n.begin + 1; j < n.end; ++j) {
      const int k = b->order[j];
      if (kps[k].response > kps[best].response ||
          (kps[k].response == kps[best].response && k < best)) {
        best = k;
      }
    }
    kept->push_back(best);
  }
  if (static_cast<int>(kept->size()) > quota) {
    std::sort(kept->begin(), kept->end(), [&](int a, int c) {
      if (kps[a].response != kps[c].response) return kps[a].response > kps[c].response;
      return a < c;
    });
    kept->resize(quota);
  }
}

}  // namespace evp::slam::internal
