#include "fungraph/detect/detections_io.h"

#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <opencv2/core.hpp>
#include <set>
#include <sstream>

#include "fungraph/core/error.h"
#include "fungraph/core/json_fields.h"
#include "fungraph/core/json_parse.h"
#include "fungraph/core/recycled_image.h"
#include "fungraph/io/coco.h"
#include "fungraph/io/files.h"

namespace fungraph::detect {
namespace {

using nlohmann::json;

[[noreturn]] void Bad(const std::string& where, const std::string& what, const json& value,
                      const std::string& hint = {}) {
  ThrowBadInput(where, what, value.is_string() ? value.get<std::string>() : BriefJson(value), hint);
}

double FiniteNumber(const json& v, const std::string& where, const std::string& what) {
  if (!v.is_number()) Bad(where, what + " must be a number", v);
  const double d = v.get<double>();
  if (!std::isfinite(d)) Bad(where, what + " must be finite", v);
  return d;
}

int PositiveInt(const json& v, const std::string& where, const std::string& what) {
  if (!v.is_number_integer() || v.get<int64_t>() <= 0 || v.get<int64_t>() > (1 << 20))
    Bad(where, what + " must be a positive integer", v);
  return static_cast<int>(v.get<int64_t>());
}

DetectionKind KindFromJson(const json& d, const std::string& where) {
  const json& kind = RequireJsonField(d, "kind", where, "");
  if (kind == "object") return DetectionKind::kObject;
  if (kind == "element") return DetectionKind::kElement;
  Bad(where, "unknown detection kind", kind, "expected \"object\" or \"element\"");
}

// "label", and "affordance" when given; an element without one takes the affordance its label
// names ("hook_pull" as label means that affordance).
void LabelFromJson(const json& d, const std::string& where, Detection& out) {
  const json& label = RequireJsonField(d, "label", where, "");
  if (!label.is_string() || label.get<std::string>().empty())
    Bad(where, "label must be a non-empty string", label);
  out.label = label.get<std::string>();
  if (d.contains("affordance") && !d.at("affordance").is_null()) {
    const json& a = d.at("affordance");
    if (!a.is_string()) Bad(where, "affordance must be a string", a);
    out.affordance = ParseAffordance(a.get<std::string>(), where);
  } else if (out.kind == DetectionKind::kElement) {
    out.affordance = FindAffordance(out.label);
  }
}

// "box" [x_min, y_min, x_max, y_max] in pixel edges, checked against the image.
std::array<double, 4> FileBoxFromJson(const json& d, int width, int height,
                                      const std::string& where) {
  const json& box = RequireJsonField(d, "box", where, "");
  if (!box.is_array() || box.size() != 4)
    Bad(where, "box must be [x_min, y_min, x_max, y_max]", box);
  std::array<double, 4> b;
  for (int i = 0; i < 4; ++i) b[i] = FiniteNumber(box[i], where, "box coordinate");
  if (!(b[0] < b[2]) || !(b[1] < b[3]))
    Bad(where, "box must have x_min < x_max and y_min < y_max", box);
  // A detector's boxes may overshoot by rounding; anything beyond a hundredth of a pixel is wrong.
  constexpr double kTolerancePx = 0.01;
  if (b[0] < -kTolerancePx || b[1] < -kTolerancePx || b[2] > width + kTolerancePx ||
      b[3] > height + kTolerancePx)
    Bad(where, "box lies outside the image", box,
        "expected inside [0, " + std::to_string(width) + "] x [0, " + std::to_string(height) + "]");
  return b;
}

// The in-memory box (pixel centres at integers). File boxes use pixel edges (pixel c covers
// [c, c + 1), as COCO and ultralytics); in memory pixel centres sit at integers
// (docs/conventions.md): shift by -0.5. "box_px" (optional, written by fungraph when box - 0.5
// does not give the in-memory box back exactly in binary floating point) is the exact in-memory
// box; it must agree with "box".
Box2d MemoryBoxFromJson(const json& d, const std::array<double, 4>& b, int width, int height,
                        const std::string& where) {
  if (!d.contains("box_px") || d.at("box_px").is_null())
    return {std::max(0.0, b[0]) - 0.5, std::max(0.0, b[1]) - 0.5,
            std::min<double>(width, b[2]) - 0.5, std::min<double>(height, b[3]) - 0.5};
  const json& exact = d.at("box_px");
  if (!exact.is_array() || exact.size() != 4)
    Bad(where, "box_px must be [x_min, y_min, x_max, y_max]", exact);
  double e[4];
  for (int i = 0; i < 4; ++i) {
    e[i] = FiniteNumber(exact[i], where, "box_px coordinate");
    if (!(std::abs(e[i] + 0.5 - b[i]) <= 1e-6))
      Bad(where, "box_px must equal box - 0.5", exact, "box is " + BriefJson(d.at("box")));
  }
  return {std::max(-0.5, e[0]), std::max(-0.5, e[1]), std::min(width - 0.5, e[2]),
          std::min(height - 0.5, e[3])};
}

// "mask" {"size": [h, w], "counts": COCO RLE}, checked (image size, not empty) even when the
// masks are not decoded; an empty Mat without "mask" or when `decode` is false.
cv::Mat MaskFromJson(const json& d, int width, int height, const std::string& where, bool decode) {
  if (!d.contains("mask") || d.at("mask").is_null()) return {};
  const json& m = d.at("mask");
  if (!m.is_object() || !m.contains("size") || !m.contains("counts") || !m.at("counts").is_string())
    Bad(where, "mask must be {\"size\": [h, w], \"counts\": \"<COCO RLE>\"}", m);
  const json& size = m.at("size");
  if (!size.is_array() || size.size() != 2 || size[0] != height || size[1] != width)
    Bad(where, "mask size must be the image size [h, w]", size,
        "expected [" + std::to_string(height) + ", " + std::to_string(width) + "]");
  const std::vector<int64_t> runs =
      io::CocoRleRuns(m.at("counts").get_ref<const std::string&>(), width, height, where);
  if (io::CocoRleArea(runs) == 0)
    Bad(where, "mask is empty (covers no pixel)", m.at("counts"),
        "omit \"mask\" for a box-only detection");
  if (!decode) return {};
  cv::Mat mask = RecycledZeroImage(height, width, CV_8UC1);  // no page faults per mask
  io::PaintCocoRle(runs, width, height, 255, mask.data);
  return mask;
}

// "feature" (optional): the detection's embedding.
std::vector<float> FeatureFromJson(const json& d, const std::string& where) {
  std::vector<float> feature;
  if (!d.contains("feature") || d.at("feature").is_null()) return feature;
  const json& f = d.at("feature");
  if (!f.is_array()) Bad(where, "feature must be an array of numbers", f);
  feature.reserve(f.size());
  for (const json& v : f)
    feature.push_back(static_cast<float>(FiniteNumber(v, where, "feature value")));
  return feature;
}

// One detection of a frame. Fields are checked in a fixed order (kind, label, affordance, score,
// box, box_px, mask, feature): the first problem of a detection is the one reported.
Detection DetectionFromJson(const json& d, int width, int height, const std::string& where,
                            bool decode_masks) {
  if (!d.is_object()) Bad(where, "a detection must be a JSON object", d);
  Detection out;
  out.kind = KindFromJson(d, where);
  LabelFromJson(d, where, out);
  out.score = FiniteNumber(RequireJsonField(d, "score", where, ""), where, "score");
  if (out.score < 0 || out.score > 1) Bad(where, "score must be in [0, 1]", d.at("score"));
  const std::array<double, 4> file_box = FileBoxFromJson(d, width, height, where);
  out.box_px = MemoryBoxFromJson(d, file_box, width, height, where);
  out.mask = MaskFromJson(d, width, height, where, decode_masks);
  out.feature = FeatureFromJson(d, where);
  return out;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

}  // namespace

std::string DetectionKindName(DetectionKind kind) {
  return kind == DetectionKind::kObject ? "object" : "element";
}

FrameDetections FrameFromJson(const json& j, const std::string& where, bool decode_masks) {
  if (!j.is_object()) Bad(where, "a frame line must be a JSON object", j);
  FrameDetections out;
  const json& id = RequireJsonField(j, "frame_id", where, "");
  if (!id.is_string() || id.get<std::string>().empty())
    Bad(where, "frame_id must be a non-empty string", id);
  out.frame_id = id.get<std::string>();
  out.image_width =
      PositiveInt(RequireJsonField(j, "image_width", where, ""), where, "image_width");
  out.image_height =
      PositiveInt(RequireJsonField(j, "image_height", where, ""), where, "image_height");
  const json& dets = RequireJsonField(j, "detections", where, "");
  if (!dets.is_array()) Bad(where, "detections must be an array", dets);
  out.detections.reserve(dets.size());
  for (size_t i = 0; i < dets.size(); ++i)
    out.detections.push_back(DetectionFromJson(
        dets[i], out.image_width, out.image_height,
        where + " (frame " + out.frame_id + ", detection " + std::to_string(i) + ")",
        decode_masks));
  return out;
}

json FrameToJson(const FrameDetections& frame, const std::string& where) {
  json dets = json::array();
  for (const Detection& d : frame.detections) {
    const double mem[4] = {d.box_px.x_min, d.box_px.y_min, d.box_px.x_max, d.box_px.y_max};
    double edges[4];
    bool exact = true;
    for (int i = 0; i < 4; ++i) {
      edges[i] = mem[i] + 0.5;
      exact = exact && SameBits(edges[i] - 0.5, mem[i]);
    }
    json o = {{"kind", DetectionKindName(d.kind)},
              {"label", d.label},
              {"score", d.score},
              {"box", {edges[0], edges[1], edges[2], edges[3]}}};
    // The reader computes box - 0.5, which is not always the in-memory value in binary floating
    // point (0.1 + 0.5 - 0.5 != 0.1): then the exact box goes along, so a file replays exactly.
    if (!exact) o["box_px"] = {mem[0], mem[1], mem[2], mem[3]};
    if (d.affordance) o["affordance"] = std::string(AffordanceName(*d.affordance));
    if (!d.mask.empty()) {
      if (d.mask.type() != CV_8UC1 || d.mask.cols != frame.image_width ||
          d.mask.rows != frame.image_height)
        ThrowBadInput(where, "mask must be CV_8UC1 of the image size for frame " + frame.frame_id,
                      std::to_string(d.mask.cols) + "x" + std::to_string(d.mask.rows));
      std::vector<uint8_t> pixels(static_cast<size_t>(d.mask.total()));
      const cv::Mat m = d.mask.isContinuous() ? d.mask : d.mask.clone();
      for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = m.data[i] ? 1 : 0;
      o["mask"] = {{"size", {frame.image_height, frame.image_width}},
                   {"counts", io::EncodeCocoRle(pixels, frame.image_width, frame.image_height)}};
    }
    if (!d.feature.empty()) o["feature"] = d.feature;
    dets.push_back(std::move(o));
  }
  return {{"frame_id", frame.frame_id},
          {"image_width", frame.image_width},
          {"image_height", frame.image_height},
          {"detections", std::move(dets)}};
}

DetectionsHeader HeaderFromJson(const json& j, const std::string& where) {
  if (!j.is_object()) Bad(where, "the first line must be the header object", j);
  if (!j.contains("format") || j.at("format") != kDetectionsFormat)
    Bad(where, "not a fungraph detections file: header \"format\" must be \"fungraph-detections\"",
        j.contains("format") ? j.at("format") : json("(none)"));
  const json& version = RequireJsonField(j, "version", where, "");
  if (!version.is_number_integer() || version.get<int64_t>() != kDetectionsVersion)
    Bad(where, "unsupported detections format version", version,
        "this fungraph reads version " + std::to_string(kDetectionsVersion));
  DetectionsHeader h;
  for (const auto& [key, value] : j.items()) {
    if (key == "format" || key == "version") continue;
    if (key == "producer") {
      if (!value.is_string()) Bad(where, "producer must be a string", value);
      h.producer = value.get<std::string>();
    } else {
      h.extra[key] = value;
    }
  }
  return h;
}

json HeaderToJson(const DetectionsHeader& header) {
  json j = header.extra.is_object() ? header.extra : json::object();
  j["format"] = kDetectionsFormat;
  j["version"] = kDetectionsVersion;
  j["producer"] = header.producer;
  return j;
}

DetectionsFile ParseDetections(std::istream& in, const std::string& source) {
  DetectionsFile out;
  std::string line;
  size_t line_no = 0;
  bool have_header = false;
  std::set<std::string> seen;
  size_t feature_dim = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;  // blank lines
    const std::string where = source + ":" + std::to_string(line_no);
    const json j = ParseJsonText(line, where);
    if (!have_header) {
      out.header = HeaderFromJson(j, where);
      have_header = true;
      continue;
    }
    FrameDetections frame = FrameFromJson(j, where);
    if (!seen.insert(frame.frame_id).second)
      ThrowBadInput(where, "duplicate frame_id", frame.frame_id);
    for (const Detection& d : frame.detections) {
      if (d.feature.empty()) continue;
      if (feature_dim == 0) feature_dim = d.feature.size();
      if (d.feature.size() != feature_dim)
        ThrowBadInput(where, "feature length differs from earlier detections",
                      std::to_string(d.feature.size()), "expected " + std::to_string(feature_dim));
    }
    out.frames.push_back(std::move(frame));
  }
  if (!have_header)
    ThrowBadInput(source, "empty detections file: no header line", "",
                  "expected {\"format\": \"fungraph-detections\", \"version\": 1}");
  return out;
}

DetectionsFile ReadDetectionsFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in || std::filesystem::is_directory(path)) ThrowMissingInput(path);
  return ParseDetections(in, path.string());
}

void WriteDetectionsFile(const std::filesystem::path& path, const DetectionsFile& file) {
  // Serialise first so that a bad mask throws before anything is written.
  std::string text = DumpJson(HeaderToJson(file.header)) + "\n";
  for (const FrameDetections& f : file.frames)
    text += DumpJson(FrameToJson(f, path.string())) + "\n";
  io::WriteTextAtomically(path, text);
}

}  // namespace fungraph::detect
