#include "evp/slam/place/vocabulary.h"

#include <climits>
#include <cmath>
#include <cstring>
#include <random>
#include <set>

#include "evp/common/binary_io.h"
#include "evp/slam/match/hamming.h"

namespace evp::slam {
namespace {

using Descriptor = std::array<uint8_t, 32>;

constexpr char kMagic[8] = {'E', 'V', 'P', 'V', 'O', 'C', 0, 0};
constexpr uint32_t kVersion = 1;
constexpr uint32_t kNoParent = 0xffffffffu;
constexpr std::size_t kHeaderBytes = 8 + 4 * 4;
constexpr std::size_t kNodeBytes = 4 + 8 + 32;

// A uniform double in [0, 1) from the 53 high bits (the same on every standard library).
double Uniform(std::mt19937_64* rng) { return static_cast<double>((*rng)() >> 11) * 0x1.0p-53; }

int Distance(const Descriptor& a, const Descriptor& b) {
  return HammingDistance(a.data(), b.data());
}

// The bitwise majority of the descriptors `members` (ties give 1, as DBoW2's FORB::meanValue).
Descriptor Majority(const std::vector<Descriptor>& all, const std::vector<int>& members) {
  int ones[256] = {0};
  for (int m : members) {
    const Descriptor& d = all[m];
    for (int byte = 0; byte < 32; ++byte) {
      for (int bit = 0; bit < 8; ++bit) ones[byte * 8 + bit] += (d[byte] >> (7 - bit)) & 1;
    }
  }
  Descriptor out{};
  const int half = static_cast<int>(members.size()) / 2;
  for (int i = 0; i < 256; ++i) {
    if (ones[i] >= half && ones[i] > 0) out[i / 8] |= static_cast<uint8_t>(1 << (7 - i % 8));
  }
  return out;
}

struct Trainer {
  const VocabularyOptions& options;
  const std::vector<Descriptor>& all;
  std::vector<Vocabulary::Node>* nodes;
  std::mt19937_64 rng;

  // k-means++ seeding (Arthur and Vassilvitskii 2007) with Hamming distances.
  std::vector<Descriptor> Seed(const std::vector<int>& members) {
    std::vector<Descriptor> centres;
    const int n = static_cast<int>(members.size());
    centres.push_back(all[members[static_cast<int>(Uniform(&rng) * n)]]);
    std::vector<double> d2(n, 0);
    for (int i = 0; i < n; ++i) {
      const double d = Distance(all[members[i]], centres[0]);
      d2[i] = d * d;
    }
    while (static_cast<int>(centres.size()) < options.branching) {
      double total = 0;
      for (double v : d2) total += v;
      if (total <= 0) break;  // every member equals a centre already
      const double target = Uniform(&rng) * total;
      double acc = 0;
      int pick = n - 1;
      for (int i = 0; i < n; ++i) {
        acc += d2[i];
        if (acc > target) {
          pick = i;
          break;
        }
      }
      centres.push_back(all[members[pick]]);
      for (int i = 0; i < n; ++i) {
        const double d = Distance(all[members[i]], centres.back());
        d2[i] = std::min(d2[i], d * d);
      }
    }
    return centres;
  }

  // Splits node `parent` (at depth `depth`) holding `members` into up to k children.
  void Split(NodeId parent, int depth, const std::vector<int>& members) {
    if (members.empty()) return;
    std::vector<std::vector<int>> clusters;
    std::vector<Descriptor> centres;
    if (static_cast<int>(members.size()) <= options.branching) {
      // Each descriptor is its own cluster (DBoW2).
      for (int m : members) {
        centres.push_back(all[m]);
        clusters.push_back({m});
      }
    } else {
      centres = Seed(members);
      std::vector<int> assignment(members.size(), -1);
      for (int it = 0; it < options.max_iterations; ++it) {
        bool changed = false;
        clusters.assign(centres.size(), {});
        for (std::size_t i = 0; i < members.size(); ++i) {
          int best = INT_MAX, best_c = 0;
          for (std::size_t c = 0; c < centres.size(); ++c) {
            const int d = Distance(all[members[i]], centres[c]);
            if (d < best) {
              best = d;
              best_c = static_cast<int>(c);
            }
          }
          if (assignment[i] != best_c) changed = true;
          assignment[i] = best_c;
          clusters[best_c].push_back(members[i]);
        }
        if (!changed && it > 0) break;
        for (std::size_t c = 0; c < centres.size(); ++c) {
          if (!clusters[c].empty()) centres[c] = Majority(all, clusters[c]);
        }
      }
    }
    std::vector<std::pair<NodeId, int>> created;  // node, cluster
    for (std::size_t c = 0; c < centres.size(); ++c) {
      if (clusters[c].empty()) continue;
      Vocabulary::Node node;
      node.parent = parent;
      node.descriptor = centres[c];
      node.depth = depth + 1;
      nodes->push_back(node);
      created.emplace_back(static_cast<NodeId>(nodes->size() - 1), static_cast<int>(c));
    }
    if (depth + 1 >= options.levels) return;
    for (const auto& [id, c] : created) {
      if (clusters[c].size() > 1) Split(id, depth + 1, clusters[c]);
    }
  }
};

}  // namespace

Vocabulary Vocabulary::Train(const VocabularyOptions& options, const std::vector<cv::Mat>& images) {
  options.Check();
  std::vector<Descriptor> all;
  std::vector<int> image_of;
  for (std::size_t im = 0; im < images.size(); ++im) {
    const cv::Mat& d = images[im];
    if (d.empty()) continue;
    EVP_CONFIG_CHECK(d.type() == CV_8UC1 && d.cols == 32, "training descriptors must be N x 32 CV_8U");
    for (int r = 0; r < d.rows; ++r) {
      Descriptor x;
      std::memcpy(x.data(), d.ptr<uint8_t>(r), 32);
      all.push_back(x);
      image_of.push_back(static_cast<int>(im));
    }
  }
  EVP_CONFIG_CHECK(!all.empty(), "no training descriptors");
  Vocabulary voc;
  voc.branching_ = options.branching;
  voc.levels_ = options.levels;
  voc.nodes_.emplace_back();  // root
  voc.nodes_[0].parent = 0;
  std::vector<int> members(all.size());
  for (std::size_t i = 0; i < all.size(); ++i) members[i] = static_cast<int>(i);
  Trainer trainer{options, all, &voc.nodes_, std::mt19937_64(options.seed)};
  trainer.Split(0, 0, members);
  voc.Finish();
  // idf: log(number of images / number of images containing the word).
  std::vector<int> containing(voc.words_.size(), 0);
  std::vector<int> last_image(voc.words_.size(), -1);
  int num_images = 0;
  for (const cv::Mat& d : images) num_images += !d.empty() && d.rows > 0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const WordId w = voc.Quantize(all[i].data());
    if (last_image[w] != image_of[i]) {
      last_image[w] = image_of[i];
      ++containing[w];
    }
  }
  for (std::size_t w = 0; w < voc.words_.size(); ++w) {
    voc.nodes_[voc.words_[w]].weight =
        containing[w] > 0 ? std::log(static_cast<double>(num_images) / containing[w]) : 0.0;
  }
  return voc;
}

void Vocabulary::Finish() {
  words_.clear();
  for (auto& n : nodes_) n.children.clear();
  for (std::size_t i = 1; i < nodes_.size(); ++i) {
    nodes_[nodes_[i].parent].children.push_back(static_cast<NodeId>(i));
    nodes_[i].depth = nodes_[nodes_[i].parent].depth + 1;
  }
  for (std::size_t i = 1; i < nodes_.size(); ++i) {
    if (nodes_[i].children.empty()) {
      nodes_[i].word = static_cast<int32_t>(words_.size());
      words_.push_back(static_cast<NodeId>(i));
    } else {
      nodes_[i].word = -1;
    }
  }
}

WordId Vocabulary::Quantize(const uint8_t* descriptor, NodeId* node_at_level, int level) const {
  NodeId id = 0;
  if (node_at_level) *node_at_level = 0;
  while (!nodes_[id].children.empty()) {
    int best = INT_MAX;
    NodeId best_id = nodes_[id].children.front();
    for (NodeId c : nodes_[id].children) {
      const int d = HammingDistance(descriptor, nodes_[c].descriptor.data());
      if (d < best) {
        best = d;
        best_id = c;
      }
    }
    id = best_id;
    if (node_at_level && nodes_[id].depth <= level) *node_at_level = id;
  }
  return static_cast<WordId>(nodes_[id].word);
}

void Vocabulary::Transform(const cv::Mat& descriptors, BowVector* bow, FeatureVector* features,
                           int direct_index_level) const {
  bow->clear();
  if (features) features->clear();
  if (empty() || descriptors.empty()) return;
  const int level = std::max(1, std::min(direct_index_level, levels_));
  for (int r = 0; r < descriptors.rows; ++r) {
    NodeId node = 0;
    const WordId w = Quantize(descriptors.ptr<uint8_t>(r), features ? &node : nullptr, level);
    const double weight = nodes_[words_[w]].weight;
    if (weight > 0) (*bow)[w] += weight;
    if (features) (*features)[node].push_back(r);
  }
  double sum = 0;
  for (const auto& [w, v] : *bow) sum += std::abs(v);
  if (sum > 0) {
    for (auto& [w, v] : *bow) v /= sum;
  }
}

std::string Vocabulary::Serialize() const {
  ByteWriter w;
  w.Bytes(kMagic, sizeof(kMagic));
  w.U32(kVersion);
  w.U32(static_cast<uint32_t>(branching_));
  w.U32(static_cast<uint32_t>(levels_));
  w.U32(static_cast<uint32_t>(nodes_.size()));
  for (std::size_t i = 0; i < nodes_.size(); ++i) {
    w.U32(i == 0 ? kNoParent : nodes_[i].parent);
    w.F64(nodes_[i].weight);
    w.Bytes(nodes_[i].descriptor.data(), 32);
  }
  w.U64(Fnv1a64(w.bytes().data(), w.bytes().size()));
  return w.bytes();
}

Vocabulary Vocabulary::Deserialize(const std::string& s) {
  auto fail = [](const std::string& why) { throw VocabularyError("bad vocabulary: " + why); };
  if (s.size() < kHeaderBytes + 8) fail("truncated (" + std::to_string(s.size()) + " bytes)");
  if (std::memcmp(s.data(), kMagic, 8) != 0) fail("not a vocabulary file (wrong magic)");
  const uint32_t version = ByteReader(s, 8, 12).U32();
  if (version != kVersion) {
    fail("version " + std::to_string(version) + ", this build reads " + std::to_string(kVersion));
  }
  ByteReader header(s, 12, kHeaderBytes);
  const uint32_t k = header.U32(), levels = header.U32(), count = header.U32();
  if (k < 2 || k > 64 || levels < 1 || levels > 8) fail("branching or levels out of range");
  if (count < 1 || count > 50000000u) fail("node count " + std::to_string(count));
  const std::size_t expected = kHeaderBytes + static_cast<std::size_t>(count) * kNodeBytes + 8;
  if (s.size() != expected) {
    fail((s.size() < expected ? "truncated: " : "trailing bytes: ") + std::to_string(s.size()) +
         " bytes, expected " + std::to_string(expected));
  }
  if (ByteReader(s, expected - 8, expected).U64() != Fnv1a64(s.data(), expected - 8)) fail("checksum mismatch (corrupt file)");
  Vocabulary voc;
  voc.branching_ = static_cast<int>(k);
  voc.levels_ = static_cast<int>(levels);
  voc.nodes_.resize(count);
  ByteReader r(s, kHeaderBytes, expected - 8);
  for (uint32_t i = 0; i < count; ++i) {
    Node& n = voc.nodes_[i];
    const uint32_t parent = r.U32();
    if (i == 0 ? parent != kNoParent : parent >= i) fail("node " + std::to_string(i) + ": bad parent");
    n.parent = i == 0 ? 0 : parent;
    n.weight = r.F64();
    if (!std::isfinite(n.weight) || n.weight < 0) fail("node " + std::to_string(i) + ": bad weight");
    r.Bytes(n.descriptor.data(), 32);
  }
  voc.Finish();
  for (const Node& n : voc.nodes_) {
    if (n.depth > voc.levels_ || static_cast<int>(n.children.size()) > voc.branching_) {
      fail("tree deeper or wider than its header says");
    }
  }
  return voc;
}

}  // namespace evp::slam
