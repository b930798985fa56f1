#pragma once
// The namer vocabulary file: the names of a closed vocabulary of functional elements and their
// text embeddings, for graph::VocabularyElementNamer (the paper's "CLIP" row of Table V;
// scripts/detect_gpu.py --write-vocabulary writes it, docs/llm.md):
//   {"format": "fungraph-namer-vocabulary", "version": 1,
//    "names": ["cabinet handle", ...], "embeddings": [[0.01, ...], ...]}
// one embedding per name, all of one length, finite and not all zero.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace fungraph::io {

inline constexpr const char* kNamerVocabularyFormat = "fungraph-namer-vocabulary";
inline constexpr int kNamerVocabularyVersion = 1;

struct NamerVocabulary {
  std::string source;  // the file it was read from (for errors)
  std::vector<std::string> names;
  std::vector<std::vector<float>> embeddings;  // one per name, all of dim()
  size_t dim() const { return embeddings.empty() ? 0 : embeddings.front().size(); }
};

// Throws kBadInput naming `source`, the place and the value for a wrong header, a missing or
// mistyped field, no names, a name count that differs from the embedding count, an empty or
// duplicate name, embeddings of different lengths, a non-finite or all-zero embedding.
NamerVocabulary NamerVocabularyFromJson(const nlohmann::json& j, const std::string& source);
// The same checks on a vocabulary made in code, then every embedding scaled to unit length.
void NormaliseNamerVocabulary(NamerVocabulary& vocabulary);
// Also kMissingInput when the file is absent, kBadInput when it is not JSON.
NamerVocabulary ReadNamerVocabulary(const std::filesystem::path& path);
nlohmann::json NamerVocabularyToJson(const NamerVocabulary& vocabulary);
void WriteNamerVocabulary(const std::filesystem::path& path, const NamerVocabulary& vocabulary);

// Euclidean length of an embedding (or a feature), accumulated in double.
double EmbeddingNorm(const std::vector<float>& v);

}  // namespace fungraph::io
