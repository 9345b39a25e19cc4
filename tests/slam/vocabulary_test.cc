// Bag-of-words vocabulary: training determinism, place discrimination with the shipped
// vocabulary on rendered images, file round trip, corrupt files rejected.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "evp/slam/feature/orb_extractor.h"
#include "evp/slam/place/place_options.h"
#include "evp/slam/place/vocabulary_io.h"
#include "rendered_flight.h"
#include "texture_util.h"

namespace evp::slam {
namespace {

cv::Mat Describe(const cv::Mat& gray, int features = 1000) {
  OrbOptions o;
  o.num_features = features;
  OrbExtractor ex(o);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  EXPECT_TRUE(ex.Extract(gray, &kps, &desc));
  return desc;
}

// A few training documents: tiles of a procedural texture.
std::vector<cv::Mat> TrainingDocuments() {
  const cv::Mat tex = testing::MakeTexture(1280, 760, 11);
  std::vector<cv::Mat> docs;
  for (int y = 0; y + 380 <= tex.rows; y += 190) {
    for (int x = 0; x + 640 <= tex.cols; x += 320) {
      docs.push_back(Describe(tex(cv::Rect(x, y, 640, 380)).clone(), 500));
    }
  }
  return docs;
}

std::string ShippedVocabulary() {
  const char* src = std::getenv("EVP_SOURCE_DIR");
  return src ? std::string(src) + "/modules/slam/vocabulary/orb_k10_l4.evpvoc"
             : DefaultVocabularyPath();
}

TEST(VocabularyTest, TrainingIsDeterministicAndShaped) {
  const auto docs = TrainingDocuments();
  VocabularyOptions o;
  o.branching = 6;
  o.levels = 3;
  const Vocabulary a = Vocabulary::Train(o, docs), b = Vocabulary::Train(o, docs);
  EXPECT_EQ(a.Serialize(), b.Serialize());
  EXPECT_GT(a.num_words(), 100);
  EXPECT_LE(a.num_words(), 6 * 6 * 6);
  for (int n = 0; n < a.num_nodes(); ++n) {
    EXPECT_LE(a.node(n).depth, 3);
    EXPECT_LE(static_cast<int>(a.node(n).children.size()), 6);
  }
  o.seed = 2;
  EXPECT_NE(Vocabulary::Train(o, docs).Serialize(), a.Serialize());
  // A vector is L1-normalised and scores 1 against itself.
  BowVector v;
  FeatureVector fv;
  a.Transform(docs[0], &v, &fv, 2);
  double sum = 0;
  for (const auto& [w, x] : v) sum += x;
  EXPECT_NEAR(sum, 1.0, 1e-9);
  EXPECT_NEAR(ScoreL1(v, v), 1.0, 1e-9);
  int indexed = 0;
  for (const auto& [node, feats] : fv) {
    EXPECT_LE(a.node(node).depth, 2);
    indexed += static_cast<int>(feats.size());
  }
  EXPECT_EQ(indexed, docs[0].rows);
  EXPECT_THROW(Vocabulary::Train(o, {}), ConfigError);
}

TEST(VocabularyTest, ShippedVocabularyTellsPlacesApart) {
  const Vocabulary voc = LoadVocabulary(ShippedVocabulary());
  EXPECT_EQ(voc.branching(), 10);
  EXPECT_EQ(voc.levels(), 4);
  EXPECT_GT(voc.num_words(), 5000);
  // Rendered downward frames: 0 and 3 overlap (0.45 m apart), 80 is 12 m on (no overlap).
  const auto flight = test::RenderedFlight::Make(81);
  BowVector v0, v3, v80, v0_again;
  voc.Transform(Describe(flight.images[0]), &v0);
  voc.Transform(Describe(flight.images[3]), &v3);
  voc.Transform(Describe(flight.images[80]), &v80);
  voc.Transform(Describe(flight.images[0]), &v0_again);
  const double self = ScoreL1(v0, v0_again), near = ScoreL1(v0, v3), far = ScoreL1(v0, v80);
  std::printf("score self %.3f, neighbour %.3f, other place %.3f\n", self, near, far);
  EXPECT_NEAR(self, 1.0, 1e-9);
  EXPECT_GT(near, 1.5 * far);
  EXPECT_GT(near, 0.1);
}

TEST(VocabularyTest, FileRoundTrip) {
  const Vocabulary voc = LoadVocabulary(ShippedVocabulary());
  const std::string path =
      (std::filesystem::temp_directory_path() / ("evp_voc_" + std::to_string(getpid()))).string();
  SaveVocabulary(voc, path);
  const Vocabulary back = LoadVocabulary(path);
  std::filesystem::remove(path);
  EXPECT_EQ(back.Serialize(), voc.Serialize());
  const cv::Mat desc = Describe(testing::MakeTexture(640, 380, 5));
  BowVector a, b;
  FeatureVector fa, fb;
  voc.Transform(desc, &a, &fa);
  back.Transform(desc, &b, &fb);
  EXPECT_EQ(a, b);
  EXPECT_EQ(fa, fb);
}

TEST(VocabularyTest, CorruptOrTruncatedFilesAreRejected) {
  const std::string good = LoadVocabulary(ShippedVocabulary()).Serialize();
  auto message = [](const std::string& bytes) {
    try {
      Vocabulary::Deserialize(bytes);
    } catch (const VocabularyError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x10;
  EXPECT_NE(message(flipped).find("checksum"), std::string::npos) << message(flipped);
  EXPECT_NE(message(good.substr(0, good.size() - 100)).find("truncated"), std::string::npos);
  EXPECT_NE(message(good.substr(0, 10)).find("truncated"), std::string::npos);
  std::string magic = good;
  magic[0] = 'X';
  EXPECT_NE(message(magic).find("magic"), std::string::npos);
  std::string version = good;
  version[8] = 9;
  EXPECT_NE(message(version).find("version"), std::string::npos);
  EXPECT_NE(message(good + "x").find("trailing"), std::string::npos);
  EXPECT_EQ(message(good), "accepted");
  try {
    LoadVocabulary("/nonexistent/voc.evpvoc");
    ADD_FAILURE() << "a missing file was accepted";
  } catch (const VocabularyError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/voc.evpvoc"), std::string::npos);
  }
}

}  // namespace
}  // namespace evp::slam
