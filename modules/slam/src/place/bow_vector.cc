#include "evp/slam/place/bow_vector.h"

#include <algorithm>

namespace evp::slam {

double ScoreL1(const BowVector& a, const BowVector& b) {
  // Both maps are sorted by word: walk them together (DBoW2's L1Scoring).
  double score = 0;
  auto ia = a.begin(), ib = b.begin();
  while (ia != a.end() && ib != b.end()) {
    if (ia->first == ib->first) {
      score += std::min(ia->second, ib->second);
      ++ia;
      ++ib;
    } else if (ia->first < ib->first) {
      ia = a.lower_bound(ib->first);
    } else {
      ib = b.lower_bound(ia->first);
    }
  }
  return score;
}

}  // namespace evp::slam
