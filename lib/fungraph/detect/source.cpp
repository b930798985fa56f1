#include "fungraph/detect/source.h"

#include "fungraph/core/error.h"
#include "fungraph/dataset/projection.h"
#include "fungraph/dataset/slicing.h"
#include "fungraph/detect/dnn_detector.h"
#include "fungraph/detect/file_source.h"
#include "fungraph/detect/oracle.h"

namespace fungraph::detect {

std::unique_ptr<DetectionSource> MakeDetectionSource(const SourceSpec& spec,
                                                     const SourceContext& context, Config& config) {
  if (spec.detector == "file") {
    if (spec.detections_path.empty())
      throw Error(ErrorKind::kUsage, {}, "--detector file needs --detections FILE");
    return std::make_unique<FileDetectionSource>(spec.detections_path);
  }
  if (spec.detector == "oracle") {
    OracleOptions options = config.Get(OracleOptions::Table());
    const auto projection = config.Get(dataset::ProjectionOptions::Table());
    return std::make_unique<OracleDetector>(
        LoadOracleGroundTruth(context.visit_dir, context.video_id), std::move(options), projection);
  }
  if (spec.detector == "dnn") {
    if (spec.model_path.empty() || spec.classes_path.empty())
      throw Error(ErrorKind::kUsage, {}, "--detector dnn needs --model X.cfg|X.onnx and --classes",
                  spec.model_path.string());
    return std::make_unique<DnnDetector>(spec.model_path, spec.weights_path, spec.classes_path,
                                         config.Get(DnnOptions::Table()),
                                         config.Get(dataset::SlicingOptions::Table()));
  }
  throw Error(ErrorKind::kUsage, {}, "unknown detector", spec.detector,
              "expected oracle, file or dnn");
}

}  // namespace fungraph::detect
