#include "evp/slam/place/keyframe_database.h"

#include <algorithm>
#include <unordered_set>

namespace evp::slam {

void KeyFrameDatabase::Add(KeyFrameId kf, BowVector bow, FeatureVector features) {
  Erase(kf);
  for (const auto& [word, weight] : bow) inverted_[word].push_back(kf);
  entries_[kf] = Entry{std::move(bow), std::move(features)};
}

void KeyFrameDatabase::Erase(KeyFrameId kf) {
  auto it = entries_.find(kf);
  if (it == entries_.end()) return;
  for (const auto& [word, weight] : it->second.bow) {
    auto& list = inverted_[word];
    list.erase(std::remove(list.begin(), list.end(), kf), list.end());
    if (list.empty()) inverted_.erase(word);
  }
  entries_.erase(it);
}

int KeyFrameDatabase::EraseMissing(const Map& map) {
  std::vector<KeyFrameId> gone;
  for (const auto& [id, e] : entries_) {
    if (!map.HasKeyFrame(id)) gone.push_back(id);
  }
  for (KeyFrameId id : gone) Erase(id);
  return static_cast<int>(gone.size());
}

void KeyFrameDatabase::Clear() {
  entries_.clear();
  inverted_.clear();
}

const KeyFrameDatabase::Entry* KeyFrameDatabase::Get(KeyFrameId kf) const {
  auto it = entries_.find(kf);
  return it == entries_.end() ? nullptr : &it->second;
}

std::vector<KeyFrameId> KeyFrameDatabase::RelocalizationCandidates(
    const BowVector& bow, const Map& map, const PlaceQueryOptions& options) const {
  return Query(bow, {}, 0.0, map, options);
}

std::vector<KeyFrameId> KeyFrameDatabase::LoopCandidates(KeyFrameId kf, double min_score,
                                                         const Map& map,
                                                         const PlaceQueryOptions& options) const {
  const Entry* e = Get(kf);
  const KeyFrame* k = map.keyframe(kf);
  if (!e || !k) return {};
  std::vector<KeyFrameId> excluded = {kf};
  for (const auto& [other, weight] : k->covisibility) excluded.push_back(other);
  return Query(e->bow, excluded, min_score, map, options);
}

std::vector<KeyFrameId> KeyFrameDatabase::Query(const BowVector& bow,
                                                const std::vector<KeyFrameId>& excluded,
                                                double min_score, const Map& map,
                                                const PlaceQueryOptions& options) const {
  const std::unordered_set<KeyFrameId> skip(excluded.begin(), excluded.end());
  // Keyframes sharing words with the query, and how many.
  std::unordered_map<KeyFrameId, int> common;
  for (const auto& [word, weight] : bow) {
    auto it = inverted_.find(word);
    if (it == inverted_.end()) continue;
    for (KeyFrameId kf : it->second) {
      if (!skip.count(kf) && map.HasKeyFrame(kf)) ++common[kf];
    }
  }
  if (common.empty()) return {};
  int max_common = 0;
  for (const auto& [kf, n] : common) max_common = std::max(max_common, n);
  const double min_common = options.min_common_words_ratio * max_common;
  // Score those with enough common words.
  std::unordered_map<KeyFrameId, double> score;
  for (const auto& [kf, n] : common) {
    if (n <= min_common && n != max_common) continue;
    const double s = ScoreL1(bow, entries_.at(kf).bow);
    if (s >= min_score) score[kf] = s;
  }
  if (score.empty()) return {};
  // Accumulate over each candidate's best covisibles; keep the best keyframe of each group.
  struct Group {
    double accumulated;
    KeyFrameId best;
  };
  std::vector<Group> groups;
  double best_accumulated = 0;
  std::vector<KeyFrameId> ids;
  for (const auto& [kf, s] : score) ids.push_back(kf);
  std::sort(ids.begin(), ids.end());  // deterministic order
  for (KeyFrameId kf : ids) {
    double acc = score[kf], best_score = score[kf];
    KeyFrameId best = kf;
    for (KeyFrameId n : map.BestCovisibles(kf, options.group_covisibles)) {
      auto it = score.find(n);
      if (it == score.end()) continue;
      acc += it->second;
      if (it->second > best_score) {
        best_score = it->second;
        best = n;
      }
    }
    groups.push_back({acc, best});
    best_accumulated = std::max(best_accumulated, acc);
  }
  std::sort(groups.begin(), groups.end(), [](const Group& a, const Group& b) {
    return a.accumulated != b.accumulated ? a.accumulated > b.accumulated : a.best < b.best;
  });
  std::vector<KeyFrameId> out;
  for (const Group& g : groups) {
    if (g.accumulated < options.min_group_score_ratio * best_accumulated) break;
    if (std::find(out.begin(), out.end(), g.best) != out.end()) continue;
    out.push_back(g.best);
    if (static_cast<int>(out.size()) >= options.max_candidates) break;
  }
  return out;
}

}  // namespace evp::slam
