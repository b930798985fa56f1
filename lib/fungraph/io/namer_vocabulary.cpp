#include "fungraph/io/namer_vocabulary.h"

#include <cmath>
#include <set>

#include "fungraph/core/error.h"
#include "fungraph/core/json_fields.h"
#include "fungraph/io/files.h"

namespace fungraph::io {

double EmbeddingNorm(const std::vector<float>& v) {
  double sum = 0;
  for (float x : v) sum += static_cast<double>(x) * x;
  return std::sqrt(sum);
}

namespace {

std::vector<float> EmbeddingFromJson(const nlohmann::json& j, const std::string& source,
                                     const std::string& where) {
  if (!j.is_array() || j.empty())
    ThrowBadInput(source, where + ": expected a non-empty array of numbers", j.dump());
  std::vector<float> v;
  v.reserve(j.size());
  for (const auto& x : j) {
    if (!x.is_number() || !std::isfinite(x.get<double>()))
      ThrowBadInput(source, where + ": expected finite numbers", x.dump());
    v.push_back(x.get<float>());
  }
  if (EmbeddingNorm(v) == 0) ThrowBadInput(source, where + ": the embedding is all zero", j.dump());
  return v;
}

}  // namespace

void NormaliseNamerVocabulary(NamerVocabulary& v) {
  if (v.names.empty())
    ThrowBadInput(v.source, "the vocabulary has no names", "", "list at least one name");
  if (v.embeddings.size() != v.names.size())
    ThrowBadInput(v.source, "one embedding per name expected",
                  std::to_string(v.embeddings.size()) + " embeddings for " +
                      std::to_string(v.names.size()) + " names");
  std::set<std::string> seen;
  for (size_t i = 0; i < v.names.size(); ++i) {
    const std::string where = "names[" + std::to_string(i) + "]";
    if (v.names[i].empty()) ThrowBadInput(v.source, where + ": empty name");
    if (!seen.insert(v.names[i]).second)
      ThrowBadInput(v.source, where + ": duplicate name", v.names[i]);
    auto& e = v.embeddings[i];
    const std::string ewhere = "embeddings[" + std::to_string(i) + "]";
    if (e.size() != v.dim())
      ThrowBadInput(v.source, ewhere + ": every embedding must have the same length",
                    std::to_string(e.size()),
                    "length " + std::to_string(v.dim()) + " as the first");
    const double norm = EmbeddingNorm(e);
    if (!std::isfinite(norm) || norm == 0)
      ThrowBadInput(v.source, ewhere + ": not a finite, non-zero vector");
    for (float& x : e) x = static_cast<float>(x / norm);
  }
}

NamerVocabulary NamerVocabularyFromJson(const nlohmann::json& j, const std::string& source) {
  CheckJsonHeader(j, kNamerVocabularyFormat, kNamerVocabularyVersion, source,
                  "scripts/detect_gpu.py --write-vocabulary writes such files");
  NamerVocabulary v;
  v.source = source;
  const auto& names = RequireJsonArray(j, "names", source, "vocabulary");
  const auto& embeddings = RequireJsonArray(j, "embeddings", source, "vocabulary");
  for (size_t i = 0; i < names.size(); ++i) {
    if (!names[i].is_string())
      ThrowBadInput(source, "names[" + std::to_string(i) + "]: expected a string", names[i].dump());
    v.names.push_back(names[i].get<std::string>());
  }
  for (size_t i = 0; i < embeddings.size(); ++i)
    v.embeddings.push_back(
        EmbeddingFromJson(embeddings[i], source, "embeddings[" + std::to_string(i) + "]"));
  NormaliseNamerVocabulary(v);
  return v;
}

NamerVocabulary ReadNamerVocabulary(const std::filesystem::path& path) {
  return NamerVocabularyFromJson(ReadJsonFile(path), path.string());
}

nlohmann::json NamerVocabularyToJson(const NamerVocabulary& vocabulary) {
  return {{"format", kNamerVocabularyFormat},
          {"version", kNamerVocabularyVersion},
          {"names", vocabulary.names},
          {"embeddings", vocabulary.embeddings}};
}

void WriteNamerVocabulary(const std::filesystem::path& path, const NamerVocabulary& vocabulary) {
  WriteJsonAtomically(path, NamerVocabularyToJson(vocabulary), -1);
}

}  // namespace fungraph::io
