#include "fungraph/detect/source.h"

#include "fungraph/core/error.h"
#include "fungraph/dataset/projection.h"
#include "fungraph/dataset/slicing.h"
#include "fungraph/detect/dnn_detector.h"
#include "fungraph/detect/file_source.h"
#include "fungraph/detect/oracle.h"
#include "fungraph/detect/paired_source.h"

namespace fungraph::detect {

namespace {

std::unique_ptr<DetectionSource> MakeOneSource(const std::string& kind,
                                               const std::filesystem::path& detections,
                                               const SourceSpec& spec, const SourceContext& context,
                                               Config& config) {
  if (kind == "file") {
    if (detections.empty())
      throw Error(ErrorKind::kUsage, {}, "a file detector needs its detections file",
                  "--detector file / --object-detector file",
                  "--detections FILE / --object-detections FILE");
    return std::make_unique<FileDetectionSource>(detections);
  }
  if (kind == "oracle") {
    OracleOptions options = config.Get(OracleOptions::Table());
    const auto projection = config.Get(dataset::ProjectionOptions::Table());
    return std::make_unique<OracleDetector>(
        LoadOracleGroundTruth(context.visit_dir, context.video_id), std::move(options), projection);
  }
  if (kind == "dnn") {
    if (spec.model_path.empty() || spec.classes_path.empty())
      throw Error(ErrorKind::kUsage, {}, "--detector dnn needs --model X.cfg|X.onnx and --classes",
                  spec.model_path.string());
    return std::make_unique<DnnDetector>(spec.model_path, spec.weights_path, spec.classes_path,
                                         config.Get(DnnOptions::Table()),
                                         config.Get(dataset::SlicingOptions::Table()));
  }
  throw Error(ErrorKind::kUsage, {}, "unknown detector", kind, "expected oracle, file or dnn");
}

}  // namespace

std::unique_ptr<DetectionSource> MakeDetectionSource(const SourceSpec& spec,
                                                     const SourceContext& context, Config& config) {
  // The pairing is checked before any detector loads, so a wrong flag fails at once.
  if (spec.object_detector.empty() || spec.object_detector == "oracle") {
    if (!spec.object_detections_path.empty())
      throw Error(ErrorKind::kUsage, {},
                  "--object-detections is read only with --object-detector file",
                  spec.object_detections_path.string());
  } else if (spec.object_detector != "file") {
    // A second model's objects come through its detections file: one "dnn" option group and
    // model per run (run the object model with fungraph-build --save-detections, or
    // scripts/detect_gpu.py).
    throw Error(ErrorKind::kUsage, {}, "unknown object detector", spec.object_detector,
                "expected oracle or file (a second model's detections file)");
  }
  if (spec.object_detector == "file" && spec.object_detections_path.empty())
    throw Error(ErrorKind::kUsage, {}, "--object-detector file needs --object-detections FILE");
  if (spec.object_detector == "oracle" && spec.detector == "oracle")
    throw Error(ErrorKind::kUsage, {}, "--object-detector oracle pairs the oracle with itself",
                "oracle", "another --detector, or no --object-detector");
  auto main = MakeOneSource(spec.detector, spec.detections_path, spec, context, config);
  if (spec.object_detector.empty()) return main;
  auto objects =
      MakeOneSource(spec.object_detector, spec.object_detections_path, spec, context, config);
  return std::make_unique<PairedSource>(std::move(main), std::move(objects));
}

}  // namespace fungraph::detect
