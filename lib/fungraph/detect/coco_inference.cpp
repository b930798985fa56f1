#include "fungraph/detect/coco_inference.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>

#include "fungraph/core/error.h"
#include "fungraph/core/progress.h"
#include "fungraph/dataset/projection.h"
#include "fungraph/io/image.h"
#include "fungraph/io/safe_paths.h"

namespace fungraph::detect {

std::vector<int64_t> CategoryIdsOfClasses(const std::vector<std::string>& class_names,
                                          const io::CocoDataset& gt, const std::string& gt_source) {
  std::vector<int64_t> ids;
  for (const auto& name : class_names) {
    const auto it = std::find_if(gt.categories.begin(), gt.categories.end(),
                                 [&](const io::CocoCategory& c) { return c.name == name; });
    if (it == gt.categories.end())
      throw Error(ErrorKind::kBadInput, gt_source, "the model has a class the dataset does not",
                  name, "a category of the same name in \"categories\"");
    ids.push_back(it->id);
  }
  return ids;
}

CocoInferenceResult DetectCocoImages(const DnnDetector& detector, const io::CocoDataset& gt,
                                     const std::string& gt_source,
                                     const std::filesystem::path& images_dir) {
  const std::vector<int64_t> category_of =
      CategoryIdsOfClasses(detector.class_names(), gt, gt_source);
  std::vector<std::vector<io::CocoResult>> per_image(gt.images.size());
  std::atomic<int64_t> detector_ns{0};
  Progress progress("images", gt.images.size());
  tbb::parallel_for(size_t{0}, gt.images.size(), [&](size_t i) {
    const io::CocoImage& im = gt.images[i];
    const auto path = io::ResolveListedPath(images_dir, im.file_name, gt_source);
    const cv::Mat bgr = io::ReadColorImage(path);
    if (bgr.cols != im.width || bgr.rows != im.height)
      throw Error(
          ErrorKind::kBadInput, path.string(), "image size differs from the COCO entry",
          std::to_string(bgr.cols) + "x" + std::to_string(bgr.rows),
          std::to_string(im.width) + "x" + std::to_string(im.height) + " (" + gt_source + ")");
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<RawDetection> raw = detector.DetectRaw(bgr);
    detector_ns +=
        std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0)
            .count();
    for (const RawDetection& d : raw) {
      io::CocoResult r;
      r.image_id = im.id;
      r.category_id = category_of[d.class_idx];
      const auto xywh = dataset::CocoBboxFromBox(d.box_px);
      std::copy(xywh.begin(), xywh.end(), r.bbox);
      r.score = d.score;
      per_image[i].push_back(r);
    }
    progress.Advance();
  });
  CocoInferenceResult out;
  out.images = gt.images.size();
  for (auto& v : per_image) out.results.insert(out.results.end(), v.begin(), v.end());
  if (out.images > 0)
    out.detector_ms_per_image = 1e-6 * static_cast<double>(detector_ns.load()) / out.images;
  return out;
}

}  // namespace fungraph::detect
