#pragma once
// COCO detection JSON exactly as pycocotools and ultralytics read it, and flat detection results.

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fungraph/core/geometry.h"

namespace fungraph::io {

struct CocoImage {
  int64_t id = 0;
  std::string file_name;
  int width = 0, height = 0;
  nlohmann::json extra = nlohmann::json::object();  // other keys, written back unchanged
};

struct CocoAnnotation {
  int64_t id = 0;
  int64_t image_id = 0;
  int64_t category_id = 0;
  double bbox[4] = {0, 0, 0, 0};  // x, y, w, h in pixels
  double area = 0;
  int iscrowd = 0;
  // Polygons ([[x0,y0,x1,y1,...], ...]) or RLE ({"size":[h,w],"counts":...}) as given; may be null.
  nlohmann::json segmentation;
  nlohmann::json extra = nlohmann::json::object();
};

struct CocoCategory {
  int64_t id = 0;
  std::string name;
  std::string supercategory;
};

struct CocoDataset {
  std::vector<CocoImage> images;
  std::vector<CocoAnnotation> annotations;
  std::vector<CocoCategory> categories;
  nlohmann::json info = nlohmann::json::object();
  nlohmann::json extra = nlohmann::json::object();  // other top-level keys (licenses, ...)
};

struct CocoResult {
  int64_t image_id = 0;
  int64_t category_id = 0;
  double bbox[4] = {0, 0, 0, 0};
  double score = 0;
};

CocoDataset ParseCoco(const nlohmann::json& j, const std::string& source);
CocoDataset ReadCoco(const std::filesystem::path& path);
nlohmann::json CocoToJson(const CocoDataset& d);
void WriteCoco(const std::filesystem::path& path, const CocoDataset& d);

std::vector<CocoResult> ParseCocoResults(const nlohmann::json& j, const std::string& source);
std::vector<CocoResult> ReadCocoResults(const std::filesystem::path& path);
nlohmann::json CocoResultsToJson(const std::vector<CocoResult>& results);
void WriteCocoResults(const std::filesystem::path& path, const std::vector<CocoResult>& results);

// COCO compressed RLE (the "counts" string of pycocotools' mask.encode), column-major.
std::string EncodeCocoRle(const std::vector<uint8_t>& mask_row_major, int width, int height);
std::vector<uint8_t> DecodeCocoRle(const std::string& counts, int width, int height,
                                   const std::string& source);
// The run lengths of a COCO compressed RLE string (zeros first, column-major), checked to cover
// width x height exactly; errors as DecodeCocoRle.
std::vector<int64_t> CocoRleRuns(const std::string& counts, int width, int height,
                                 const std::string& source);
// Pixels set by the odd (foreground) runs of `runs`.
int64_t CocoRleArea(const std::vector<int64_t>& runs);
// Writes `on` into the foreground pixels of `runs` in a row-major `width` x `height` buffer
// (the others are left as they are); the cost grows with the foreground, not the image.
void PaintCocoRle(const std::vector<int64_t>& runs, int width, int height, uint8_t on,
                  uint8_t* row_major);

}  // namespace fungraph::io
