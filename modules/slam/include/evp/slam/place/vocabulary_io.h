#pragma once
/// Reading and writing vocabulary files (the only file access of the place-recognition code).

#include <string>

#include "evp/slam/place/vocabulary.h"

namespace evp::slam {

/// Reads a vocabulary written by SaveVocabulary. Throws VocabularyError naming the file and
/// the defect (missing, unreadable, truncated, wrong magic or version, bad checksum).
Vocabulary LoadVocabulary(const std::string& path);
/// Writes `vocabulary` to `path`; throws VocabularyError if it cannot be written.
void SaveVocabulary(const Vocabulary& vocabulary, const std::string& path);

}  // namespace evp::slam
