#pragma once
/// The keyframe database of place recognition (ORB-SLAM2's KeyFrameDatabase): each keyframe's
/// bag-of-words vector and direct index, and the inverted index word -> keyframes, queried for
/// relocalisation and loop candidates.
///
/// Not thread-safe: it is kept in step with the Map and used under the map's mutex (added when
/// a keyframe is inserted, erased when it is culled, cleared with the map).

#include <unordered_map>
#include <vector>

#include "evp/common/options.h"
#include "evp/slam/data/map.h"
#include "evp/slam/place/bow_vector.h"
#include "evp/slam/place/vocabulary.h"

namespace evp::slam {

/// Thresholds of the database queries (ORB-SLAM2's constants).
struct PlaceQueryOptions {
  double min_common_words_ratio = 0.8;  ///< candidates share at least this fraction of the best's common words
  int group_covisibles = 10;            ///< best covisibles of a candidate whose scores are accumulated
  double min_group_score_ratio = 0.75;  ///< groups kept: accumulated score >= this times the best
  int max_candidates = 20;              ///< at most this many candidates returned (best first)

  template <class V>
  void Fields(V& v) {
    v("min_common_words_ratio", min_common_words_ratio, "");
    v("group_covisibles", group_covisibles, "keyframes");
    v("min_group_score_ratio", min_group_score_ratio, "");
    v("max_candidates", max_candidates, "keyframes");
  }
  void Check() const {
    EVP_CONFIG_CHECK(min_common_words_ratio > 0 && min_common_words_ratio <= 1,
                     "place.query.min_common_words_ratio in (0, 1]");
    EVP_CONFIG_CHECK(group_covisibles >= 0, "place.query.group_covisibles >= 0");
    EVP_CONFIG_CHECK(min_group_score_ratio > 0 && min_group_score_ratio <= 1,
                     "place.query.min_group_score_ratio in (0, 1]");
    EVP_CONFIG_CHECK(max_candidates >= 1, "place.query.max_candidates >= 1");
  }
};

class KeyFrameDatabase {
 public:
  /// The bag-of-words form of one keyframe.
  struct Entry {
    BowVector bow;
    FeatureVector features;
  };

  /// Adds (or replaces) keyframe `kf`'s vectors and indexes its words.
  void Add(KeyFrameId kf, BowVector bow, FeatureVector features);
  /// Removes keyframe `kf` (no-op if absent).
  void Erase(KeyFrameId kf);
  /// Removes every keyframe no longer in `map` (culled); returns how many.
  int EraseMissing(const Map& map);
  void Clear();

  /// The entry of `kf`, or null.
  const Entry* Get(KeyFrameId kf) const;
  int size() const { return static_cast<int>(entries_.size()); }

  /// Relocalisation candidates for an image with vector `bow` (ORB-SLAM2
  /// DetectRelocalizationCandidates): keyframes sharing words, filtered by common-word count,
  /// scored, grouped with their covisibles; the best keyframe of each good group, best first.
  std::vector<KeyFrameId> RelocalizationCandidates(const BowVector& bow, const Map& map,
                                                   const PlaceQueryOptions& options) const;
  /// Loop candidates for keyframe `kf` (DetectLoopCandidates): as above, excluding `kf`, its
  /// covisible keyframes and `exclude`, and keyframes scoring below `min_score`.
  std::vector<KeyFrameId> LoopCandidates(KeyFrameId kf, double min_score, const Map& map,
                                         const PlaceQueryOptions& options) const;

 private:
  std::vector<KeyFrameId> Query(const BowVector& bow, const std::vector<KeyFrameId>& excluded,
                                double min_score, const Map& map,
                                const PlaceQueryOptions& options) const;

  std::unordered_map<KeyFrameId, Entry> entries_;
  std::unordered_map<WordId, std::vector<KeyFrameId>> inverted_;
};

}  // namespace evp::slam
