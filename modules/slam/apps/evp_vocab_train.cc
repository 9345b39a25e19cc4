// evp-vocab-train: trains a bag-of-words vocabulary (place/vocabulary.h) on the ORB features
// of the images in some folders and writes it as a vocabulary file.
//
//   evp-vocab-train --images DIR [--images DIR ...] --out FILE [--config FILE]
//                   [--branching K] [--levels L] [--seed N]
//
// Each image is resized by every factor of `scales`, cut into camera-sized tiles (the tracker
// sees camera-sized images), and each tile's ORB features (the tracker's extractor and options,
// `orb` in the config) make one training document.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>

#include "evp/common/command_line.h"
#include "evp/slam/feature/orb_extractor.h"
#include "evp/slam/place/vocabulary_io.h"

namespace {

const char* kUsage =
    "usage: evp-vocab-train --images DIR [--images DIR ...] --out FILE [--config FILE]\n"
    "                       [--branching K] [--levels L] [--seed N] [--print-config]\n"
    "Trains an ORB bag-of-words vocabulary on the images (jpg/png) in the folders.\n";

/// Options of the trainer (the YAML file of --config).
struct TrainOptions {
  std::vector<std::string> images;  ///< folders of training images
  std::string out;                  ///< vocabulary file written
  std::vector<double> scales = {0.7, 0.35};  ///< resize factors applied to each image
  int tile_width = 640;             ///< tile size (the camera's image size), px
  int tile_height = 380;
  double tile_overlap = 0.0;        ///< overlap of neighbouring tiles, fraction of a tile
  int max_tiles_per_image = 200;    ///< per image and scale, at most (evenly spread), count
  evp::slam::OrbOptions orb;
  evp::slam::VocabularyOptions vocabulary;

  template <class V>
  void Fields(V& v) {
    v("images", images, "folders");
    v("out", out, "file");
    v("scales", scales, "resize factors");
    v("tile_width", tile_width, "px");
    v("tile_height", tile_height, "px");
    v("tile_overlap", tile_overlap, "fraction");
    v("max_tiles_per_image", max_tiles_per_image, "count");
    v("orb", orb, "");
    v("vocabulary", vocabulary, "");
  }
  void Check() const {
    EVP_CONFIG_CHECK(!images.empty(), "give at least one --images folder");
    EVP_CONFIG_CHECK(!out.empty(), "give --out FILE");
    EVP_CONFIG_CHECK(!scales.empty(), "scales: at least one");
    for (double s : scales) EVP_CONFIG_CHECK(s > 0 && s <= 4, "scales in (0, 4]");
    EVP_CONFIG_CHECK(tile_width >= 64 && tile_height >= 64, "tiles at least 64 x 64 px");
    EVP_CONFIG_CHECK(tile_overlap >= 0 && tile_overlap < 0.9, "tile_overlap in [0, 0.9)");
    EVP_CONFIG_CHECK(max_tiles_per_image >= 1, "max_tiles_per_image >= 1");
    orb.Check();
    vocabulary.Check();
  }
};

std::vector<std::string> ImageFiles(const std::string& dir) {
  namespace fs = std::filesystem;
  if (!fs::is_directory(dir)) throw evp::ConfigError("not a folder: '" + dir + "'");
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (e.is_regular_file() && (ext == ".jpg" || ext == ".jpeg" || ext == ".png")) {
      files.push_back(e.path().string());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

int main(int argc, char** argv) {
  evp::CommandLine cli("evp-vocab-train", kUsage);
  cli.Custom("--images", [](const std::string& value, YAML::Node* o) {
    (*o)["images"].push_back(value);
  });
  cli.Value("--out", "out");
  cli.Value("--branching", "vocabulary.branching");
  cli.Value("--levels", "vocabulary.levels");
  cli.Value("--seed", "vocabulary.seed");
  TrainOptions options;
  if (auto code = cli.Setup(argc, argv, &options)) return *code;
  try {
    const auto t0 = std::chrono::steady_clock::now();
    evp::slam::OrbExtractor extractor(options.orb);
    std::vector<cv::Mat> documents;
    std::size_t descriptors = 0;
    for (const std::string& dir : options.images) {
      for (const std::string& file : ImageFiles(dir)) {
        const cv::Mat image = cv::imread(file, cv::IMREAD_GRAYSCALE);
        if (image.empty()) throw evp::ConfigError("cannot read image '" + file + "'");
        int tiles_of_file = 0;
        for (double scale : options.scales) {
          cv::Mat scaled;
          cv::resize(image, scaled, cv::Size(), scale, scale, cv::INTER_AREA);
          const int w = options.tile_width, h = options.tile_height;
          if (scaled.cols < w || scaled.rows < h) continue;
          const int step_x = std::max(1, static_cast<int>(w * (1 - options.tile_overlap)));
          const int step_y = std::max(1, static_cast<int>(h * (1 - options.tile_overlap)));
          std::vector<cv::Rect> tiles;
          for (int y = 0; y + h <= scaled.rows; y += step_y) {
            for (int x = 0; x + w <= scaled.cols; x += step_x) tiles.emplace_back(x, y, w, h);
          }
          const double stride = std::max(1.0, static_cast<double>(tiles.size()) /
                                                  options.max_tiles_per_image);
          for (double k = 0; k < tiles.size(); k += stride) {
            std::vector<cv::KeyPoint> kps;
            cv::Mat desc;
            if (!extractor.Extract(scaled(tiles[static_cast<int>(k)]).clone(), &kps, &desc)) continue;
            descriptors += desc.rows;
            documents.push_back(desc);
            ++tiles_of_file;
          }
        }
        std::cout << file << ": " << tiles_of_file << " tiles\n";
      }
    }
    std::cout << "training on " << descriptors << " descriptors from " << documents.size()
              << " tiles (k = " << options.vocabulary.branching
              << ", L = " << options.vocabulary.levels << ")\n";
    const auto voc = evp::slam::Vocabulary::Train(options.vocabulary, documents);
    evp::slam::SaveVocabulary(voc, options.out);
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << "wrote " << options.out << ": " << voc.num_words() << " words, "
              << voc.num_nodes() << " nodes, " << s << " s\n";
    return 0;
  } catch (const evp::ConfigError& e) {
    std::cerr << "evp-vocab-train: " << e.what() << "\n";
    return 2;
  }
}
