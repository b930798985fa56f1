// File side of the oracle: reads the ground truth once (kept apart from the algorithms in
// oracle.cpp).
#include <algorithm>
#include <filesystem>
#include <map>
#include <optional>

#include "fungraph/core/error.h"
#include "fungraph/detect/oracle.h"
#include "fungraph/io/image.h"
#include "fungraph/io/scenefun3d_scene.h"
#include "fungraph/io/synthetic_gt.h"

namespace fungraph::detect {
namespace fs = std::filesystem;

cv::Mat ReadInstanceImage(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return {};
  const cv::Mat img = io::ReadImageUnchanged(path);  // kBadInput when undecodable
  if (img.type() != CV_16UC1)
    ThrowBadInput(path, "instance-id image must be a 16-bit single-channel PNG",
                  "type " + std::to_string(img.type()));
  return img;
}

OracleGroundTruth LoadOracleGroundTruth(const fs::path& visit_dir, const std::string& video_id) {
  if (visit_dir.empty())
    ThrowConfig("--detector oracle", "the oracle detector needs a SceneFun3D-layout scene",
                "(no --scene)", "use --detector file or dnn for plain RGB-D folders");
  const io::SceneFun3DScene scene(visit_dir);
  OracleGroundTruth gt;
  gt.source = visit_dir.string();
  gt.visit_dir = visit_dir;
  gt.video_id = video_id;
  // The synthetic truth's JSON is parsed before the scan is read, so that its document and the
  // scan's points are never in memory together (the peak of loading).
  std::optional<io::SyntheticGroundTruth> synthetic;
  if (io::HasSyntheticGroundTruth(visit_dir)) synthetic = io::ReadSyntheticGroundTruth(visit_dir);
  gt.scan_points_world = scene.ReadLaserScan().positions;
  if (fs::exists(scene.annotations_path()))
    gt.annotations = scene.ReadAnnotations(gt.scan_points_world.size());
  gt.element_instance_ids.assign(gt.annotations.annotations.size(), 0);

  if (synthetic) {
    io::SyntheticGroundTruth& sgt = *synthetic;
    // Instance ids: 1 + position in "objects first, then elements" order (io/synthetic_gt.h).
    for (size_t i = 0; i < sgt.objects.size(); ++i) {
      auto& o = sgt.objects[i];
      for (uint32_t idx : o.scan_indices)
        if (idx >= gt.scan_points_world.size())
          ThrowBadInput(
              io::SyntheticGroundTruthPath(visit_dir),
              "object " + o.object_id + " indexes a vertex beyond the scan", std::to_string(idx),
              "the scan has " + std::to_string(gt.scan_points_world.size()) + " vertices");
      gt.scan_objects.push_back(
          {o.label, std::move(o.scan_indices), static_cast<uint16_t>(1 + i), {}});
    }
    std::map<std::string, size_t> annotation_idx, object_idx;
    for (size_t i = 0; i < gt.annotations.annotations.size(); ++i)
      annotation_idx[gt.annotations.annotations[i].annot_id] = i;
    for (size_t i = 0; i < sgt.objects.size(); ++i) object_idx[sgt.objects[i].object_id] = i;
    for (size_t e = 0; e < sgt.elements.size(); ++e) {
      const auto it = annotation_idx.find(sgt.elements[e].annot_id);
      if (it == annotation_idx.end()) continue;
      const auto element_instance = static_cast<uint16_t>(1 + sgt.objects.size() + e);
      gt.element_instance_ids[it->second] = element_instance;
      const auto parent = object_idx.find(sgt.elements[e].parent_object_id);
      if (parent == object_idx.end()) continue;
      auto& obj = gt.scan_objects[parent->second];
      const auto& part = gt.annotations.annotations[it->second].indices;
      obj.scan_indices.insert(obj.scan_indices.end(), part.begin(), part.end());
      obj.part_instance_ids.push_back(element_instance);
    }
    for (auto& obj : gt.scan_objects) {  // a vertex may be both (shared annotations)
      std::sort(obj.scan_indices.begin(), obj.scan_indices.end());
      obj.scan_indices.erase(std::unique(obj.scan_indices.begin(), obj.scan_indices.end()),
                             obj.scan_indices.end());
    }
    const fs::path instances_dir = visit_dir / "synthetic_gt" / video_id / "instances";
    std::error_code ec;
    gt.has_instance_images = !video_id.empty() && fs::is_directory(instances_dir, ec);
  } else if (!video_id.empty()) {
    const fs::path boxes = visit_dir / video_id / (video_id + "_3dod_annotation.json");
    std::error_code ec;
    if (fs::exists(boxes, ec)) gt.box_objects = scene.ReadObjectBoxes(video_id);
  }
  return gt;
}

}  // namespace fungraph::detect
