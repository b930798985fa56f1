#include "fungraph/query/grounding_io.h"

#include "fungraph/core/error.h"
#include "fungraph/core/json_parse.h"
#include "fungraph/core/logging.h"
#include "fungraph/io/files.h"
#include "fungraph/io/scenefun3d_json.h"

namespace fungraph::query {
namespace {

std::vector<std::string> StringList(const nlohmann::json& a, const std::string& field,
                                    const std::string& source, const std::string& desc_id) {
  if (!a.is_array())
    ThrowBadInput(source, "answer '" + desc_id + "': '" + field + "' must be a list of strings",
                  BriefJson(a));
  std::vector<std::string> out;
  for (const auto& v : a) {
    if (!v.is_string())
      ThrowBadInput(source, "answer '" + desc_id + "': '" + field + "' must be a list of strings",
                    BriefJson(v));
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
  if (!j.is_object() || j.value("format", std::string()) != kGroundingFormat)
    ThrowBadInput(
        source, "not a grounding file",
        j.is_object() && j.contains("format") ? BriefJson(j["format"]) : std::string("no format"),
        std::string("expected \"format\": \"") + kGroundingFormat + "\"");
  if (!j.contains("version") || !j["version"].is_number_integer() ||
      j["version"].get<int>() != kGroundingFormatVersion)
    ThrowBadInput(source, "unsupported grounding file version",
                  j.contains("version") ? BriefJson(j["version"]) : "none",
                  "this build reads version " + std::to_string(kGroundingFormatVersion));
  GroundingResult r;
  if (!j.contains("scene_id") || !j["scene_id"].is_string())
    ThrowBadInput(source, "'scene_id' must be a string",
                  j.contains("scene_id") ? BriefJson(j["scene_id"]) : "missing");
  r.scene_id = j["scene_id"].get<std::string>();
  r.grounder = j.value("grounder", std::string());
  // Files written before answer kinds existed hold element answers.
  if (j.contains("answer_kind")) {
    const auto& k = j["answer_kind"];
    if (!k.is_string() ||
        (k.get<std::string>() != kAnswerElements && k.get<std::string>() != kAnswerObjects))
      ThrowBadInput(
          source, "unknown 'answer_kind'", BriefJson(k),
          std::string("expected \"") + kAnswerElements + "\" or \"" + kAnswerObjects + "\"");
    r.answer_kind = k.get<std::string>();
  }
  if (!j.contains("answers") || !j["answers"].is_array())
    ThrowBadInput(source, "'answers' must be a list",
                  j.contains("answers") ? BriefJson(j["answers"]) : "missing");
  for (const auto& a : j["answers"]) {
    if (!a.is_object() || !a.contains("desc_id") || !a["desc_id"].is_string())
      ThrowBadInput(source, "an answer needs a string 'desc_id'", BriefJson(a, 200));
    GroundingAnswer g;
    g.desc_id = a["desc_id"].get<std::string>();
    g.description = a.value("description", std::string());
    g.node_ids =
        StringList(a.value("node_ids", nlohmann::json::array()), "node_ids", source, g.desc_id);
    g.element_ids = StringList(a.value("element_ids", nlohmann::json::array()), "element_ids",
                               source, g.desc_id);
    g.object_ids =
        StringList(a.value("object_ids", nlohmann::json::array()), "object_ids", source, g.desc_id);
    if (!a.contains("confidence") || !a["confidence"].is_number())
      ThrowBadInput(source, "answer '" + g.desc_id + "': 'confidence' must be a number",
                    a.contains("confidence") ? BriefJson(a["confidence"]) : "missing");
    g.confidence = a["confidence"].get<double>();
    if (g.confidence < 0 || g.confidence > 1)
      ThrowBadInput(source, "answer '" + g.desc_id + "': confidence outside [0, 1]",
                    BriefJson(a["confidence"]));
    g.explanation = a.value("explanation", std::string());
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
