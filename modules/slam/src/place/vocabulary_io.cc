#include "evp/slam/place/vocabulary_io.h"

#include <fstream>
#include <sstream>

namespace evp::slam {

Vocabulary LoadVocabulary(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw VocabularyError("cannot open vocabulary file '" + path + "'");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (in.bad()) throw VocabularyError("cannot read vocabulary file '" + path + "'");
  try {
    return Vocabulary::Deserialize(bytes.str());
  } catch (const VocabularyError& e) {
    throw VocabularyError(path + ": " + e.what());
  }
}

void SaveVocabulary(const Vocabulary& vocabulary, const std::string& path) {
  const std::string bytes = vocabulary.Serialize();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw VocabularyError("cannot write vocabulary file '" + path + "'");
}

}  // namespace evp::slam
