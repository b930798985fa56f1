#include "fungraph/io/coco.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "fungraph/core/error.h"
#include "fungraph/core/json_fields.h"
#include "fungraph/core/json_parse.h"
#include "fungraph/io/files.h"

namespace fungraph::io {
namespace fs = std::filesystem;
using nlohmann::json;
namespace {

int64_t IntField(const json& obj, const char* key, const std::string& source,
                 const std::string& where) {
  const json& v = RequireJsonField(obj, key, source, where);
  // pycocotools accepts ids written as 3.0; anything fractional is an error here.
  if (v.is_number_integer()) return v.get<int64_t>();
  if (v.is_number_float() && std::isfinite(v.get<double>()) &&
      v.get<double>() == std::floor(v.get<double>()))
    return static_cast<int64_t>(v.get<double>());
  ThrowBadInput(source, where + ": \"" + key + "\" must be an integer", BriefJson(v));
}

double NumberField(const json& obj, const char* key, const std::string& source,
                   const std::string& where) {
  const json& v = RequireJsonField(obj, key, source, where);
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    ThrowBadInput(source, where + ": \"" + key + "\" must be a finite number", BriefJson(v));
  return v.get<double>();
}

void ReadBbox(const json& obj, double bbox[4], const std::string& source,
              const std::string& where) {
  const json& b = RequireJsonField(obj, "bbox", source, where);
  if (!b.is_array() || b.size() != 4)
    ThrowBadInput(source, where + ": \"bbox\" must be [x, y, w, h]", BriefJson(b));
  for (int i = 0; i < 4; ++i) {
    if (!b[i].is_number() || !std::isfinite(b[i].get<double>()))
      ThrowBadInput(source, where + ": \"bbox\" must hold finite numbers", BriefJson(b));
    bbox[i] = b[i].get<double>();
  }
  if (bbox[2] < 0 || bbox[3] < 0)
    ThrowBadInput(source, where + ": negative bbox width or height", BriefJson(b));
}

json Rest(const json& obj, std::initializer_list<const char*> known) {
  json extra = json::object();
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    bool is_known = false;
    for (const char* k : known) is_known = is_known || it.key() == k;
    if (!is_known) extra[it.key()] = it.value();
  }
  return extra;
}

const json& ArrayField(const json& j, const char* key, const std::string& source) {
  return RequireJsonArray(j, key, source, "COCO file");
}

}  // namespace

CocoDataset ParseCoco(const json& j, const std::string& source) {
  if (!j.is_object()) ThrowBadInput(source, "COCO file must be a JSON object", BriefJson(j));
  CocoDataset d;
  std::set<int64_t> image_ids, category_ids, annotation_ids;
  for (const json& im : ArrayField(j, "images", source)) {
    CocoImage image;
    image.id = IntField(im, "id", source, "image");
    const std::string where = "image " + std::to_string(image.id);
    const json& name = RequireJsonField(im, "file_name", source, where);
    if (!name.is_string())
      ThrowBadInput(source, where + ": \"file_name\" must be a string", BriefJson(name));
    image.file_name = name.get<std::string>();
    image.width = static_cast<int>(IntField(im, "width", source, where));
    image.height = static_cast<int>(IntField(im, "height", source, where));
    if (image.width <= 0 || image.height <= 0)
      ThrowBadInput(source, where + ": width and height must be positive",
                    std::to_string(image.width) + "x" + std::to_string(image.height));
    if (!image_ids.insert(image.id).second)
      ThrowBadInput(source, "duplicate image id", std::to_string(image.id));
    image.extra = Rest(im, {"id", "file_name", "width", "height"});
    d.images.push_back(std::move(image));
  }
  if (const auto it = j.find("categories"); it != j.end()) {
    if (!it->is_array()) ThrowBadInput(source, "\"categories\" must be an array", BriefJson(*it));
    for (const json& c : *it) {
      CocoCategory category;
      category.id = IntField(c, "id", source, "category");
      const std::string where = "category " + std::to_string(category.id);
      const json& name = RequireJsonField(c, "name", source, where);
      if (!name.is_string())
        ThrowBadInput(source, where + ": \"name\" must be a string", BriefJson(name));
      category.name = name.get<std::string>();
      if (const auto s = c.find("supercategory"); s != c.end() && s->is_string())
        category.supercategory = s->get<std::string>();
      if (!category_ids.insert(category.id).second)
        ThrowBadInput(source, "duplicate category id", std::to_string(category.id));
      d.categories.push_back(std::move(category));
    }
  }
  if (const auto it = j.find("annotations"); it != j.end()) {
    if (!it->is_array()) ThrowBadInput(source, "\"annotations\" must be an array", BriefJson(*it));
    for (const json& a : *it) {
      CocoAnnotation annotation;
      annotation.id = IntField(a, "id", source, "annotation");
      const std::string where = "annotation " + std::to_string(annotation.id);
      annotation.image_id = IntField(a, "image_id", source, where);
      annotation.category_id = IntField(a, "category_id", source, where);
      if (!image_ids.count(annotation.image_id))
        ThrowBadInput(source, where + " refers to an unknown image_id",
                      std::to_string(annotation.image_id));
      if (!category_ids.empty() && !category_ids.count(annotation.category_id))
        ThrowBadInput(source, where + " refers to an unknown category_id",
                      std::to_string(annotation.category_id));
      ReadBbox(a, annotation.bbox, source, where);
      // The stored area is kept as given (SAHI's fixture stores the image area there).
      annotation.area = a.contains("area") ? NumberField(a, "area", source, where)
                                           : annotation.bbox[2] * annotation.bbox[3];
      annotation.iscrowd =
          a.contains("iscrowd") ? static_cast<int>(IntField(a, "iscrowd", source, where)) : 0;
      if (const auto s = a.find("segmentation"); s != a.end()) annotation.segmentation = *s;
      if (!annotation_ids.insert(annotation.id).second)
        ThrowBadInput(source, "duplicate annotation id", std::to_string(annotation.id));
      annotation.extra =
          Rest(a, {"id", "image_id", "category_id", "bbox", "area", "iscrowd", "segmentation"});
      d.annotations.push_back(std::move(annotation));
    }
  }
  if (const auto it = j.find("info"); it != j.end()) d.info = *it;
  d.extra = Rest(j, {"images", "annotations", "categories", "info"});
  return d;
}

CocoDataset ReadCoco(const fs::path& path) { return ParseCoco(ReadJsonFile(path), path.string()); }

json CocoToJson(const CocoDataset& d) {
  json images = json::array(), annotations = json::array(), categories = json::array();
  for (const auto& im : d.images) {
    json e = im.extra.is_object() ? im.extra : json::object();
    e["id"] = im.id;
    e["file_name"] = im.file_name;
    e["width"] = im.width;
    e["height"] = im.height;
    images.push_back(std::move(e));
  }
  for (const auto& a : d.annotations) {
    json e = a.extra.is_object() ? a.extra : json::object();
    e["id"] = a.id;
    e["image_id"] = a.image_id;
    e["category_id"] = a.category_id;
    e["bbox"] = {a.bbox[0], a.bbox[1], a.bbox[2], a.bbox[3]};
    e["area"] = a.area;
    e["iscrowd"] = a.iscrowd;
    // pycocotools' annToRLE needs a segmentation; an empty polygon list is its "none".
    e["segmentation"] = a.segmentation.is_null() ? json::array() : a.segmentation;
    annotations.push_back(std::move(e));
  }
  for (const auto& c : d.categories)
    categories.push_back({{"id", c.id}, {"name", c.name}, {"supercategory", c.supercategory}});
  json j = d.extra.is_object() ? d.extra : json::object();
  j["info"] = d.info;
  j["images"] = std::move(images);
  j["annotations"] = std::move(annotations);
  j["categories"] = std::move(categories);
  return j;
}

void WriteCoco(const fs::path& path, const CocoDataset& d) {
  WriteJsonAtomically(path, CocoToJson(d), -1);
}

std::vector<CocoResult> ParseCocoResults(const json& j, const std::string& source) {
  if (!j.is_array())
    ThrowBadInput(source, "COCO results must be a flat JSON list", BriefJson(j),
                  "expected [{\"image_id\", \"category_id\", \"bbox\", \"score\"}, ...]");
  std::vector<CocoResult> results;
  for (size_t i = 0; i < j.size(); ++i) {
    const std::string where = "result #" + std::to_string(i);
    CocoResult r;
    r.image_id = IntField(j[i], "image_id", source, where);
    r.category_id = IntField(j[i], "category_id", source, where);
    ReadBbox(j[i], r.bbox, source, where);
    r.score = NumberField(j[i], "score", source, where);
    results.push_back(r);
  }
  return results;
}

std::vector<CocoResult> ReadCocoResults(const fs::path& path) {
  return ParseCocoResults(ReadJsonFile(path), path.string());
}

json CocoResultsToJson(const std::vector<CocoResult>& results) {
  json list = json::array();
  for (const auto& r : results)
    list.push_back({{"image_id", r.image_id},
                    {"category_id", r.category_id},
                    {"bbox", {r.bbox[0], r.bbox[1], r.bbox[2], r.bbox[3]}},
                    {"score", r.score}});
  return list;
}

void WriteCocoResults(const fs::path& path, const std::vector<CocoResult>& results) {
  WriteJsonAtomically(path, CocoResultsToJson(results), -1);
}

std::string EncodeCocoRle(const std::vector<uint8_t>& mask_row_major, int width, int height) {
  if (width < 0 || height < 0 || mask_row_major.size() != static_cast<size_t>(width) * height)
    throw Error(ErrorKind::kBadInput, "", "mask size does not match width x height",
                std::to_string(mask_row_major.size()) + " vs " + std::to_string(width) + "x" +
                    std::to_string(height));
  // Run lengths in column-major order, starting with a (possibly empty) run of zeros.
  std::vector<int64_t> counts;
  uint8_t current = 0;
  int64_t run = 0;
  for (int x = 0; x < width; ++x)
    for (int y = 0; y < height; ++y) {
      const uint8_t v = mask_row_major[static_cast<size_t>(y) * width + x] ? 1 : 0;
      if (v != current) {
        counts.push_back(run);
        run = 0;
        current = v;
      }
      ++run;
    }
  counts.push_back(run);
  // pycocotools rleToString: deltas against the count two back, 5-bit groups, 0x20 = more.
  std::string s;
  for (size_t i = 0; i < counts.size(); ++i) {
    int64_t x = counts[i];
    if (i > 2) x -= counts[i - 2];
    bool more = true;
    while (more) {
      int64_t c = x & 0x1f;
      x >>= 5;  // arithmetic shift, as in C for the long used by pycocotools
      more = (c & 0x10) ? x != -1 : x != 0;
      if (more) c |= 0x20;
      s.push_back(static_cast<char>(c + 48));
    }
  }
  return s;
}

std::vector<int64_t> CocoRleRuns(const std::string& counts_text, int width, int height,
                                 const std::string& source) {
  if (width < 0 || height < 0)
    ThrowBadInput(source, "negative RLE size",
                  std::to_string(width) + "x" + std::to_string(height));
  std::vector<int64_t> counts;
  size_t p = 0;
  while (p < counts_text.size()) {
    int64_t x = 0;
    int k = 0;
    bool more = true;
    while (more) {
      if (p >= counts_text.size())
        ThrowBadInput(source, "COCO RLE counts string ends inside a number",
                      counts_text.substr(0, 80));
      const int c = static_cast<unsigned char>(counts_text[p]) - 48;
      if (c < 0 || c > 63 || k >= 12)  // 12 groups = 60 bits: more is garbage
        ThrowBadInput(source, "invalid character in COCO RLE counts string",
                      std::string(1, counts_text[p]) + " at position " + std::to_string(p));
      x |= static_cast<int64_t>(c & 0x1f) << (5 * k);
      more = c & 0x20;
      ++p;
      ++k;
      if (!more && (c & 0x10)) x |= -(int64_t{1} << (5 * k));  // sign extension
    }
    if (counts.size() > 2) x += counts[counts.size() - 2];
    if (x < 0) ThrowBadInput(source, "negative run in COCO RLE counts string", std::to_string(x));
    counts.push_back(x);
  }
  const int64_t total = static_cast<int64_t>(width) * height;
  int64_t sum = 0;
  for (int64_t c : counts) sum += c;
  if (sum != total)
    ThrowBadInput(source, "COCO RLE runs do not cover the image",
                  std::to_string(sum) + " pixels for " + std::to_string(width) + "x" +
                      std::to_string(height));
  return counts;
}

int64_t CocoRleArea(const std::vector<int64_t>& runs) {
  int64_t area = 0;
  for (size_t i = 1; i < runs.size(); i += 2) area += runs[i];
  return area;
}

void PaintCocoRle(const std::vector<int64_t>& runs, int width, int height, uint8_t on,
                  uint8_t* row_major) {
  int64_t pos = 0;  // column-major pixel position
  for (size_t i = 0; i < runs.size(); ++i) {
    int64_t left = runs[i];
    if (i % 2 == 0) {  // background: skipped whole
      pos += left;
      continue;
    }
    while (left > 0) {  // foreground: one column piece at a time
      const int64_t x = pos / height, y = pos % height;
      const int64_t n = std::min<int64_t>(left, height - y);
      uint8_t* px = row_major + y * width + x;
      for (int64_t k = 0; k < n; ++k, px += width) *px = on;
      pos += n;
      left -= n;
    }
  }
}

std::vector<uint8_t> DecodeCocoRle(const std::string& counts_text, int width, int height,
                                   const std::string& source) {
  const std::vector<int64_t> runs = CocoRleRuns(counts_text, width, height, source);
  std::vector<uint8_t> mask(static_cast<size_t>(width) * static_cast<size_t>(height), 0);
  PaintCocoRle(runs, width, height, 1, mask.data());
  return mask;
}

}  // namespace fungraph::io
