#include "fungraph/detect/dnn_detector.h"

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "fungraph/core/error.h"
#include "fungraph/core/json_parse.h"

namespace fungraph::detect {
namespace fs = std::filesystem;

const OptionTable<DnnOptions>& DnnOptions::Table() {
  using O = DnnOptions;
  static const OptionTable<O> t(
      "dnn",
      {Opt("input_width_px", &O::input_width_px, "px", "network input width", InRange(16, 8192)),
       Opt("input_height_px", &O::input_height_px, "px", "network input height", InRange(16, 8192)),
       Opt("pixel_scale", &O::pixel_scale, "", "factor applied to 8-bit pixel values",
           AllOf({GreaterThan(0.0), InRange(0.0, 1000.0)})),
       Opt("swap_rb", &O::swap_rb, "", "feed RGB (frames are BGR)"),
       Opt("letterbox", &O::letterbox, "", "keep aspect ratio with padding instead of resizing"),
       Opt("output_format", &O::output_format, "", "auto, darknet, yolov5 or yolov8",
           OneOf({"auto", "darknet", "yolov5", "yolov8"})),
       Opt("min_score", &O::min_score, "", "drop candidates below this score before NMS",
           InRange(0.0, 1.0)),
       Opt("nms_iou", &O::nms_iou, "", "NMS IoU threshold", InRange(0.0, 1.0)),
       Opt("class_agnostic_nms", &O::class_agnostic_nms, "", "one NMS over all classes"),
       Opt("element_classes", &O::element_classes, "",
           "model class names reported as functional elements (others are objects); empty: the "
           "classes named like an affordance"),
       Opt("keep_classes", &O::keep_classes, "", "only these class names (empty: all)"),
       Opt("sahi", &O::sahi, "",
           "SAHI-sliced inference on the slicing group's grid, merged with NMS"),
       Opt("sahi_full_frame", &O::sahi_full_frame, "", "with sahi, also run on the whole frame")});
  return t;
}

namespace {

std::vector<uchar> ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in || fs::is_directory(path)) ThrowMissingInput(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::string ShapeText(const cv::Mat& m) {
  std::string s = "[";
  for (int i = 0; i < m.dims; ++i) s += (i ? ", " : "") + std::to_string(m.size[i]);
  return s + "]";
}

}  // namespace

YoloLayout GuessOnnxLayout(const cv::Mat& output, int num_classes, const std::string& source) {
  if (output.dims == 3 && output.size[0] == 1) {
    const int a = output.size[1], b = output.size[2];
    if (b == num_classes + 5 && a != num_classes + 4) return YoloLayout::kYoloV5;
    if (a == num_classes + 4 && b != num_classes + 4) return YoloLayout::kYoloV8;
    if (b == num_classes + 4) return YoloLayout::kYoloV8;
  }
  ThrowBadInput(
      source,
      "model output shape fits no YOLO layout for " + std::to_string(num_classes) + " classes",
      ShapeText(output),
      "expected [1, N, " + std::to_string(num_classes + 5) + "] (YOLOv5), [1, " +
          std::to_string(num_classes + 4) + ", N] or [1, N, " + std::to_string(num_classes + 4) +
          "] (YOLOv8); check --classes");
}

std::vector<RawDetection> DecodeYoloOutput(const cv::Mat& output, YoloLayout layout,
                                           int num_classes, const InputMapping& m, double min_score,
                                           const std::string& source) {
  if (output.type() != CV_32F)
    ThrowBadInput(source, "model output must be float32", "type " + std::to_string(output.type()));
  // View every layout as rows x attributes (attribute j of row i at data[i * rs + j * as]).
  int rows = 0, attrs = 0;
  size_t row_stride = 0, attr_stride = 0;
  const int box_attrs = layout == YoloLayout::kYoloV8 ? 4 : 5;
  if (layout == YoloLayout::kDarknet) {
    const bool two_d = output.dims == 2;
    const bool batch_3d = output.dims == 3 && output.size[0] == 1;
    if (!two_d && !batch_3d)
      ThrowBadInput(source, "Darknet output must be [N, 5 + classes]", ShapeText(output));
    rows = output.size[output.dims - 2];
    attrs = output.size[output.dims - 1];
    row_stride = attrs;
    attr_stride = 1;
  } else {
    if (output.dims != 3 || output.size[0] != 1)
      ThrowBadInput(source, "ONNX YOLO output must be [1, ., .]", ShapeText(output));
    const int a = output.size[1], b = output.size[2];
    if (layout == YoloLayout::kYoloV8 && a == num_classes + 4 && b != num_classes + 4) {
      rows = b;  // transposed: attributes are the slow axis
      attrs = a;
      row_stride = 1;
      attr_stride = b;
    } else {
      rows = a;
      attrs = b;
      row_stride = b;
      attr_stride = 1;
    }
  }
  if (attrs != box_attrs + num_classes)
    ThrowBadInput(source,
                  "model output has " + std::to_string(attrs) +
                      " values per box, which does not fit the number of classes",
                  ShapeText(output),
                  std::to_string(num_classes) + " class names give " +
                      std::to_string(box_attrs + num_classes) + "; check --classes");
  const float* data = output.ptr<float>();
  std::vector<RawDetection> out;
  for (int i = 0; i < rows; ++i) {
    const float* r = data + i * row_stride;
    auto at = [&](int j) { return static_cast<double>(r[j * attr_stride]); };
    int best = -1;
    double best_score = 0;
    for (int c = 0; c < num_classes; ++c) {
      const double s = at(box_attrs + c);
      if (s > best_score) best_score = s, best = c;
    }
    if (layout == YoloLayout::kYoloV5) best_score *= at(4);
    if (best < 0 || !(best_score >= min_score) || best_score <= 0) continue;
    double cx = at(0), cy = at(1), w = at(2), h = at(3);
    if (layout == YoloLayout::kDarknet) {  // normalised to the network input
      cx *= m.input_width, cy *= m.input_height, w *= m.input_width, h *= m.input_height;
    }
    if (!std::isfinite(cx + cy + w + h) || w <= 0 || h <= 0) continue;
    // Input pixel edges -> image pixel edges -> centres-at-integers (-0.5).
    const double x0 = (cx - 0.5 * w - m.pad_x) / m.scale_x + m.offset_x - 0.5;
    const double y0 = (cy - 0.5 * h - m.pad_y) / m.scale_y + m.offset_y - 0.5;
    const double x1 = (cx + 0.5 * w - m.pad_x) / m.scale_x + m.offset_x - 0.5;
    const double y1 = (cy + 0.5 * h - m.pad_y) / m.scale_y + m.offset_y - 0.5;
    out.push_back({{x0, y0, x1, y1}, best, std::min(1.0, best_score)});
  }
  return out;
}

std::vector<RawDetection> NonMaximumSuppression(const std::vector<RawDetection>& candidates,
                                                double iou_threshold, bool class_agnostic) {
  std::set<int> classes;
  for (const auto& c : candidates) classes.insert(class_agnostic ? -1 : c.class_idx);
  std::vector<RawDetection> kept;
  for (int cls : classes) {
    std::vector<cv::Rect2d> boxes;
    std::vector<float> scores;
    std::vector<size_t> source_idx;
    for (size_t i = 0; i < candidates.size(); ++i) {
      const auto& c = candidates[i];
      if (!class_agnostic && c.class_idx != cls) continue;
      boxes.emplace_back(c.box_px.x_min, c.box_px.y_min, c.box_px.width(), c.box_px.height());
      scores.push_back(static_cast<float>(c.score));
      source_idx.push_back(i);
    }
    std::vector<int> keep;
    cv::dnn::NMSBoxes(boxes, scores, 0.0f, static_cast<float>(iou_threshold), keep);
    for (int k : keep) kept.push_back(candidates[source_idx[k]]);
  }
  std::sort(kept.begin(), kept.end(), [](const RawDetection& a, const RawDetection& b) {
    if (a.score != b.score) return a.score > b.score;
    if (a.class_idx != b.class_idx) return a.class_idx < b.class_idx;
    if (a.box_px.x_min != b.box_px.x_min) return a.box_px.x_min < b.box_px.x_min;
    return a.box_px.y_min < b.box_px.y_min;
  });
  return kept;
}

std::vector<std::string> ReadClassNames(const fs::path& path) {
  std::ifstream in(path);
  if (!in || fs::is_directory(path)) ThrowMissingInput(path);
  std::vector<std::string> names;
  std::string line;
  size_t line_no = 0, first_empty = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const auto b = line.find_first_not_of(" \t\r");
    const auto e = line.find_last_not_of(" \t\r");
    const std::string name = b == std::string::npos ? "" : line.substr(b, e - b + 1);
    if (name.empty()) {
      if (first_empty == 0) first_empty = line_no;
      continue;
    }
    if (first_empty != 0)
      ThrowBadInput(path.string() + ":" + std::to_string(first_empty),
                    "empty class name before the last class", name,
                    "class indices would shift; remove the blank line");
    RequireUtf8(name, path.string() + ":" + std::to_string(line_no), "class name");
    names.push_back(name);
  }
  if (names.empty()) ThrowBadInput(path, "no class names", "", "expected one name per line");
  return names;
}

struct DnnDetector::Impl {
  std::vector<uchar> model_bytes, weights_bytes;
  bool darknet = false;
  tbb::enumerable_thread_specific<std::unique_ptr<cv::dnn::Net>> nets;
  std::vector<std::string> out_names;

  cv::dnn::Net Build() const {
    cv::dnn::Net net = darknet ? cv::dnn::readNetFromDarknet(model_bytes, weights_bytes)
                               : cv::dnn::readNetFromONNX(model_bytes);
    net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    return net;
  }
  cv::dnn::Net& Local() {
    auto& slot = nets.local();
    if (!slot) slot = std::make_unique<cv::dnn::Net>(Build());
    return *slot;
  }
};

DnnDetector::DnnDetector(fs::path model, fs::path weights, fs::path classes, DnnOptions options,
                         dataset::SlicingOptions slicing)
    : model_(std::move(model)),
      weights_(std::move(weights)),
      classes_(std::move(classes)),
      options_(std::move(options)),
      slicing_(std::move(slicing)),
      impl_(std::make_unique<Impl>()) {
  const std::string ext = model_.extension().string();
  if (ext == ".cfg")
    impl_->darknet = true;
  else if (ext != ".onnx")
    ThrowBadInput(model_, "unknown model format", ext, "expected X.cfg (Darknet) or X.onnx");
  if (options_.output_format == "darknet" && !impl_->darknet)
    ThrowConfig("dnn.output_format", "darknet output needs a Darknet .cfg model", model_.string());
  class_names_ = ReadClassNames(classes_);
  impl_->model_bytes = ReadBytes(model_);
  if (impl_->darknet) {
    if (weights_.empty())
      ThrowMissingInput(model_.string() + " (weights)", "a Darknet .cfg needs --weights X.weights");
    impl_->weights_bytes = ReadBytes(weights_);
  }
  try {
    impl_->Local() = impl_->Build();
    impl_->out_names = impl_->Local().getUnconnectedOutLayersNames();
  } catch (const cv::Exception& e) {
    ThrowBadInput(impl_->darknet ? weights_ : model_, "OpenCV DNN cannot read the model",
                  model_.filename().string(), e.msg);
  }
  for (const auto& n : options_.element_classes)
    if (std::find(class_names_.begin(), class_names_.end(), n) == class_names_.end())
      ThrowConfig("dnn.element_classes", "names a class the model does not have", n,
                  "classes are in " + classes_.string());
  for (const auto& n : options_.keep_classes)
    if (std::find(class_names_.begin(), class_names_.end(), n) == class_names_.end())
      ThrowConfig("dnn.keep_classes", "names a class the model does not have", n,
                  "classes are in " + classes_.string());
  // Empty element_classes: a model trained on fungraph's datasets names its classes after the
  // affordances, and those are its elements.
  for (const auto& n : class_names_)
    is_element_.push_back(options_.element_classes.empty()
                              ? FindAffordance(n).has_value()
                              : std::find(options_.element_classes.begin(),
                                          options_.element_classes.end(),
                                          n) != options_.element_classes.end());
}

DnnDetector::~DnnDetector() = default;

std::vector<RawDetection> DnnDetector::RunOnce(const cv::Mat& bgr, double offset_x,
                                               double offset_y) const {
  const int in_w = options_.input_width_px, in_h = options_.input_height_px;
  InputMapping m;
  m.input_width = in_w;
  m.input_height = in_h;
  m.offset_x = offset_x;
  m.offset_y = offset_y;
  cv::Mat input;
  if (options_.letterbox) {
    const double r =
        std::min(static_cast<double>(in_w) / bgr.cols, static_cast<double>(in_h) / bgr.rows);
    const int w = std::max(1, static_cast<int>(std::lround(bgr.cols * r)));
    const int h = std::max(1, static_cast<int>(std::lround(bgr.rows * r)));
    cv::Mat resized;
    cv::resize(bgr, resized, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);
    input = cv::Mat(in_h, in_w, CV_8UC3, cv::Scalar(114, 114, 114));
    const int px = (in_w - w) / 2, py = (in_h - h) / 2;
    resized.copyTo(input(cv::Rect(px, py, w, h)));
    m.scale_x = static_cast<double>(w) / bgr.cols;
    m.scale_y = static_cast<double>(h) / bgr.rows;
    m.pad_x = px;
    m.pad_y = py;
  } else {
    input = bgr;
    m.scale_x = static_cast<double>(in_w) / bgr.cols;
    m.scale_y = static_cast<double>(in_h) / bgr.rows;
  }
  const cv::Mat blob = cv::dnn::blobFromImage(input, options_.pixel_scale, cv::Size(in_w, in_h),
                                              cv::Scalar(), options_.swap_rb, /*crop=*/false);
  cv::dnn::Net& net = impl_->Local();
  std::vector<cv::Mat> outputs;
  net.setInput(blob);
  net.forward(outputs, impl_->out_names);
  const int nc = static_cast<int>(class_names_.size());
  std::vector<RawDetection> all;
  for (const cv::Mat& out : outputs) {
    YoloLayout layout = YoloLayout::kDarknet;
    if (options_.output_format == "yolov5")
      layout = YoloLayout::kYoloV5;
    else if (options_.output_format == "yolov8")
      layout = YoloLayout::kYoloV8;
    else if (options_.output_format == "auto" && !impl_->darknet)
      layout = GuessOnnxLayout(out, nc, model_.string());
    auto dets = DecodeYoloOutput(out, layout, nc, m, options_.min_score, model_.string());
    all.insert(all.end(), dets.begin(), dets.end());
  }
  return all;
}

std::vector<RawDetection> DnnDetector::DetectRaw(const cv::Mat& bgr) const {
  if (bgr.empty() || bgr.type() != CV_8UC3)
    ThrowBadInput("", "the DNN detector needs an 8-bit BGR image",
                  "type " + std::to_string(bgr.type()));
  std::vector<RawDetection> candidates;
  if (!options_.sahi || options_.sahi_full_frame) candidates = RunOnce(bgr, 0, 0);
  if (options_.sahi) {
    for (const dataset::SliceBox& b : dataset::SliceGrid(bgr.cols, bgr.rows, slicing_)) {
      const cv::Rect s(b[0], b[1], b[2] - b[0], b[3] - b[1]);
      auto dets = RunOnce(bgr(s), s.x, s.y);
      candidates.insert(candidates.end(), dets.begin(), dets.end());
    }
  }
  if (!options_.keep_classes.empty()) {
    std::erase_if(candidates, [&](const RawDetection& d) {
      return std::find(options_.keep_classes.begin(), options_.keep_classes.end(),
                       class_names_[d.class_idx]) == options_.keep_classes.end();
    });
  }
  // Clip to the image before NMS so that boxes overshooting the border compare fairly.
  for (auto& d : candidates) {
    d.box_px = {std::clamp(d.box_px.x_min, -0.5, bgr.cols - 0.5),
                std::clamp(d.box_px.y_min, -0.5, bgr.rows - 0.5),
                std::clamp(d.box_px.x_max, -0.5, bgr.cols - 0.5),
                std::clamp(d.box_px.y_max, -0.5, bgr.rows - 0.5)};
  }
  std::erase_if(candidates, [](const RawDetection& d) { return d.box_px.empty(); });
  return NonMaximumSuppression(candidates, options_.nms_iou, options_.class_agnostic_nms);
}

FrameDetections DnnDetector::Detect(const Frame& frame, size_t /*frame_idx*/) const {
  if (frame.rgb.empty())
    ThrowBadInput(frame.info.rgb_path, "the DNN detector needs the colour image",
                  frame.info.frame_id);
  FrameDetections out;
  out.frame_id = frame.info.frame_id;
  out.image_width = frame.rgb.cols;
  out.image_height = frame.rgb.rows;
  for (const RawDetection& r : DetectRaw(frame.rgb)) {
    Detection d;
    d.label = class_names_[r.class_idx];
    const bool element = is_element_[r.class_idx];
    d.kind = element ? DetectionKind::kElement : DetectionKind::kObject;
    if (element) d.affordance = FindAffordance(d.label);
    d.score = r.score;
    d.box_px = r.box_px;
    out.detections.push_back(std::move(d));
  }
  return out;
}

}  // namespace fungraph::detect
