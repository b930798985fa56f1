#include "fungraph/io/scenefun3d_json.h"

#include <cmath>
#include <map>
#include <set>

#include "fungraph/core/error.h"
#include "fungraph/core/json_fields.h"
#include "fungraph/core/json_parse.h"
#include "fungraph/io/files.h"

namespace fungraph::io {
namespace fs = std::filesystem;
using nlohmann::json;
namespace {

// Larger coordinates or lengths (metres) are corrupt values, as for PLY vertices.
constexpr double kMaxCoordinateM = 1e6;

// visit_id may be written as an int or a string.
std::string VisitIdOf(const json& v, const std::string& source, const std::string& where) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_integer()) return std::to_string(v.get<int64_t>());
  ThrowBadInput(source, where + ": visit_id must be an integer or a string", BriefJson(v));
}

json VisitIdJson(const std::string& visit_id) {
  // Numeric ids are written as numbers (as SceneFun3D does), anything else as a string.
  if (!visit_id.empty() && visit_id.size() < 18 &&
      visit_id.find_first_not_of("0123456789") == std::string::npos)
    return std::stoll(visit_id);
  return visit_id;
}

Eigen::Vector3d Vec3(const json& v, const std::string& source, const std::string& where) {
  if (!v.is_array() || v.size() != 3)
    ThrowBadInput(source, where + " must be an array of 3 numbers", BriefJson(v));
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) {
    if (!v[i].is_number()) ThrowBadInput(source, where + " must contain numbers", BriefJson(v));
    out[i] = v[i].get<double>();
    if (!std::isfinite(out[i]))
      ThrowBadInput(source, where + " contains a non-finite number", BriefJson(v));
    if (std::abs(out[i]) > kMaxCoordinateM)
      ThrowBadInput(source, where + " contains an absurd magnitude", BriefJson(v),
                    "expected |value| <= 1e6 (metres)");
  }
  return out;
}

// Ids must be unique within a visit: a repeated desc_id or annot_id would silently replace or
// double a ground-truth unit and change the scores.
template <class Item, class IdOf>
void RequireUniqueIds(const std::vector<Item>& items, IdOf id_of, const std::string& source,
                      const std::string& what, const std::string& visit_id) {
  std::set<std::string> seen;
  for (const Item& item : items)
    if (!seen.insert(id_of(item)).second)
      ThrowBadInput(source, "duplicate " + what + (visit_id.empty() ? "" : " in visit " + visit_id),
                    id_of(item), "every " + what + " must appear once per visit");
}

void RequireUniqueAnnotIds(const SceneAnnotations& s, const std::string& source) {
  RequireUniqueIds(
      s.annotations, [](const Annotation& a) { return a.annot_id; }, source, "annot_id",
      s.visit_id);
}

void RequireUniqueDescIds(const SceneDescriptions& s, const std::string& source) {
  RequireUniqueIds(
      s.descriptions, [](const TaskDescription& d) { return d.desc_id; }, source, "desc_id",
      s.visit_id);
}

Annotation ParseOneAnnotation(const json& a, const std::string& source, size_t entry_idx) {
  const std::string where = "annotation #" + std::to_string(entry_idx);
  Annotation out;
  out.annot_id = RequireJsonString(a, "annot_id", source, where);
  const std::string named = "annotation " + out.annot_id;
  const json& indices = RequireJsonField(a, "indices", source, named);
  if (!indices.is_array())
    ThrowBadInput(source, named + ": \"indices\" must be an array", BriefJson(indices));
  out.indices.reserve(indices.size());
  for (const json& v : indices) {
    if (!v.is_number_integer() || v.get<int64_t>() < 0 || v.get<int64_t>() > 0xffffffffLL)
      ThrowBadInput(source, named + ": index is not a non-negative 32-bit integer", BriefJson(v));
    out.indices.push_back(static_cast<uint32_t>(v.get<int64_t>()));
  }
  if (const auto it = a.find("label"); it != a.end() && !it->is_null()) {
    if (!it->is_string())
      ThrowBadInput(source, named + ": \"label\" must be a string", BriefJson(*it));
    const std::string label = it->get<std::string>();
    if (!FindAffordance(label))
      ThrowBadInput(source, "unknown affordance label in annotation " + out.annot_id, label,
                    "valid labels: " + ValidAffordanceNames() +
                        " (or exclude, for a region removed from evaluation)");
    out.label = ParseAffordance(label, source);
  }
  return out;
}

std::vector<SceneAnnotations> ParseAnnotationsAny(const json& j, const std::string& source) {
  if (j.is_object()) {
    SceneAnnotations s;
    if (const auto it = j.find("visit_id"); it != j.end())
      s.visit_id = VisitIdOf(*it, source, "file");
    const json& list = RequireJsonField(j, "annotations", source, "annotations file");
    if (!list.is_array())
      ThrowBadInput(source, "\"annotations\" must be an array", BriefJson(list));
    for (size_t i = 0; i < list.size(); ++i)
      s.annotations.push_back(ParseOneAnnotation(list[i], source, i));
    RequireUniqueAnnotIds(s, source);
    return {std::move(s)};
  }
  if (!j.is_array())
    ThrowBadInput(source, "annotations file must be an object or a list", BriefJson(j),
                  "expected {\"visit_id\", \"annotations\": [...]} or the pre-release flat list");
  std::vector<SceneAnnotations> scenes;
  std::map<std::string, size_t> scene_idx;
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string visit =
        VisitIdOf(RequireJsonField(j[i], "visit_id", source, "annotation #" + std::to_string(i)),
                  source, "annotation #" + std::to_string(i));
    auto [it, inserted] = scene_idx.emplace(visit, scenes.size());
    if (inserted) {
      scenes.emplace_back();
      scenes.back().visit_id = visit;
      scenes.back().prerelease_format = true;
    }
    scenes[it->second].annotations.push_back(ParseOneAnnotation(j[i], source, i));
  }
  for (const auto& scene : scenes) RequireUniqueAnnotIds(scene, source);
  return scenes;
}

TaskDescription ParseOneDescription(const json& d, const std::string& source, size_t entry_idx) {
  const std::string where = "description #" + std::to_string(entry_idx);
  TaskDescription out;
  out.desc_id = RequireJsonString(d, "desc_id", source, where);
  const std::string named = "description " + out.desc_id;
  out.text = RequireJsonString(d, "description", source, named);
  // The test split (and the CVPR'24 challenge's test list) carries no annot_id: its ground truth
  // is private. Such a description has no annot_ids; commands that need ground truth refuse it.
  const auto it = d.find("annot_id");
  if (it == d.end() || it->is_null()) return out;
  const json& ids = *it;
  if (ids.is_string()) {
    out.annot_ids.push_back(ids.get<std::string>());
  } else if (ids.is_array()) {
    for (const json& id : ids) {
      if (!id.is_string())
        ThrowBadInput(source, named + ": annot_id entries must be strings", BriefJson(id));
      out.annot_ids.push_back(id.get<std::string>());
    }
  } else {
    ThrowBadInput(source, named + ": \"annot_id\" must be a list of strings", BriefJson(ids));
  }
  return out;
}

}  // namespace

std::vector<SceneAnnotations> ReadAnnotationsFile(const fs::path& path) {
  return ParseAnnotationsAny(ReadJsonFile(path), path.string());
}

SceneAnnotations ParseAnnotations(const json& j, const std::string& source) {
  auto scenes = ParseAnnotationsAny(j, source);
  if (scenes.empty()) {  // an empty pre-release list
    SceneAnnotations empty;
    empty.prerelease_format = true;
    return empty;
  }
  if (scenes.size() > 1)
    ThrowBadInput(source, "annotations of several visits where one was expected",
                  scenes[0].visit_id + ", " + scenes[1].visit_id, "use ReadAnnotationsFile");
  return std::move(scenes[0]);
}

void CheckAnnotationIndices(const SceneAnnotations& a, size_t vertex_count,
                            const std::string& source) {
  for (const auto& annotation : a.annotations)
    for (uint32_t idx : annotation.indices)
      if (idx >= vertex_count)
        ThrowBadInput(source,
                      "annotation " + annotation.annot_id + " indexes vertex " +
                          std::to_string(idx) + " but the laser scan has only " +
                          std::to_string(vertex_count) + " vertices",
                      std::to_string(idx), "annotations must index the uncropped laser scan");
}

void WriteAnnotations(const fs::path& path, const SceneAnnotations& a) {
  json list = json::array();
  for (const auto& annotation : a.annotations) {
    json entry = {{"annot_id", annotation.annot_id}, {"indices", annotation.indices}};
    if (a.prerelease_format) entry["visit_id"] = VisitIdJson(a.visit_id);
    if (annotation.label) entry["label"] = std::string(AffordanceName(*annotation.label));
    list.push_back(std::move(entry));
  }
  if (a.prerelease_format) {
    WriteJsonAtomically(path, list);
  } else {
    WriteJsonAtomically(path, json{{"visit_id", VisitIdJson(a.visit_id)}, {"annotations", list}});
  }
}

std::vector<SceneDescriptions> ReadDescriptionsFile(const fs::path& path) {
  const std::string source = path.string();
  const json j = ReadJsonFile(path);
  if (j.is_object()) {
    SceneDescriptions s;
    if (const auto it = j.find("visit_id"); it != j.end())
      s.visit_id = VisitIdOf(*it, source, "file");
    const json& list = RequireJsonField(j, "descriptions", source, "descriptions file");
    if (!list.is_array())
      ThrowBadInput(source, "\"descriptions\" must be an array", BriefJson(list));
    for (size_t i = 0; i < list.size(); ++i)
      s.descriptions.push_back(ParseOneDescription(list[i], source, i));
    RequireUniqueDescIds(s, source);
    return {std::move(s)};
  }
  if (!j.is_array())
    ThrowBadInput(source, "descriptions file must be an object or a list", BriefJson(j));
  std::vector<SceneDescriptions> scenes;
  std::map<std::string, size_t> scene_idx;
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string where = "description #" + std::to_string(i);
    const std::string visit =
        VisitIdOf(RequireJsonField(j[i], "visit_id", source, where), source, where);
    auto [it, inserted] = scene_idx.emplace(visit, scenes.size());
    if (inserted) {
      scenes.emplace_back();
      scenes.back().visit_id = visit;
    }
    scenes[it->second].descriptions.push_back(ParseOneDescription(j[i], source, i));
  }
  for (const auto& scene : scenes) RequireUniqueDescIds(scene, source);
  return scenes;
}

void WriteDescriptions(const fs::path& path, const SceneDescriptions& d) {
  json list = json::array();
  for (const auto& desc : d.descriptions)
    list.push_back(
        {{"desc_id", desc.desc_id}, {"annot_id", desc.annot_ids}, {"description", desc.text}});
  WriteJsonAtomically(path, json{{"visit_id", VisitIdJson(d.visit_id)}, {"descriptions", list}});
}

SceneMotions ReadMotionsFile(const fs::path& path) {
  const std::string source = path.string();
  const json j = ReadJsonFile(path);
  SceneMotions out;
  if (const auto it = j.is_object() ? j.find("visit_id") : j.end(); j.is_object() && it != j.end())
    out.visit_id = VisitIdOf(*it, source, "file");
  const json& list = RequireJsonField(j, "motions", source, "motions file");
  if (!list.is_array()) ThrowBadInput(source, "\"motions\" must be an array", BriefJson(list));
  for (size_t i = 0; i < list.size(); ++i) {
    const json& m = list[i];
    Motion motion;
    motion.motion_id = RequireJsonString(m, "motion_id", source, "motion #" + std::to_string(i));
    const std::string named = "motion " + motion.motion_id;
    const json& annot = RequireJsonField(m, "annot_id", source, named);
    if (annot.is_string())
      motion.annot_id = annot.get<std::string>();
    else if (annot.is_array() && annot.size() == 1 && annot[0].is_string())
      motion.annot_id = annot[0].get<std::string>();
    else
      ThrowBadInput(source, named + ": \"annot_id\" must be one string", BriefJson(annot));
    motion.motion_type = RequireJsonString(m, "motion_type", source, named);
    if (motion.motion_type != "trans" && motion.motion_type != "rot")
      ThrowBadInput(source, named + ": unknown motion_type", motion.motion_type,
                    "expected \"trans\" or \"rot\"");
    motion.motion_dir =
        Vec3(RequireJsonField(m, "motion_dir", source, named), source, named + " motion_dir");
    const json& origin = RequireJsonField(m, "motion_origin_idx", source, named);
    if (!origin.is_number_integer() || origin.get<int64_t>() < 0)
      ThrowBadInput(source, named + ": motion_origin_idx must be a non-negative integer",
                    BriefJson(origin));
    motion.motion_origin_idx = origin.get<int64_t>();
    if (const auto it = m.find("motion_viz_orient"); it != m.end() && !it->is_null())
      motion.motion_viz_orient = it->is_string() ? it->get<std::string>() : it->dump();
    out.motions.push_back(std::move(motion));
  }
  return out;
}

void WriteMotions(const fs::path& path, const SceneMotions& m) {
  json list = json::array();
  for (const auto& motion : m.motions) {
    json entry = {
        {"motion_id", motion.motion_id},
        {"annot_id", motion.annot_id},
        {"motion_type", motion.motion_type},
        {"motion_dir", {motion.motion_dir.x(), motion.motion_dir.y(), motion.motion_dir.z()}},
        {"motion_origin_idx", motion.motion_origin_idx}};
    if (motion.motion_viz_orient) entry["motion_viz_orient"] = *motion.motion_viz_orient;
    list.push_back(std::move(entry));
  }
  WriteJsonAtomically(path, json{{"visit_id", VisitIdJson(m.visit_id)}, {"motions", list}});
}

std::vector<ObjectBox> Read3dodAnnotation(const fs::path& path) {
  const std::string source = path.string();
  const json j = ReadJsonFile(path);
  const json& data = RequireJsonField(j, "data", source, "3dod annotation file");
  if (!data.is_array()) ThrowBadInput(source, "\"data\" must be an array", BriefJson(data));
  std::vector<ObjectBox> boxes;
  for (size_t i = 0; i < data.size(); ++i) {
    const json& o = data[i];
    const std::string where = "object #" + std::to_string(i);
    ObjectBox box;
    if (const auto it = o.find("uid"); it != o.end() && it->is_string())
      box.uid = it->get<std::string>();
    box.label = RequireJsonString(o, "label", source, where);
    const json& obb = RequireJsonField(RequireJsonField(o, "segments", source, where), "obbAligned",
                                       source, where + " segments");
    const Eigen::Vector3d centroid =
        Vec3(RequireJsonField(obb, "centroid", source, where), source, where + " centroid");
    const Eigen::Vector3d lengths =
        Vec3(RequireJsonField(obb, "axesLengths", source, where), source, where + " axesLengths");
    const json& axes = RequireJsonField(obb, "normalizedAxes", source, where);
    if (!axes.is_array() || axes.size() != 9)
      ThrowBadInput(source, where + ": normalizedAxes must hold 9 numbers", BriefJson(axes));
    Eigen::Matrix3d r;  // row-major; row k is box axis k
    for (int k = 0; k < 9; ++k) {
      if (!axes[k].is_number())
        ThrowBadInput(source, where + ": normalizedAxes must hold numbers", BriefJson(axes));
      r(k / 3, k % 3) = axes[k].get<double>();
    }
    if (!r.allFinite() ||
        (r * r.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3)
      ThrowBadInput(source, where + ": normalizedAxes is not a rotation matrix", BriefJson(axes));
    if ((lengths.array() < 0).any())
      ThrowBadInput(source, where + ": negative axesLengths",
                    BriefJson(RequireJsonField(obb, "axesLengths", source, where)));
    box.box.world_from_box.linear() = Orthonormalized(r.transpose());
    box.box.world_from_box.translation() = centroid;
    box.box.extent_m = lengths;
    boxes.push_back(std::move(box));
  }
  return boxes;
}

void Write3dodAnnotation(const fs::path& path, const std::vector<ObjectBox>& boxes) {
  json data = json::array();
  for (const auto& b : boxes) {
    const Eigen::Matrix3d r = b.box.world_from_box.linear().transpose();
    json axes = json::array();
    for (int k = 0; k < 9; ++k) axes.push_back(r(k / 3, k % 3));
    const Eigen::Vector3d c = b.box.center();
    json entry = {{"label", b.label},
                  {"segments",
                   {{"obbAligned",
                     {{"centroid", {c.x(), c.y(), c.z()}},
                      {"axesLengths", {b.box.extent_m.x(), b.box.extent_m.y(), b.box.extent_m.z()}},
                      {"normalizedAxes", axes}}}}}};
    if (!b.uid.empty()) entry["uid"] = b.uid;
    data.push_back(std::move(entry));
  }
  WriteJsonAtomically(path, json{{"data", data}});
}

}  // namespace fungraph::io
