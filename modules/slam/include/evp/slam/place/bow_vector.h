#pragma once
/// Bag-of-words vectors of one image (DBoW2's BowVector and FeatureVector) and their L1 score.

#include <cstdint>
#include <map>
#include <vector>

namespace evp::slam {

/// Index of a word (a leaf of the vocabulary tree), 0 .. Vocabulary::num_words() - 1.
using WordId = uint32_t;
/// Index of a node of the vocabulary tree (0 = root).
using NodeId = uint32_t;

/// Word -> TF-IDF weight, L1-normalised (the weights sum to 1).
using BowVector = std::map<WordId, double>;
/// Direct index: node at the vocabulary's direct-index level -> indices of the features of the
/// image that fall under it (in increasing order). Used to restrict descriptor matching to
/// features that share a node.
using FeatureVector = std::map<NodeId, std::vector<int>>;

/// DBoW2's L1 score of two L1-normalised vectors: 1 - |a - b|_1 / 2 = sum of min(a_w, b_w) over
/// the common words; 1 for equal vectors, 0 for vectors without a common word. Pure.
double ScoreL1(const BowVector& a, const BowVector& b);

}  // namespace evp::slam
