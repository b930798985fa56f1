#include "fungraph/graph/vocab_namer.h"

#include <cmath>
#include <cstdio>
#include <set>

#include "fungraph/core/error.h"
#include "fungraph/core/json_fields.h"
#include "fungraph/core/logging.h"
#include "fungraph/io/files.h"

namespace fungraph::graph {
namespace {

double Norm(const std::vector<float>& v) {
  double sum = 0;
  for (float x : v) sum += static_cast<double>(x) * x;
  return std::sqrt(sum);
}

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
  if (Norm(v) == 0) ThrowBadInput(source, where + ": the embedding is all zero", j.dump());
  return v;
}

// The embeddings at unit length, checked as the file's reader checks them.
void CheckAndNormalise(NamerVocabulary& v) {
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
    const double norm = Norm(e);
    if (!std::isfinite(norm) || norm == 0)
      ThrowBadInput(v.source, ewhere + ": not a finite, non-zero vector");
    for (float& x : e) x = static_cast<float>(x / norm);
  }
}

std::string Fnv1aHex(const std::string& text) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : text) h = (h ^ c) * 0x100000001b3ull;
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string LengthsText(const std::set<size_t>& lengths) {
  std::string text;
  for (size_t n : lengths) text += (text.empty() ? "" : ", ") + std::to_string(n);
  return text;
}

}  // namespace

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
  CheckAndNormalise(v);
  return v;
}

NamerVocabulary ReadNamerVocabulary(const std::filesystem::path& path) {
  return NamerVocabularyFromJson(io::ReadJsonFile(path), path.string());
}

nlohmann::json NamerVocabularyToJson(const NamerVocabulary& vocabulary) {
  return {{"format", kNamerVocabularyFormat},
          {"version", kNamerVocabularyVersion},
          {"names", vocabulary.names},
          {"embeddings", vocabulary.embeddings}};
}

void WriteNamerVocabulary(const std::filesystem::path& path, const NamerVocabulary& vocabulary) {
  io::WriteJsonAtomically(path, NamerVocabularyToJson(vocabulary), -1);
}

VocabularyElementNamer::VocabularyElementNamer(NamerVocabulary vocabulary, std::string up_axis)
    : vocabulary_(std::move(vocabulary)), rules_(std::move(up_axis)) {
  CheckAndNormalise(vocabulary_);
  fingerprint_ = Fnv1aHex(NamerVocabularyToJson(vocabulary_).dump());
}

std::optional<size_t> VocabularyElementNamer::ClosestName(const std::vector<float>& feature) const {
  if (feature.size() != vocabulary_.dim()) return std::nullopt;
  const double norm = Norm(feature);
  if (!(norm > 0) || !std::isfinite(norm)) return std::nullopt;
  std::optional<size_t> best;
  double best_dot = 0;
  for (size_t i = 0; i < vocabulary_.embeddings.size(); ++i) {
    double dot = 0;
    for (size_t k = 0; k < feature.size(); ++k)
      dot += static_cast<double>(feature[k]) * vocabulary_.embeddings[i][k];
    if (!best || dot > best_dot) {  // strictly greater: the first of equals wins
      best = i;
      best_dot = dot;
    }
  }
  return best;
}

std::map<std::string, std::string> VocabularyElementNamer::Name(const SceneGraph& graph) const {
  std::map<std::string, std::string> names = rules_.Name(graph);
  size_t named = 0, without_feature = 0, other_length = 0;
  std::set<size_t> lengths_found;
  for (const GraphNode& e : graph.nodes()) {
    if (e.kind != NodeKind::kElement) continue;
    if (!e.feature.empty()) lengths_found.insert(e.feature.size());
    if (!e.feature.empty() && e.feature.size() != vocabulary_.dim()) {
      ++other_length;
      continue;
    }
    const auto best = ClosestName(e.feature);
    if (!best) {  // no feature, or an all-zero mean
      ++without_feature;
      continue;
    }
    names[e.id] = vocabulary_.names[*best];
    ++named;
  }
  if (named == 0 && other_length > 0)
    throw Error(ErrorKind::kBadInput, vocabulary_.source,
                "the vocabulary's embeddings and the elements' features differ in length",
                "features of length " + LengthsText(lengths_found),
                "embeddings of length " + std::to_string(vocabulary_.dim()) +
                    " in the detector's feature space (e.g. CLIP text embeddings of the model "
                    "that made the detections' features)");
  LogInfo("namer vocab: ", named, " element(s) named from ", vocabulary_.names.size(),
          " vocabulary names");
  if (without_feature + other_length > 0)
    LogWarn("namer vocab: ", without_feature, " element(s) without a feature and ", other_length,
            " whose feature length is not ", vocabulary_.dim(), " keep their rule names");
  return names;
}

}  // namespace fungraph::graph
