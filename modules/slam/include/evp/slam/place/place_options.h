#pragma once
/// Options of place recognition (bag-of-words relocalisation and loop detection).

#include <string>

#include "evp/common/options.h"
#include "evp/slam/place/keyframe_database.h"

namespace evp::slam {

/// The vocabulary shipped in the source tree (modules/slam/vocabulary/orb_k10_l4.evpvoc).
std::string DefaultVocabularyPath();

/// Bag-of-words place recognition.
struct PlaceOptions {
  bool enabled = true;  ///< off: no vocabulary, relocalisation tries recent keyframes only, no loops
  std::string vocabulary = DefaultVocabularyPath();  ///< vocabulary file (evp-vocab-train)
  int direct_index_level = 2;     ///< tree depth of the direct index (matching by BoW)
  double bow_ratio = 0.75;        ///< matching by BoW: best < this * second best
  bool bow_check_orientation = true;  ///< matching by BoW: rotation histogram
  int relocalization_min_matches = 15;  ///< BoW matches to a candidate before PnP
  PlaceQueryOptions query;

  template <class V>
  void Fields(V& v) {
    v("enabled", enabled, "");
    v("vocabulary", vocabulary, "file");
    v("direct_index_level", direct_index_level, "tree depth");
    v("bow_ratio", bow_ratio, "");
    v("bow_check_orientation", bow_check_orientation, "");
    v("relocalization_min_matches", relocalization_min_matches, "matches");
    v("query", query, "");
  }
  void Check() const {
    EVP_CONFIG_CHECK(!enabled || !vocabulary.empty(), "place.vocabulary: give a file");
    EVP_CONFIG_CHECK(direct_index_level >= 1, "place.direct_index_level >= 1");
    EVP_CONFIG_CHECK(bow_ratio > 0 && bow_ratio <= 1, "place.bow_ratio in (0, 1]");
    EVP_CONFIG_CHECK(relocalization_min_matches >= 4, "place.relocalization_min_matches >= 4");
    query.Check();
  }
};

}  // namespace evp::slam
