#include "fungraph/query/grounding_io.h"

#include "fungraph/core/error.h"
#include "fungraph/core/json_fields.h"
#include "fungraph/core/json_parse.h"
#include "fungraph/core/logging.h"
#include "fungraph/io/files.h"
#include "fungraph/io/scenefun3d_json.h"

namespace fungraph::query {
namespace {

// An optional list of strings (absent: empty).
std::vector<std::string> StringList(const nlohmann::json& answer, const char* field,
                                    const std::string& source, const std::string& where) {
  std::vector<std::string> out;
  for (const auto& v : OptionalJsonArray(answer, field, source, where)) {
    if (!v.is_string())
      ThrowBadInput(source, where + ": '" + field + "' must be a list of strings", BriefJson(v));
    out.push_back(v.get<std::string>());
  }
  return out;
}

}  // namespace

nlohmann::json GroundingToJson(const GroundingResult& result) {
  nlohmann::json j;
  j["format"] = kGroundingFormat;
  j["version"] = kGroundingFormatVersion;
  j["scene_id"] = result.scene_id;
  j["grounder"] = result.grounder;
  j["answer_kind"] = result.answer_kind;
  j["answers"] = nlohmann::json::array();
  for (const auto& a : result.answers)
    j["answers"].push_back({{"desc_id", a.desc_id},
                            {"description", a.description},
                            {"node_ids", a.node_ids},
                            {"element_ids", a.element_ids},
                            {"object_ids", a.object_ids},
                            {"confidence", a.confidence},
                            {"explanation", a.explanation}});
  return j;
}

GroundingResult GroundingFromJson(const nlohmann::json& j, const std::string& source) {
  CheckJsonHeader(j, kGroundingFormat, kGroundingFormatVersion, source,
                  "grounding files are written by fungraph-query");
  GroundingResult r;
  r.scene_id = RequireJsonString(j, "scene_id", source, "top level");
  r.grounder = OptionalJsonString(j, "grounder", "", source, "top level");
  // Files written before answer kinds existed hold element answers.
  r.answer_kind = OptionalJsonString(j, "answer_kind", kAnswerElements, source, "top level");
  if (r.answer_kind != kAnswerElements && r.answer_kind != kAnswerObjects)
    ThrowBadInput(
        source, "unknown 'answer_kind'", r.answer_kind,
        std::string("expected \"") + kAnswerElements + "\" or \"" + kAnswerObjects + "\"");
  for (const auto& a : RequireJsonArray(j, "answers", source, "top level")) {
    if (!a.is_object() || !a.contains("desc_id") || !a["desc_id"].is_string())
      ThrowBadInput(source, "an answer needs a string 'desc_id'", BriefJson(a, 200));
    GroundingAnswer g;
    g.desc_id = a["desc_id"].get<std::string>();
    const std::string where = "answer '" + g.desc_id + "'";
    g.description = OptionalJsonString(a, "description", "", source, where);
    g.node_ids = StringList(a, "node_ids", source, where);
    g.element_ids = StringList(a, "element_ids", source, where);
    g.object_ids = StringList(a, "object_ids", source, where);
    g.confidence = RequireJsonNumber(a, "confidence", source, where);
    if (g.confidence < 0 || g.confidence > 1)
      ThrowBadInput(source, where + ": confidence outside [0, 1]", BriefJson(a["confidence"]));
    g.explanation = OptionalJsonString(a, "explanation", "", source, where);
    r.answers.push_back(std::move(g));
  }
  return r;
}

void WriteGroundingFile(const std::filesystem::path& path, const GroundingResult& result) {
  io::WriteJsonAtomically(path, GroundingToJson(result));
}

GroundingResult ReadGroundingFile(const std::filesystem::path& path) {
  return GroundingFromJson(io::ReadJsonFile(path), path.string());
}

std::vector<TaskQuery> ReadTaskQueries(const std::filesystem::path& descriptions_json,
                                       const std::string& scene_id) {
  const auto visits = io::ReadDescriptionsFile(descriptions_json);
  const io::SceneDescriptions* chosen = nullptr;
  for (const auto& v : visits)
    if (v.visit_id == scene_id) chosen = &v;
  if (!chosen) {
    if (visits.size() == 1) {
      chosen = &visits.front();
      LogWarn(descriptions_json.string(), ": descriptions are for visit '", chosen->visit_id,
              "' but the graph is scene '", scene_id, "'; using them anyway");
    } else {
      std::string present;
      for (const auto& v : visits) present += (present.empty() ? "" : ", ") + v.visit_id;
      ThrowBadInput(descriptions_json, "no descriptions for the graph's scene", scene_id,
                    "visits in the file: " + (present.empty() ? std::string("none") : present));
    }
  }
  std::vector<TaskQuery> queries;
  for (const auto& d : chosen->descriptions) queries.push_back({d.desc_id, d.text});
  return queries;
}

}  // namespace fungraph::query
