#pragma once
// A 2D detector run over the images of a COCO dataset, as COCO results (paper Table I:
// fungraph-dataset detect, then fungraph-eval coco). Model classes are matched to the dataset's
// categories by name.

#include <cstdint>
#include <filesystem>
#include <vector>

#include "fungraph/detect/dnn_detector.h"
#include "fungraph/io/coco.h"

namespace fungraph::detect {

struct CocoInferenceResult {
  std::vector<io::CocoResult> results;  // by image (dataset order), then by descending score
  size_t images = 0;
  double detector_ms_per_image = 0;  // mean wall time of DetectRaw per image (decoding excluded)
};

// The category id of each model class (by name). Throws kBadInput naming `gt_source` and the class
// when a model class is not a category of the dataset.
std::vector<int64_t> CategoryIdsOfClasses(const std::vector<std::string>& class_names,
                                          const io::CocoDataset& gt, const std::string& gt_source);

// Runs `detector` on every image of `gt` (files under `images_dir`), in parallel over images.
// Boxes are COCO [x, y, w, h] (dataset::CocoBboxFromBox). The result does not depend on the
// thread count. Throws kMissingInput / kBadInput for unreadable images, kBadInput when an image's
// size differs from its COCO entry.
CocoInferenceResult DetectCocoImages(const DnnDetector& detector, const io::CocoDataset& gt,
                                     const std::string& gt_source,
                                     const std::filesystem::path& images_dir);

}  // namespace fungraph::detect
