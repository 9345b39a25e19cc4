#pragma once
/// A vocabulary of binary (256-bit ORB) words: a hierarchical k-medians tree (DBoW2, Galvez-Lopez
/// and Tardos 2012), trained with k-means++ seeding and k-majority centres (bitwise majority of
/// the cluster's descriptors), inverse-document-frequency word weights and TF-IDF image vectors.
///
///   Vocabulary voc = Vocabulary::Train(options, descriptors_per_image);
///   BowVector bow; FeatureVector fv;
///   voc.Transform(descriptors, &bow, &fv);   // fv: nodes at options.direct_index_level
///   double s = ScoreL1(bow, other_bow);
///
/// Immutable after construction; any thread may Transform() concurrently.

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "evp/common/options.h"
#include "evp/slam/place/bow_vector.h"

namespace evp::slam {

/// Shape and training of a vocabulary.
struct VocabularyOptions {
  int branching = 10;        ///< k: children per node, count
  int levels = 4;            ///< L: depth of the tree (words = up to k^L leaves), count
  int max_iterations = 10;   ///< k-medians iterations per node at most, count
  uint64_t seed = 1;         ///< k-means++ seeding; the same seed and data give the same tree

  template <class V>
  void Fields(V& v) {
    v("branching", branching, "children per node");
    v("levels", levels, "tree depth");
    v("max_iterations", max_iterations, "count");
    v("seed", seed, "");
  }
  void Check() const {
    EVP_CONFIG_CHECK(branching >= 2 && branching <= 64, "vocabulary.branching in [2, 64]");
    EVP_CONFIG_CHECK(levels >= 1 && levels <= 8, "vocabulary.levels in [1, 8]");
    EVP_CONFIG_CHECK(max_iterations >= 1, "vocabulary.max_iterations >= 1");
  }
};

/// A bad vocabulary file or buffer (wrong magic, version, sizes, checksum, truncation).
class VocabularyError : public ConfigError {
 public:
  using ConfigError::ConfigError;
};

class Vocabulary {
 public:
  /// One node of the tree. The root (index 0) has no descriptor and no parent.
  struct Node {
    NodeId parent = 0;
    std::vector<NodeId> children;
    std::array<uint8_t, 32> descriptor{};
    double weight = 0;      ///< idf weight (leaves only), log(N / n_i)
    int32_t word = -1;      ///< word id of a leaf, -1 for inner nodes
    int depth = 0;          ///< 0 for the root
  };

  /// An empty vocabulary (no words; Transform gives empty vectors).
  Vocabulary() = default;

  /// Trains on the descriptors of a set of training images (each N x 32 CV_8U; an image is one
  /// "document" for the idf weights). Options are Check()ed (throws ConfigError). Deterministic.
  /// Throws ConfigError if there are no descriptors at all.
  static Vocabulary Train(const VocabularyOptions& options, const std::vector<cv::Mat>& images);

  /// The TF-IDF vector of an image (`descriptors` N x 32 CV_8U) and, if `features` is given,
  /// its direct index at tree depth `direct_index_level` (clamped to [1, levels]; ORB-SLAM2
  /// uses 4 levels up from the leaves of a 6-level tree, i.e. depth 2).
  void Transform(const cv::Mat& descriptors, BowVector* bow, FeatureVector* features = nullptr,
                 int direct_index_level = 2) const;
  /// The word of one descriptor (32 bytes) and, optionally, its node at `level`.
  WordId Quantize(const uint8_t* descriptor, NodeId* node_at_level = nullptr,
                  int level = 0) const;

  /// The serialised form: magic "EVPVOC\0\0", version, k, L, node count, nodes (parent,
  /// weight, descriptor), then a 64-bit FNV-1a checksum of everything before it. Little endian.
  std::string Serialize() const;
  /// Parses Serialize()'s output; throws VocabularyError with the reason on any defect.
  static Vocabulary Deserialize(const std::string& bytes);

  bool empty() const { return words_.empty(); }
  int branching() const { return branching_; }
  int levels() const { return levels_; }
  int num_words() const { return static_cast<int>(words_.size()); }
  int num_nodes() const { return static_cast<int>(nodes_.size()); }
  const Node& node(NodeId id) const { return nodes_[id]; }
  /// The idf weight of a word.
  double WordWeight(WordId w) const { return nodes_[words_[w]].weight; }

 private:
  void Finish();  // word ids, depths, children from parents

  int branching_ = 0;
  int levels_ = 0;
  std::vector<Node> nodes_;
  std::vector<NodeId> words_;  // word id -> node
};

}  // namespace evp::slam
