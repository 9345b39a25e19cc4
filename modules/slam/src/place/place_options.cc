#include "evp/slam/place/place_options.h"

namespace evp::slam {

std::string DefaultVocabularyPath() { return EVP_SLAM_DEFAULT_VOCABULARY; }

}  // namespace evp::slam
