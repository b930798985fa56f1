#include "fungraph/eval/scenes_io.h"

#include <tbb/parallel_for.h>

#include <algorithm>

#include "fungraph/core/error.h"
#include "fungraph/core/logging.h"
#include "fungraph/eval/gt_build.h"
#include "fungraph/io/file_lists.h"
#include "fungraph/io/ply.h"
#include "fungraph/io/scenefun3d_json.h"
#include "fungraph/io/visit_files.h"

namespace fs = std::filesystem;

namespace fungraph::eval {
namespace {

// Class ids of a description's annotations (for class sets); false when one has no label (the
// pre-release format). Ids that name no annotation are skipped (the callers report them).
bool DescriptionClasses(const SceneAnnotations& ann, const TaskDescription& desc,
                        std::vector<int>& class_ids) {
  class_ids.clear();
  for (const auto& id : desc.annot_ids) {
    const auto it = std::find_if(ann.annotations.begin(), ann.annotations.end(),
                                 [&](const Annotation& a) { return a.annot_id == id; });
    if (it == ann.annotations.end()) continue;
    if (!it->label) return false;
    if (*it->label != Affordance::kExclude) class_ids.push_back(AffordanceClassId(*it->label));
  }
  return true;
}

// The entry of `visit` in a per-visit file: the one whose visit_id is the folder name (a single
// entry without visit_id counts as it). Another visit's entry is refused, as fungraph-build does,
// so a file copied into the wrong folder cannot be scored against the wrong scan.
template <class PerVisit>
PerVisit SelectVisit(std::vector<PerVisit> entries, const std::string& visit,
                     const fs::path& path) {
  for (auto& e : entries)
    if (e.visit_id == visit || (entries.size() == 1 && e.visit_id.empty())) {
      e.visit_id = visit;
      return std::move(e);
    }
  if (entries.empty()) {
    PerVisit none;
    none.visit_id = visit;
    return none;
  }
  ThrowBadInput(path, "the file's visit_id disagrees with its folder " + visit,
                "visit_id " + entries.front().visit_id,
                "each <visit>/<visit>_*.json must describe that visit");
}

}  // namespace

SceneAnnotations ReadVisitAnnotations(const fs::path& scenes_root, const std::string& visit) {
  const fs::path path = io::VisitFiles(scenes_root, visit).annotations();
  if (!fs::is_regular_file(path))
    ThrowMissingInput(path, "scoring needs the visit's ground-truth annotations");
  auto files = io::ReadAnnotationsFile(path);
  if (files.empty()) ThrowBadInput(path, "no annotations for visit", visit);
  return SelectVisit(std::move(files), visit, path);
}

io::SceneDescriptions ReadVisitDescriptions(const fs::path& scenes_root, const std::string& visit) {
  const fs::path path = io::VisitFiles(scenes_root, visit).descriptions();
  if (!fs::is_regular_file(path))
    ThrowMissingInput(path, "Task 2 needs the visit's task descriptions");
  return SelectVisit(io::ReadDescriptionsFile(path), visit, path);
}

std::vector<std::string> ListSceneVisits(const fs::path& scenes_root) {
  if (!fs::is_directory(scenes_root))
    ThrowMissingInput(scenes_root, "expected a scenes root folder");
  const std::vector<std::string> visits = io::ListVisits(scenes_root, io::kVisitAnnotations);
  if (visits.empty())
    ThrowBadInput(scenes_root, "no <visit>/<visit>_annotations.json under the scenes root");
  return visits;
}

std::vector<EvalUnit> BuildUnitsFromScenes(const fs::path& scenes_root,
                                           const std::vector<std::string>& visits_in,
                                           GtEncoding encoding) {
  const auto visits = visits_in.empty() ? ListSceneVisits(scenes_root) : visits_in;
  std::vector<std::vector<EvalUnit>> per_visit(visits.size());
  tbb::parallel_for(size_t{0}, visits.size(), [&](size_t i) {
    const io::VisitFiles files(scenes_root, visits[i]);
    const fs::path scan = files.laser_scan();
    const fs::path annotations_path = files.annotations();
    if (!fs::is_regular_file(scan))
      ThrowMissingInput(scan, "the laser scan gives the vertex count");
    const size_t n = io::ReadPlyVertexCount(scan);
    const SceneAnnotations ann = ReadVisitAnnotations(scenes_root, visits[i]);
    if (encoding == GtEncoding::kTask1) {
      EvalUnit u;
      u.name = visits[i];
      u.gt_ids = BuildTask1Gt(ann, n, annotations_path.string());
      per_visit[i].push_back(std::move(u));
    } else {
      const fs::path desc_path = files.descriptions();
      for (const auto& desc : ReadVisitDescriptions(scenes_root, visits[i]).descriptions) {
        EvalUnit u;
        u.name = visits[i] + "_" + desc.desc_id;
        u.gt_ids = BuildTask2Gt(ann, desc, n, desc_path.string());
        u.annotation_classes_known = DescriptionClasses(ann, desc, u.annotation_class_ids);
        per_visit[i].push_back(std::move(u));
      }
    }
  });
  std::vector<EvalUnit> units;
  for (auto& v : per_visit)
    for (auto& u : v) units.push_back(std::move(u));
  std::sort(units.begin(), units.end(),
            [](const EvalUnit& a, const EvalUnit& b) { return a.name < b.name; });
  return units;
}

namespace {

struct PerQuery {
  QueryInput q;
  bool missing = false, empty = false, dropped = false;
};

// Under a reduced class set, a description needing a class outside it is dropped.
bool DroppedByClassSet(const SceneAnnotations& ann, const TaskDescription& desc, ClassSet classes,
                       const fs::path& annotations_path) {
  if (classes == ClassSet::kAll) return false;
  std::vector<int> class_ids;
  if (!DescriptionClasses(ann, desc, class_ids))
    ThrowBadInput(annotations_path,
                  "class set '" + ClassSetName(classes) +
                      "' needs the label of every annotation of description " + desc.desc_id +
                      " (pre-release annotations have none)",
                  desc.desc_id);
  return std::any_of(class_ids.begin(), class_ids.end(),
                     [&](int c) { return !ClassInSet(c, classes); });
}

// The scan vertices of the description's annotations, in annot_ids order.
std::vector<uint32_t> GtIndicesOfDescription(const SceneAnnotations& ann,
                                             const TaskDescription& desc,
                                             const fs::path& desc_path) {
  std::vector<uint32_t> indices;
  for (const auto& id : desc.annot_ids) {
    const auto it = std::find_if(ann.annotations.begin(), ann.annotations.end(),
                                 [&](const Annotation& a) { return a.annot_id == id; });
    if (it == ann.annotations.end())
      ThrowBadInput(desc_path,
                    "description " + desc.desc_id + " names an annotation that does not exist", id);
    indices.insert(indices.end(), it->indices.begin(), it->indices.end());
  }
  return indices;
}

// Every description of one visit with its GT and the union of its predicted masks.
std::vector<PerQuery> LoadVisitQueries(const fs::path& scenes_root, const std::string& visit,
                                       const fs::path& pred_dir, ClassSet classes) {
  const io::VisitFiles files(scenes_root, visit);
  const fs::path scan = files.laser_scan();
  const fs::path annotations_path = files.annotations();
  const fs::path desc_path = files.descriptions();
  if (!fs::is_regular_file(scan)) ThrowMissingInput(scan, "the laser scan gives the vertex count");
  const size_t n = io::ReadPlyVertexCount(scan);
  const SceneAnnotations ann = ReadVisitAnnotations(scenes_root, visit);
  const auto excluded = ExcludedIndices(ann, n, annotations_path.string());
  std::vector<PerQuery> out;
  for (const auto& desc : ReadVisitDescriptions(scenes_root, visit).descriptions) {
    PerQuery pq;
    pq.q.visit_id = visit;
    pq.q.desc_id = desc.desc_id;
    pq.q.text = desc.text;
    if (DroppedByClassSet(ann, desc, classes, annotations_path)) {
      pq.dropped = true;
      out.push_back(std::move(pq));
      continue;
    }
    pq.q.excluded = excluded;
    pq.q.gt_indices = GtIndicesOfDescription(ann, desc, desc_path);
    const auto preds = ReadPredictionFile(pred_dir, visit + "_" + desc.desc_id, GtEncoding::kTask2,
                                          n, &pq.missing, &pq.empty);
    for (const auto& p : preds)
      pq.q.predicted.insert(pq.q.predicted.end(), p.vertex_indices.begin(), p.vertex_indices.end());
    pq.q.prediction_missing = pq.missing || pq.empty;
    out.push_back(std::move(pq));
  }
  return out;
}

// Dropped, missing and empty queries go to the report; the others (and missing / empty ones,
// which score as failed) to the queries.
void RecordQuery(PerQuery& pq, const fs::path& pred_dir, ReadReport& report,
                 std::vector<QueryInput>& out) {
  const std::string unit = pq.q.visit_id + "_" + pq.q.desc_id;
  const std::string file = (pred_dir / (unit + ".txt")).string();
  if (pq.dropped) {
    report.units_dropped_class_set.push_back(unit);
    return;
  }
  if (pq.missing) {
    report.units_without_prediction_file.push_back(unit);
    report.warnings.push_back("no prediction file " + file + ": query counted as failed");
  } else if (pq.empty) {
    report.units_with_empty_prediction_file.push_back(unit);
    report.warnings.push_back("prediction file " + file +
                              " lists no mask: query counted as failed");
  }
  out.push_back(std::move(pq.q));
}

}  // namespace

std::vector<QueryInput> LoadQueries(const fs::path& scenes_root,
                                    const std::vector<std::string>& visits_in,
                                    const fs::path& pred_dir, ReadReport& report,
                                    ClassSet classes) {
  const auto visits = visits_in.empty() ? ListSceneVisits(scenes_root) : visits_in;
  if (!fs::is_directory(pred_dir))
    ThrowMissingInput(pred_dir, "expected a Task 2 submission folder");
  std::vector<std::vector<PerQuery>> per_visit(visits.size());
  tbb::parallel_for(size_t{0}, visits.size(), [&](size_t i) {
    per_visit[i] = LoadVisitQueries(scenes_root, visits[i], pred_dir, classes);
  });
  std::vector<QueryInput> out;
  for (auto& v : per_visit)
    for (auto& pq : v) RecordQuery(pq, pred_dir, report, out);
  for (const auto& w : report.warnings) LogWarn(w);
  return out;
}

}  // namespace fungraph::eval
