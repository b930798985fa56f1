// The `fungraph._core` extension, second half: the scorers on arrays (Task 1/2 AP, grounding
// success, COCO mAP) and their folder commands (fungraph-eval), the graph builder over a
// sequence with a detection source (fungraph-build), and the rule grounder (fungraph-query).
// Long calls release the GIL; none calls back into Python.

#include "common.h"
#include "fungraph/core/error.h"
#include "fungraph/detect/box_segmenter.h"
#include "fungraph/detect/source.h"
#include "fungraph/eval/coco_eval.h"
#include "fungraph/eval/commands.h"
#include "fungraph/eval/grounding_success.h"
#include "fungraph/eval/gt_build.h"
#include "fungraph/eval/job_report.h"
#include "fungraph/eval/report.h"
#include "fungraph/eval/scan_association.h"
#include "fungraph/eval/segmentation_ap.h"
#include "fungraph/graph/build_io.h"
#include "fungraph/graph/builder.h"
#include "fungraph/io/files.h"
#include "fungraph/io/scenefun3d_scene.h"
#include "fungraph/query/grounding_io.h"
#include "fungraph/query/rule_grounder.h"
#include "fungraph/query/task_parser.h"

namespace fungraph::python {
namespace {

using Path = std::filesystem::path;
using Strings = std::vector<std::string>;

// A detection source without a paired object detector (fields set by name: GCC 12 warns on an
// aggregate initializer that leaves the paired fields out).
detect::SourceSpec SpecOf(const std::string& detector, const Path& detections, const Path& model,
                          const Path& weights, const Path& classes) {
  detect::SourceSpec spec;
  spec.detector = detector;
  spec.detections_path = detections;
  spec.model_path = model;
  spec.weights_path = weights;
  spec.classes_path = classes;
  return spec;
}

// "seg"-style task numbers of the Python API -> the GT encodings of the scorer.
eval::GtEncoding EncodingOfTask(int task) {
  if (task == 1) return eval::GtEncoding::kTask1;
  if (task == 2) return eval::GtEncoding::kTask2;
  throw Error(ErrorKind::kUsage, {}, "task must be 1 or 2", std::to_string(task));
}

SceneAnnotations AnnotationsOf(const std::vector<Annotation>& annotations) {
  SceneAnnotations out;
  out.annotations = annotations;
  return out;
}

eval::ScanAssociationOptions AssociationOptions(int neighbours, double max_distance_m) {
  eval::ScanAssociationOptions o;
  o.neighbours = neighbours;
  o.max_distance_m = max_distance_m;
  o.Table().Validate(o, "scan_association arguments");
  return o;
}

// ---------------------------------------------------------------------------------------------
// Task 1 / Task 2 AP.

void BindSegmentation(py::module_& m) {
  py::class_<eval::PredictionMask>(m, "PredictionMask",
                                   "One predicted mask over a unit's uncropped scan vertices.")
      .def(py::init(
               [](py::handle vertex_indices, double confidence, int class_id, std::string source) {
                 return eval::PredictionMask{class_id, confidence,
                                             IndicesFromArray(vertex_indices, "vertex_indices"),
                                             std::move(source)};
               }),
           py::arg("vertex_indices"), py::arg("confidence"), py::arg("class_id") = 1,
           py::arg("source") = "python",
           "vertex_indices sorted and unique; class_id 1..9 (Task 1) or 1 (Task 2)")
      .def_readonly("class_id", &eval::PredictionMask::class_id)
      .def_readonly("confidence", &eval::PredictionMask::confidence)
      .def_readonly("source", &eval::PredictionMask::source)
      .def_property_readonly("vertex_indices",
                             [](py::object self) {
                               return VectorView(
                                   self.cast<const eval::PredictionMask&>().vertex_indices, self);
                             })
      .def("__repr__", [](const eval::PredictionMask& p) {
        return "<PredictionMask class " + std::to_string(p.class_id) + " conf " +
               std::to_string(p.confidence) + " " + std::to_string(p.vertex_indices.size()) +
               " vertices>";
      });
  py::class_<eval::EvalUnit>(m, "EvalUnit", "A visit (Task 1) or a task description (Task 2).")
      .def(py::init([](std::string name, py::handle gt_ids,
                       std::vector<eval::PredictionMask> predictions,
                       std::optional<std::vector<int>> annotation_class_ids) {
             eval::EvalUnit u;
             u.name = std::move(name);
             u.gt_ids = IndicesFromArray(gt_ids, "gt_ids");
             u.predictions = std::move(predictions);
             if (annotation_class_ids) {
               u.annotation_classes_known = true;
               u.annotation_class_ids = *annotation_class_ids;
             }
             return u;
           }),
           py::arg("name"), py::arg("gt_ids"),
           py::arg("predictions") = std::vector<eval::PredictionMask>{},
           py::arg("annotation_class_ids") = py::none())
      .def_readonly("name", &eval::EvalUnit::name)
      .def_readwrite("predictions", &eval::EvalUnit::predictions)
      .def_property_readonly("gt_ids", [](py::object self) {
        return VectorView(self.cast<const eval::EvalUnit&>().gt_ids, self);
      });
  py::class_<eval::ClassScores>(m, "ClassScores")
      .def_readonly("class_id", &eval::ClassScores::class_id)
      .def_readonly("name", &eval::ClassScores::name)
      .def_readonly("has_gt", &eval::ClassScores::has_gt)
      .def_readonly("ap", &eval::ClassScores::ap)
      .def_readonly("ap50", &eval::ClassScores::ap50)
      .def_readonly("ap25", &eval::ClassScores::ap25)
      .def_readonly("ap10", &eval::ClassScores::ap10)
      .def_readonly("ap_at", &eval::ClassScores::ap_at)
      .def_readonly("num_gt_instances", &eval::ClassScores::num_gt_instances)
      .def_readonly("num_predictions", &eval::ClassScores::num_predictions);
  py::class_<eval::SegmentationResult>(m, "SegmentationResult",
                                       "Task 1/2 AP as the official SceneFun3D script computes it.")
      .def_readonly("classes", &eval::SegmentationResult::classes)
      .def_readonly("ap", &eval::SegmentationResult::ap)
      .def_readonly("ap50", &eval::SegmentationResult::ap50)
      .def_readonly("ap25", &eval::SegmentationResult::ap25)
      .def_readonly("ap10", &eval::SegmentationResult::ap10)
      .def_readonly("num_units", &eval::SegmentationResult::num_units)
      .def_readonly("num_gt_instances", &eval::SegmentationResult::num_gt_instances)
      .def_readonly("num_predictions", &eval::SegmentationResult::num_predictions)
      .def_readonly("num_excluded_vertices", &eval::SegmentationResult::num_excluded_vertices)
      .def(
          "to_dict",
          [](const eval::SegmentationResult& r) {
            return JsonToPython(eval::SegmentationToJson(r));
          },
          "The result as fungraph-eval seg/ground writes it (without inputs and read report).")
      .def("__repr__", [](const eval::SegmentationResult& r) {
        return "<SegmentationResult ap " + std::to_string(r.ap) + " ap50 " +
               std::to_string(r.ap50) + " ap25 " + std::to_string(r.ap25) + " ap10 " +
               std::to_string(r.ap10) + ">";
      });
  m.def(
      "iou_thresholds",
      [] {
        const auto t = eval::IouThresholds();
        return std::vector<double>(t.begin(), t.end());
      },
      "The eleven IoU thresholds: the official nine (0.5..0.9), then 0.25 and 0.10.");
  m.def(
      "score_segmentation",
      [](const std::vector<eval::EvalUnit>& units, int task, const std::string& classes) {
        const auto encoding = EncodingOfTask(task);
        const auto class_set = eval::ParseClassSet(classes);
        py::gil_scoped_release release;
        return eval::ScoreSegmentation(units, encoding, class_set);
      },
      py::arg("units"), py::arg("task") = 1, py::arg("classes") = "all",
      "Scores every unit together (pooled per class). classes: 'all' or 'paper7'.");
  m.def(
      "build_task1_gt",
      [](const std::vector<Annotation>& annotations, size_t vertex_count) {
        return VectorArray(
            eval::BuildTask1Gt(AnnotationsOf(annotations), vertex_count, "annotations"));
      },
      py::arg("annotations"), py::arg("vertex_count"),
      "Per-vertex Task 1 GT ids (class_id*1000 + k + 1, 255 excluded) as the official "
      "preparation.");
  m.def(
      "build_task2_gt",
      [](const std::vector<Annotation>& annotations, const TaskDescription& description,
         size_t vertex_count) {
        return VectorArray(eval::BuildTask2Gt(AnnotationsOf(annotations), description, vertex_count,
                                              "annotations"));
      },
      py::arg("annotations"), py::arg("description"), py::arg("vertex_count"),
      "Per-vertex Task 2 GT ids of one description (i + 1, 255 excluded).");
  m.def(
      "excluded_indices",
      [](const std::vector<Annotation>& annotations, size_t vertex_count) {
        return VectorArray(
            eval::ExcludedIndices(AnnotationsOf(annotations), vertex_count, "annotations"));
      },
      py::arg("annotations"), py::arg("vertex_count"));

  py::class_<eval::ScanIndex>(m, "ScanIndex",
                              "Exact fixed-radius nearest-neighbour index over a laser scan.")
      .def(py::init([](py::handle scan_points, double cell_size_m) {
             const auto points = PointsFromArray(scan_points, "scan_points");
             py::gil_scoped_release release;
             return std::make_unique<eval::ScanIndex>(points, cell_size_m);
           }),
           py::arg("scan_points"), py::arg("cell_size_m") = 0.005)
      .def("__len__", &eval::ScanIndex::size)
      .def(
          "associate",
          [](const eval::ScanIndex& index, py::handle points, int neighbours,
             double max_distance_m) {
            const auto query = PointsFromArray(points, "points");
            const auto options = AssociationOptions(neighbours, max_distance_m);
            std::vector<uint32_t> out;
            {
              py::gil_scoped_release release;
              out = eval::AssociatePoints(index, query, options);
            }
            return VectorArray(std::move(out));
          },
          py::arg("points"), py::arg("neighbours") = 8, py::arg("max_distance_m") = 0.005,
          "Sorted unique scan vertices within max_distance_m of the points (k nearest each).");
  m.def(
      "graph_predictions",
      [](const SceneGraph& graph, const eval::ScanIndex& index, int neighbours,
         double max_distance_m) {
        const auto options = AssociationOptions(neighbours, max_distance_m);
        py::gil_scoped_release release;
        return eval::AssociatePredictions(
            index, eval::PredictionsFromSceneGraph(graph, graph.scene_id), options);
      },
      py::arg("graph"), py::arg("scan_index"), py::arg("neighbours") = 8,
      py::arg("max_distance_m") = 0.005,
      "Task 1 predictions of a graph's element nodes: class = affordance, confidence, and the scan "
      "vertices their points reach (as fungraph-eval seg --graphs).");
}

// ---------------------------------------------------------------------------------------------
// Grounding success and COCO mAP.

void BindGroundingAndCoco(py::module_& m) {
  py::class_<eval::QueryInput>(m, "QueryInput",
                               "One task: its GT vertices, prediction and exclusions.")
      .def(py::init([](py::handle gt_indices, py::handle predicted, py::handle excluded,
                       std::string visit_id, std::string desc_id, std::string text,
                       bool prediction_missing) {
             eval::QueryInput q;
             q.visit_id = std::move(visit_id), q.desc_id = std::move(desc_id),
             q.text = std::move(text);
             q.gt_indices = IndicesFromArray(gt_indices, "gt_indices");
             q.predicted = IndicesFromArray(predicted, "predicted");
             q.excluded = IndicesFromArray(excluded, "excluded");
             q.prediction_missing = prediction_missing;
             return q;
           }),
           py::arg("gt_indices"), py::arg("predicted"), py::arg("excluded") = py::list(),
           py::arg("visit_id") = "", py::arg("desc_id") = "", py::arg("text") = "",
           py::arg("prediction_missing") = false)
      .def_readonly("visit_id", &eval::QueryInput::visit_id)
      .def_readonly("desc_id", &eval::QueryInput::desc_id)
      .def_readonly("text", &eval::QueryInput::text);
  py::class_<eval::QueryOutcome>(m, "QueryOutcome")
      .def_readonly("visit_id", &eval::QueryOutcome::visit_id)
      .def_readonly("desc_id", &eval::QueryOutcome::desc_id)
      .def_readonly("text", &eval::QueryOutcome::text)
      .def_readonly("num_gt", &eval::QueryOutcome::num_gt)
      .def_readonly("num_predicted", &eval::QueryOutcome::num_predicted)
      .def_readonly("num_intersection", &eval::QueryOutcome::num_intersection)
      .def_readonly("iou", &eval::QueryOutcome::iou)
      .def_readonly("success25", &eval::QueryOutcome::success25)
      .def_readonly("success_any", &eval::QueryOutcome::success_any);
  py::class_<eval::GroundingRate>(m, "GroundingRate")
      .def_readonly("visit_id", &eval::GroundingRate::visit_id)
      .def_readonly("num_queries", &eval::GroundingRate::num_queries)
      .def_readonly("num_success25", &eval::GroundingRate::num_success25)
      .def_readonly("num_success_any", &eval::GroundingRate::num_success_any)
      .def_readonly("rate25", &eval::GroundingRate::rate25)
      .def_readonly("rate_any", &eval::GroundingRate::rate_any);
  py::class_<eval::GroundingSuccessResult>(m, "GroundingSuccessResult")
      .def_readonly("queries", &eval::GroundingSuccessResult::queries)
      .def_readonly("scenes", &eval::GroundingSuccessResult::scenes)
      .def_readonly("total", &eval::GroundingSuccessResult::total)
      .def("to_dict", [](const eval::GroundingSuccessResult& r) {
        return JsonToPython(eval::GroundingSuccessToJson(r));
      });
  m.def("score_query", &eval::ScoreQuery, py::arg("query"), py::arg("success_iou") = 0.25);
  m.def(
      "score_grounding_success",
      [](const std::vector<eval::QueryInput>& queries, double success_iou) {
        py::gil_scoped_release release;
        return eval::ScoreGroundingSuccess(queries, success_iou);
      },
      py::arg("queries"), py::arg("success_iou") = 0.25,
      "Per-query IoU and success (IoU >= success_iou, IoU > 0) per scene and in total (paper Table "
      "IV).");

  py::class_<eval::CocoCategoryScores>(m, "CocoCategoryScores")
      .def_readonly("id", &eval::CocoCategoryScores::id)
      .def_readonly("name", &eval::CocoCategoryScores::name)
      .def_readonly("ap", &eval::CocoCategoryScores::ap)
      .def_readonly("ap50", &eval::CocoCategoryScores::ap50)
      .def_readonly("num_gt", &eval::CocoCategoryScores::num_gt)
      .def_readonly("num_detections", &eval::CocoCategoryScores::num_detections);
  py::class_<eval::CocoEvalResult>(m, "CocoEvalResult",
                                   "pycocotools' twelve bbox numbers (-1: no GT).")
      .def_readonly("map", &eval::CocoEvalResult::map)
      .def_readonly("map50", &eval::CocoEvalResult::map50)
      .def_readonly("map75", &eval::CocoEvalResult::map75)
      .def_readonly("map_small", &eval::CocoEvalResult::map_small)
      .def_readonly("map_medium", &eval::CocoEvalResult::map_medium)
      .def_readonly("map_large", &eval::CocoEvalResult::map_large)
      .def_readonly("ar1", &eval::CocoEvalResult::ar1)
      .def_readonly("ar10", &eval::CocoEvalResult::ar10)
      .def_readonly("ar100", &eval::CocoEvalResult::ar100)
      .def_readonly("categories", &eval::CocoEvalResult::categories)
      .def_readonly("num_images", &eval::CocoEvalResult::num_images)
      .def_readonly("num_gt", &eval::CocoEvalResult::num_gt)
      .def_readonly("num_detections", &eval::CocoEvalResult::num_detections)
      .def("to_dict",
           [](const eval::CocoEvalResult& r) { return JsonToPython(eval::CocoToJson(r)); });
  m.def(
      "evaluate_coco",
      [](const io::CocoDataset& gt, const std::vector<io::CocoResult>& results) {
        py::gil_scoped_release release;
        return eval::EvaluateCocoBoxes(gt, results, "results");
      },
      py::arg("gt"), py::arg("results"), "COCO bbox mAP exactly as pycocotools' COCOeval.");
  m.def(
      "evaluate_coco_arrays",
      [](const io::CocoDataset& gt, py::handle image_id, py::handle category_id, py::handle bbox,
         py::handle score) {
        const auto images = py::array_t<int64_t, py::array::forcecast>::ensure(image_id);
        const auto categories = py::array_t<int64_t, py::array::forcecast>::ensure(category_id);
        const auto boxes =
            py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(bbox);
        const auto scores = py::array_t<double, py::array::forcecast>::ensure(score);
        if (!images || !categories || !boxes || !scores || images.ndim() != 1 ||
            boxes.ndim() != 2 || boxes.shape(1) != 4 || categories.size() != images.size() ||
            scores.size() != images.size() || boxes.shape(0) != images.size())
          throw Error(ErrorKind::kBadInput, {},
                      "detections: expected image_id, category_id, score of length N and bbox N x "
                      "4 (x, y, w, h)");
        std::vector<io::CocoResult> results(static_cast<size_t>(images.size()));
        for (size_t i = 0; i < results.size(); ++i) {
          results[i].image_id = images.at(i), results[i].category_id = categories.at(i),
          results[i].score = scores.at(i);
          for (int c = 0; c < 4; ++c) results[i].bbox[c] = boxes.at(i, c);
        }
        py::gil_scoped_release release;
        return eval::EvaluateCocoBoxes(gt, results, "arrays");
      },
      py::arg("gt"), py::arg("image_id"), py::arg("category_id"), py::arg("bbox"), py::arg("score"),
      "evaluate_coco on numpy arrays of N detections (bbox N x 4 as x, y, w, h).");
}

// ---------------------------------------------------------------------------------------------
// The folder commands of fungraph-eval, one function each, returning the result JSON.

void BindEvalCommands(py::module_& m) {
  m.def(
      "eval_segmentation",
      [](const Path& out, int task, const Path& scenes, const Path& gt, const Path& pred,
         const Path& graphs, const Strings& visits, const std::string& classes, bool strict,
         bool overwrite, int neighbours, double max_distance_m) {
        eval::SegmentationJob job;
        job.encoding = EncodingOfTask(task);
        job.scenes_root = scenes, job.gt_dir = gt, job.pred_dir = pred, job.graphs_dir = graphs;
        job.visits = visits, job.out_json = out, job.overwrite = overwrite, job.strict = strict;
        job.classes = eval::ParseClassSet(classes);
        job.association = AssociationOptions(neighbours, max_distance_m);
        nlohmann::json j;
        {
          py::gil_scoped_release release;
          j = eval::ToJson(job, eval::RunSegmentationJob(job));
        }
        return JsonToPython(j);
      },
      py::kw_only(), py::arg("out"), py::arg("task") = 1, py::arg("scenes") = std::string(),
      py::arg("gt") = std::string(), py::arg("pred") = std::string(),
      py::arg("graphs") = std::string(), py::arg("visits") = Strings{}, py::arg("classes") = "all",
      py::arg("strict") = false, py::arg("overwrite") = false, py::arg("neighbours") = 8,
      py::arg("max_distance_m") = 0.005,
      "fungraph-eval seg (task=1) / ground (task=2): writes out (.json + .md/.tex/.csv), returns "
      "the JSON.");
  m.def(
      "eval_queries",
      [](const Path& scenes, const Path& pred, const Path& out, const Strings& visits,
         double success_iou, const std::string& classes, bool strict, bool overwrite) {
        eval::QueriesJob job;
        job.scenes_root = scenes, job.pred_dir = pred, job.out_json = out, job.visits = visits;
        job.success_iou = success_iou, job.classes = eval::ParseClassSet(classes);
        job.strict = strict, job.overwrite = overwrite;
        nlohmann::json j;
        {
          py::gil_scoped_release release;
          j = eval::ToJson(job, eval::RunQueriesJob(job));
        }
        return JsonToPython(j);
      },
      py::kw_only(), py::arg("scenes"), py::arg("pred"), py::arg("out"),
      py::arg("visits") = Strings{}, py::arg("success_iou") = 0.25, py::arg("classes") = "all",
      py::arg("strict") = false, py::arg("overwrite") = false,
      "fungraph-eval queries: per-query grounding success of a Task 2 folder.");
  m.def(
      "eval_coco",
      [](const Path& gt, const Path& results, const Path& out, bool overwrite) {
        eval::CocoJob job{gt, results, out, overwrite};
        nlohmann::json j;
        {
          py::gil_scoped_release release;
          j = eval::ToJson(job, eval::RunCocoJob(job));
        }
        return JsonToPython(j);
      },
      py::kw_only(), py::arg("gt"), py::arg("results"), py::arg("out"),
      py::arg("overwrite") = false,
      "fungraph-eval coco: bbox mAP of a results file against a COCO dataset.");
  m.def(
      "export_submission",
      [](const Path& graphs, const Path& scenes, const Path& out, const Path& grounding,
         const Strings& visits, bool overwrite, int neighbours, double max_distance_m) {
        eval::ExportJob job;
        job.graphs_dir = graphs, job.scenes_root = scenes, job.out_dir = out,
        job.grounding_json = grounding;
        job.visits = visits, job.overwrite = overwrite;
        job.association = AssociationOptions(neighbours, max_distance_m);
        nlohmann::json j;
        {
          py::gil_scoped_release release;
          j = eval::ToJson(eval::RunExportJob(job));
        }
        return JsonToPython(j);
      },
      py::kw_only(), py::arg("graphs"), py::arg("scenes"), py::arg("out"),
      py::arg("grounding") = std::string(), py::arg("visits") = Strings{},
      py::arg("overwrite") = false, py::arg("neighbours") = 8, py::arg("max_distance_m") = 0.005,
      "fungraph-eval export: an official Task 1 submission (Task 2 with grounding answers).");
  m.def(
      "validate_submission",
      [](const Path& pred, int task, const Path& gt, const Path& scenes, const Strings& visits,
         const Path& out, bool overwrite) {
        eval::ValidateJob job;
        job.pred_dir = pred, job.task = task, job.gt_dir = gt, job.scenes_root = scenes;
        job.visits = visits, job.out_json = out, job.overwrite = overwrite;
        nlohmann::json j;
        {
          py::gil_scoped_release release;
          j = eval::ToJson(eval::RunValidateJob(job));
        }
        return JsonToPython(j);
      },
      py::kw_only(), py::arg("pred"), py::arg("task") = 1, py::arg("gt") = std::string(),
      py::arg("scenes") = std::string(), py::arg("visits") = Strings{},
      py::arg("out") = std::string(), py::arg("overwrite") = false,
      "fungraph-eval validate: the pre-upload report (its 'ok' says whether it would be scored).");
  m.def(
      "eval_links",
      [](const Path& scenes, const Path& graphs, const Path& out, const Strings& visits,
         double min_element_iou, double min_object_share, bool overwrite) {
        eval::LinksJob job;
        job.scenes_root = scenes, job.graphs_dir = graphs, job.out_json = out, job.visits = visits;
        job.links.min_element_iou = min_element_iou, job.links.min_object_share = min_object_share;
        job.overwrite = overwrite;
        nlohmann::json j;
        {
          py::gil_scoped_release release;
          j = eval::ToJson(job, eval::RunLinksJob(job));
        }
        return JsonToPython(j);
      },
      py::kw_only(), py::arg("scenes"), py::arg("graphs"), py::arg("out"),
      py::arg("visits") = Strings{}, py::arg("min_element_iou") = 0.25,
      py::arg("min_object_share") = 0.5, py::arg("overwrite") = false,
      "fungraph-eval links: parent links of built graphs against synthetic ground truth.");
}

// ---------------------------------------------------------------------------------------------
// Detection sources and the builder.

using SourcePtr = std::shared_ptr<detect::DetectionSource>;

py::object MaskView(const cv::Mat& mask) {
  if (mask.empty()) return py::none();
  cv::Mat held = mask.isContinuous() ? mask : mask.clone();
  const auto rows = held.rows, cols = held.cols;
  const auto step = static_cast<py::ssize_t>(held.step[0]);
  const uint8_t* data = held.data;
  return py::array_t<uint8_t>({py::ssize_t(rows), py::ssize_t(cols)}, {step, py::ssize_t{1}}, data,
                              CapsuleOwning(std::move(held)));
}

void BindDetections(py::module_& m) {
  py::class_<Detection>(m, "Detection", "One 2D detection (object or functional element).")
      .def_property_readonly("kind",
                             [](const Detection& d) {
                               return d.kind == DetectionKind::kObject ? "object" : "element";
                             })
      .def_readonly("label", &Detection::label)
      .def_property_readonly("affordance",
                             [](const Detection& d) -> std::optional<std::string> {
                               if (!d.affordance) return std::nullopt;
                               return std::string(AffordanceName(*d.affordance));
                             })
      .def_readonly("score", &Detection::score)
      .def_property_readonly(
          "box",
          [](const Detection& d) {
            return py::make_tuple(d.box_px.x_min, d.box_px.y_min, d.box_px.x_max, d.box_px.y_max);
          },
          "x_min, y_min, x_max, y_max in image pixels ([min, max) continuous)")
      .def_property_readonly(
          "mask", [](const Detection& d) { return MaskView(d.mask); },
          "H x W uint8 (non-zero inside), or None")
      .def_property_readonly(
          "feature",
          [](py::object self) { return VectorView(self.cast<const Detection&>().feature, self); })
      .def("__repr__", [](const Detection& d) {
        return "<Detection " + d.label + " " + std::to_string(d.score) + ">";
      });
  py::class_<FrameDetections>(m, "FrameDetections")
      .def_readonly("frame_id", &FrameDetections::frame_id)
      .def_readonly("image_width", &FrameDetections::image_width)
      .def_readonly("image_height", &FrameDetections::image_height)
      .def_readonly("detections", &FrameDetections::detections)
      .def("__len__", [](const FrameDetections& f) { return f.detections.size(); });
  py::class_<detect::DetectionSource, SourcePtr>(m, "DetectionSource",
                                                 "Where the builder gets its 2D detections.")
      .def_property_readonly("name", &detect::DetectionSource::name)
      .def_property_readonly("needs_pixels", &detect::DetectionSource::NeedsPixels)
      .def(
          "detect",
          [](const detect::DetectionSource& s, const Frame& frame, size_t frame_idx) {
            py::gil_scoped_release release;
            return s.Detect(frame, frame_idx);
          },
          py::arg("frame"), py::arg("frame_idx"),
          "Detections of a loaded frame (frame_idx seeds the oracle's noise).");
  m.def(
      "detection_source",
      [](const std::string& detector, const Path& scene, std::optional<std::string> video,
         const Path& detections, const Path& model, const Path& weights, const Path& classes,
         py::handle config, const Strings& overrides) {
        const detect::SourceSpec spec = SpecOf(detector, detections, model, weights, classes);
        detect::SourceContext context;
        context.visit_dir = scene;
        if (!scene.empty()) {
          context.video_id = video.value_or("");
          if (context.video_id.empty()) {
            const auto ids = io::SceneFun3DScene(scene).video_ids();
            if (!ids.empty()) context.video_id = ids.front();
          }
        }
        Config cfg = ConfigFrom(config, overrides);
        auto source = detect::MakeDetectionSource(spec, context, cfg);
        cfg.CheckOverridesConsumed();
        return SourcePtr(std::move(source));
      },
      py::kw_only(), py::arg("detector") = "oracle", py::arg("scene") = std::string(),
      py::arg("video") = py::none(), py::arg("detections") = std::string(),
      py::arg("model") = std::string(), py::arg("weights") = std::string(),
      py::arg("classes") = std::string(), py::arg("config") = py::none(),
      py::arg("overrides") = Strings{},
      "A detection source as fungraph-build --detector oracle|file|dnn makes it. The oracle reads "
      "the ground truth of `scene` (a visit folder) for `video` (default: the first).");
}

struct PyBuildResult {
  SceneGraph graph;
  nlohmann::json report;
};

graph::BuildSettings SettingsOf(Config& config, const std::string& scene_id, int frame_stride,
                                size_t max_frames, size_t chunk_frames) {
  graph::BuildSettings settings;
  settings.scene_id = scene_id;
  settings.frame_stride = frame_stride;
  settings.max_frames = max_frames;
  settings.chunk_frames = chunk_frames;
  settings.segmenter = graph::DepthBoxSegmenter(config.Get(detect::BoxSegmenterOptions::Table()));
  return settings;
}

// Writes <out>/<scene_id>/ as fungraph-build does, with a config_used.json naming Python.
void WriteOutputs(const Path& out, const graph::BuildResult& result, const Config& config,
                  const nlohmann::json& inputs) {
  const Path scene_out = out / result.graph.scene_id;
  graph::ForgetPreviousBuild(scene_out);
  graph::WriteBuildOutputs(scene_out, result, [&] {
    nlohmann::json j = {{"format", "fungraph-config-used"},
                        {"version", 1},
                        {"config_source", config.source()},
                        {"options", config.Used()},
                        {"inputs", inputs},
                        {"command_line", {"python: fungraph.build"}}};
    io::WriteJsonAtomically(scene_out / graph::kConfigUsedName, j);
  });
}

PyBuildResult RunBuild(const io::Sequence& sequence, const detect::DetectionSource& source,
                       Config& config, graph::BuildSettings settings, const Path& out,
                       const nlohmann::json& inputs) {
  const auto options = graph::BuilderOptions::FromConfig(config);
  config.CheckOverridesConsumed();
  py::gil_scoped_release release;
  graph::BuildResult result = graph::BuildSceneGraph(sequence, source, options, settings);
  if (!out.empty()) WriteOutputs(out, result, config, inputs);
  return {std::move(result.graph), graph::BuildReportJson(result.report)};
}

void BindBuilder(py::module_& m) {
  py::class_<PyBuildResult>(m, "BuildResult", "A built graph and the build report.")
      .def_readonly("graph", &PyBuildResult::graph)
      .def_property_readonly(
          "report", [](const PyBuildResult& r) { return JsonToPython(r.report); },
          "build_report.json content: counts per stage, frames, seconds");
  m.def(
      "build_scene_graph",
      [](const std::shared_ptr<io::Sequence>& sequence, const SourcePtr& source, py::handle config,
         const Strings& overrides, const std::string& scene_id, int frame_stride, size_t max_frames,
         size_t chunk_frames, const Path& out) {
        Config cfg = ConfigFrom(config, overrides);
        // Default: the first part of the sequence name ("900001/42445198/hires" -> "900001").
        const std::string name = sequence->name();
        auto settings =
            SettingsOf(cfg, scene_id.empty() ? name.substr(0, name.find('/')) : scene_id,
                       frame_stride, max_frames, chunk_frames);
        const nlohmann::json inputs = {{"sequence", sequence->name()},
                                       {"detector", source->name()},
                                       {"frame_stride", frame_stride},
                                       {"max_frames", max_frames}};
        return RunBuild(*sequence, *source, cfg, std::move(settings), out, inputs);
      },
      py::arg("sequence"), py::arg("source"), py::kw_only(), py::arg("config") = py::none(),
      py::arg("overrides") = Strings{}, py::arg("scene_id") = "", py::arg("frame_stride") = 1,
      py::arg("max_frames") = 0, py::arg("chunk_frames") = 8, py::arg("out") = std::string(),
      "Builds a scene graph from a Sequence and a DetectionSource (config groups of the builder; "
      "out: also write <out>/<scene_id>/ as fungraph-build).");
  m.def(
      "build",
      [](const Path& scene, const Path& rgbd_folder, const std::string& video,
         const std::string& stream, const std::string& detector, const Path& detections,
         const Path& model, const Path& weights, const Path& classes, py::handle config,
         const Strings& overrides, const std::string& scene_id, int frame_stride, size_t max_frames,
         const Path& out) {
        Config cfg = ConfigFrom(config, overrides);
        const auto frame_stream = ParseChoice<io::FrameStream>(stream);
        if (!frame_stream)
          throw Error(ErrorKind::kUsage, {}, "stream must be hires or lowres", stream);
        graph::BuildInput in =
            graph::OpenBuildInput({scene, video, *frame_stream, rgbd_folder, scene_id});
        const detect::SourceSpec spec = SpecOf(detector, detections, model, weights, classes);
        const auto source = detect::MakeDetectionSource(spec, in.context, cfg);
        auto settings = SettingsOf(cfg, in.scene_id, frame_stride, max_frames, 8);
        nlohmann::json inputs = in.description;
        inputs["detector"] = source->name();
        inputs["frame_stride"] = frame_stride;
        inputs["max_frames"] = max_frames;
        return RunBuild(*in.sequence, *source, cfg, std::move(settings), out, inputs);
      },
      py::kw_only(), py::arg("scene") = std::string(), py::arg("rgbd_folder") = std::string(),
      py::arg("video") = "", py::arg("stream") = "hires", py::arg("detector") = "oracle",
      py::arg("detections") = std::string(), py::arg("model") = std::string(),
      py::arg("weights") = std::string(), py::arg("classes") = std::string(),
      py::arg("config") = py::none(), py::arg("overrides") = Strings{}, py::arg("scene_id") = "",
      py::arg("frame_stride") = 1, py::arg("max_frames") = 0, py::arg("out") = std::string(),
      "fungraph-build in one call: a visit folder (scene) or an RGB-D folder, a detector, a "
      "config.");
}

// ---------------------------------------------------------------------------------------------
// The rule grounder.

void BindGrounder(py::module_& m) {
  py::class_<query::GroundingAnswer>(m, "GroundingAnswer")
      .def_readonly("desc_id", &query::GroundingAnswer::desc_id)
      .def_readonly("description", &query::GroundingAnswer::description)
      .def_readonly("node_ids", &query::GroundingAnswer::node_ids)
      .def_readonly("element_ids", &query::GroundingAnswer::element_ids)
      .def_readonly("object_ids", &query::GroundingAnswer::object_ids)
      .def_readonly("confidence", &query::GroundingAnswer::confidence)
      .def_readonly("explanation", &query::GroundingAnswer::explanation)
      .def("__repr__", [](const query::GroundingAnswer& a) {
        std::string ids;
        for (const auto& id : a.node_ids) ids += (ids.empty() ? "" : ",") + id;
        return "<GroundingAnswer " + a.desc_id + " -> [" + ids + "] conf " +
               std::to_string(a.confidence) + ">";
      });
  py::class_<query::CandidateScore>(m, "CandidateScore")
      .def_readonly("element_id", &query::CandidateScore::element_id)
      .def_readonly("affordance", &query::CandidateScore::affordance)
      .def_readonly("object", &query::CandidateScore::object)
      .def_readonly("element", &query::CandidateScore::element)
      .def_readonly("part", &query::CandidateScore::part)
      .def_readonly("attribute", &query::CandidateScore::attribute)
      .def_readonly("reference", &query::CandidateScore::reference)
      .def_readonly("total", &query::CandidateScore::total);
  py::class_<query::TaskQuery>(m, "TaskQuery")
      .def(py::init([](std::string desc_id, std::string description) {
             return query::TaskQuery{std::move(desc_id), std::move(description)};
           }),
           py::arg("desc_id"), py::arg("description"))
      .def_readonly("desc_id", &query::TaskQuery::desc_id)
      .def_readonly("description", &query::TaskQuery::description);
  py::class_<query::RuleGrounder>(
      m, "RuleGrounder", "The deterministic offline grounder of fungraph-query (docs/query.md).")
      .def(
          py::init([](py::handle config, const Strings& overrides) {
            Config cfg = ConfigFrom(config, overrides);
            const auto options = cfg.Get(query::QueryOptions::Table());
            cfg.CheckOverridesConsumed();
            return query::RuleGrounder(options);
          }),
          py::kw_only(), py::arg("config") = py::none(), py::arg("overrides") = Strings{},
          "Options from the config's 'query' group (e.g. overrides=['query.answer_kind=objects']).")
      .def_property_readonly("answer_kind", &query::RuleGrounder::answer_kind)
      .def(
          "ground",
          [](query::RuleGrounder& g, const SceneGraph& graph, const std::string& description,
             const std::string& desc_id) {
            const query::TaskQuery q{desc_id, description};
            query::GroundingAnswer answer = g.Ground(graph, q);
            return answer;
          },
          py::arg("graph"), py::arg("description"), py::arg("desc_id") = "task-1")
      .def(
          "ground_all",
          [](query::RuleGrounder& g, const SceneGraph& graph,
             const std::vector<query::TaskQuery>& queries) {
            py::gil_scoped_release release;
            return query::GroundAll(graph, queries, g).answers;
          },
          py::arg("graph"), py::arg("queries"))
      .def(
          "scores",
          [](const query::RuleGrounder& g, const SceneGraph& graph,
             const std::string& description) {
            return g.Score(graph, query::ParseTask(description));
          },
          py::arg("graph"), py::arg("description"), "Every element's score terms, in node order.");
  m.def(
      "parse_task", [](const std::string& text) { return query::ParseTask(text).Summary(); },
      py::arg("text"), "The rule parser's reading of a task, as one line.");
  m.def("read_task_queries", &query::ReadTaskQueries, py::arg("descriptions_json"),
        py::arg("scene_id"), "The TaskQuery list of a visit in a SceneFun3D descriptions file.");
  m.def(
      "write_grounding",
      [](const Path& path, const std::string& scene_id,
         const std::vector<query::GroundingAnswer>& answers, const std::string& answer_kind) {
        query::GroundingResult result{scene_id, "rules", answers, answer_kind};
        query::WriteGroundingFile(path, result);
      },
      py::arg("path"), py::arg("scene_id"), py::arg("answers"), py::arg("answer_kind") = "elements",
      "Writes answers as fungraph-query does (input of export_submission(grounding=...)).");
}

}  // namespace

void BindJobs(py::module_& m) {
  BindSegmentation(m);
  BindGroundingAndCoco(m);
  BindEvalCommands(m);
  BindDetections(m);
  BindBuilder(m);
  BindGrounder(m);
}

}  // namespace fungraph::python
