#include "fungraph/dataset/slicing.h"

#include <algorithm>
#include <cfenv>
#include <cmath>
#include <limits>
#include <map>

#include "fungraph/core/error.h"
#include "fungraph/core/json_parse.h"

namespace fungraph::dataset {

const OptionTable<SlicingOptions>& SlicingOptions::Table() {
  static const OptionTable<SlicingOptions> t(
      "slicing",
      {Opt("slice_width_px", &SlicingOptions::slice_width_px, "px", "slice width",
           InRange(16, 8192)),
       Opt("slice_height_px", &SlicingOptions::slice_height_px, "px", "slice height",
           InRange(16, 8192)),
       Opt("overlap_width_ratio", &SlicingOptions::overlap_width_ratio, "",
           "overlap of neighbouring slices as a fraction of the slice width (int() truncated)",
           InRange(0.0, 0.999)),
       Opt("overlap_height_ratio", &SlicingOptions::overlap_height_ratio, "",
           "overlap of neighbouring slices as a fraction of the slice height", InRange(0.0, 0.999)),
       Opt("min_area_ratio", &SlicingOptions::min_area_ratio, "",
           "keep a cropped annotation when int(area in slice) / int(area) >= this",
           InRange(0.0, 1.0)),
       Opt("ignore_negative_samples", &SlicingOptions::ignore_negative_samples, "",
           "drop slices that hold no annotation"),
       Opt("out_ext", &SlicingOptions::out_ext, "",
           "slice image extension (\".jpg\", \".png\"); empty = the source image's",
           OneOf({"", ".jpg", ".jpeg", ".png"})),
       Opt("jpeg_quality", &SlicingOptions::jpeg_quality, "", "JPEG quality of slice images",
           InRange(1, 100))});
  return t;
}

std::vector<SliceBox> SliceGrid(int image_width, int image_height, int slice_width,
                                int slice_height, double overlap_width_ratio,
                                double overlap_height_ratio) {
  if (image_width <= 0 || image_height <= 0)
    ThrowBadInput({}, "image size must be positive for slicing",
                  std::to_string(image_width) + "x" + std::to_string(image_height));
  if (slice_width <= 0 || slice_height <= 0)
    ThrowConfig("slicing", "slice size must be positive",
                std::to_string(slice_width) + "x" + std::to_string(slice_height));
  for (double r : {overlap_width_ratio, overlap_height_ratio})
    if (!(r >= 0 && r < 1))
      ThrowConfig("slicing", "overlap ratio must be in [0, 1)", std::to_string(r));
  // Python int() truncates toward zero; the ratios are non-negative.
  const int y_overlap = static_cast<int>(overlap_height_ratio * slice_height);
  const int x_overlap = static_cast<int>(overlap_width_ratio * slice_width);
  std::vector<SliceBox> boxes;
  int y_min = 0, y_max = 0;
  while (y_max < image_height) {
    int x_min = 0, x_max = 0;
    y_max = y_min + slice_height;
    while (x_max < image_width) {
      x_max = x_min + slice_width;
      if (y_max > image_height || x_max > image_width) {
        const int xmax = std::min(image_width, x_max);
        const int ymax = std::min(image_height, y_max);
        boxes.push_back(
            {std::max(0, xmax - slice_width), std::max(0, ymax - slice_height), xmax, ymax});
      } else {
        boxes.push_back({x_min, y_min, x_max, y_max});
      }
      x_min = x_max - x_overlap;
    }
    y_min = y_max - y_overlap;
  }
  return boxes;
}

std::vector<SliceBox> SliceGrid(int image_width, int image_height, const SlicingOptions& options) {
  return SliceGrid(image_width, image_height, options.slice_width_px, options.slice_height_px,
                   options.overlap_width_ratio, options.overlap_height_ratio);
}

double PolygonArea(const Polygon2d& polygon) {
  const size_t n = polygon.size();
  if (n < 3) return 0;
  double twice = 0;
  for (size_t i = 0; i < n; ++i) {
    const auto& a = polygon[i];
    const auto& b = polygon[(i + 1) % n];
    twice += a[0] * b[1] - b[0] * a[1];
  }
  return std::abs(twice) * 0.5;
}

namespace {

// One Sutherland-Hodgman pass against the half-plane `inside`, with `cut` the intersection of a
// crossing edge with the boundary.
template <class Inside, class Cut>
Polygon2d ClipPass(const Polygon2d& in, Inside inside, Cut cut) {
  Polygon2d out;
  const size_t n = in.size();
  for (size_t i = 0; i < n; ++i) {
    const auto& cur = in[i];
    const auto& prev = in[(i + n - 1) % n];
    const bool cur_in = inside(cur), prev_in = inside(prev);
    if (cur_in) {
      if (!prev_in) out.push_back(cut(prev, cur));
      out.push_back(cur);
    } else if (prev_in) {
      out.push_back(cut(prev, cur));
    }
  }
  return out;
}

using P = std::array<double, 2>;

P CutX(const P& a, const P& b, double x) {
  const double t = (x - a[0]) / (b[0] - a[0]);
  return {x, a[1] + t * (b[1] - a[1])};
}
P CutY(const P& a, const P& b, double y) {
  const double t = (y - a[1]) / (b[1] - a[1]);
  return {a[0] + t * (b[0] - a[0]), y};
}

}  // namespace

Polygon2d ClipPolygonToRect(const Polygon2d& polygon, double x_min, double y_min, double x_max,
                            double y_max) {
  Polygon2d p = polygon;
  p = ClipPass(
      p, [&](const P& q) { return q[0] >= x_min; },
      [&](const P& a, const P& b) { return CutX(a, b, x_min); });
  p = ClipPass(
      p, [&](const P& q) { return q[0] <= x_max; },
      [&](const P& a, const P& b) { return CutX(a, b, x_max); });
  p = ClipPass(
      p, [&](const P& q) { return q[1] >= y_min; },
      [&](const P& a, const P& b) { return CutY(a, b, y_min); });
  p = ClipPass(
      p, [&](const P& q) { return q[1] <= y_max; },
      [&](const P& a, const P& b) { return CutY(a, b, y_max); });
  Polygon2d out;
  for (const auto& q : p)
    if (out.empty() || out.back() != q) out.push_back(q);
  while (out.size() > 1 && out.back() == out.front()) out.pop_back();
  return out;
}

std::vector<Polygon2d> AnnotationGeometry(const io::CocoAnnotation& a, const std::string& source) {
  const auto& seg = a.segmentation;
  std::vector<Polygon2d> polygons;
  if (seg.is_array() && !seg.empty()) {
    for (const auto& flat : seg) {
      if (!flat.is_array() || flat.size() % 2 != 0 || flat.size() < 6)
        ThrowBadInput(source,
                      "annotation " + std::to_string(a.id) +
                          ": a segmentation polygon must be a flat list of >= 3 (x, y) pairs",
                      BriefJson(flat, 80));
      Polygon2d poly;
      for (size_t i = 0; i < flat.size(); i += 2) {
        if (!flat[i].is_number() || !flat[i + 1].is_number())
          ThrowBadInput(source, "annotation " + std::to_string(a.id) + ": non-numeric coordinate",
                        BriefJson(flat[i]) + ", " + BriefJson(flat[i + 1]));
        poly.push_back({flat[i].get<double>(), flat[i + 1].get<double>()});
      }
      if (poly.size() > 1 && poly.back() == poly.front()) poly.pop_back();  // closing point
      polygons.push_back(std::move(poly));
    }
    return polygons;
  }
  // SAHI builds the box from round()ed bbox values (Python's round: half to even).
  const int saved = std::fegetround();
  std::fesetround(FE_TONEAREST);
  const double x = std::nearbyint(a.bbox[0]), y = std::nearbyint(a.bbox[1]);
  const double w = std::nearbyint(a.bbox[2]), h = std::nearbyint(a.bbox[3]);
  std::fesetround(saved);
  polygons.push_back({{x, y}, {x + w, y}, {x + w, y + h}, {x, y + h}});
  return polygons;
}

namespace {

struct Bounds {
  double x_min = std::numeric_limits<double>::infinity(), y_min = x_min;
  double x_max = -std::numeric_limits<double>::infinity(), y_max = x_max;
  void Add(const Polygon2d& p) {
    for (const auto& q : p) {
      x_min = std::min(x_min, q[0]);
      y_min = std::min(y_min, q[1]);
      x_max = std::max(x_max, q[0]);
      y_max = std::max(y_max, q[1]);
    }
  }
};

double GeometryArea(const std::vector<Polygon2d>& g) {
  double area = 0;
  for (const auto& p : g) area += PolygonArea(p);
  return area;
}

// Python int() of a non-negative float.
int64_t Trunc(double v) { return static_cast<int64_t>(v); }

}  // namespace

bool SliceAnnotation(const std::vector<Polygon2d>& geometry, const io::CocoAnnotation& original,
                     const SliceBox& s, double min_area_ratio, io::CocoAnnotation* out) {
  // Candidate test on the geometry's bounds (SAHI's annotation_inside_slice on CocoAnnotation.json,
  // whose bbox is the shapely bounds), strict on every side.
  Bounds b;
  for (const auto& p : geometry)
    if (PolygonArea(p) != 0) b.Add(p);
  if (!(b.x_min < s[2] && b.y_min < s[3] && b.x_max > s[0] && b.y_max > s[1])) return false;
  const int64_t original_area = Trunc(GeometryArea(geometry));
  if (original_area <= 0) return false;

  std::vector<Polygon2d> pieces;
  for (const auto& p : geometry) {
    Polygon2d clipped = ClipPolygonToRect(p, s[0], s[1], s[2], s[3]);
    if (PolygonArea(clipped) != 0) pieces.push_back(std::move(clipped));
  }
  if (pieces.empty()) return false;
  const int64_t area = Trunc(GeometryArea(pieces));
  if (static_cast<double>(area) / static_cast<double>(original_area) < min_area_ratio) return false;
  if (area <= 0) return false;  // SAHI would emit an empty bbox here; nothing to train on

  Bounds ib;
  for (const auto& p : pieces) ib.Add(p);
  io::CocoAnnotation r;
  r.category_id = original.category_id;
  r.iscrowd = original.iscrowd;
  r.bbox[0] = ib.x_min - s[0];
  r.bbox[1] = ib.y_min - s[1];
  r.bbox[2] = ib.x_max - ib.x_min;
  r.bbox[3] = ib.y_max - ib.y_min;
  r.area = static_cast<double>(area);
  r.segmentation = nlohmann::json::array();
  for (const auto& p : pieces) {
    nlohmann::json flat = nlohmann::json::array();
    for (const auto& q : p) {
      // int() truncates toward zero, also for coordinates left of the origin (none here: the
      // pieces lie inside the slice).
      flat.push_back(static_cast<int64_t>(std::trunc(q[0] - s[0])));
      flat.push_back(static_cast<int64_t>(std::trunc(q[1] - s[1])));
    }
    const size_t n = flat.size();
    if (n >= 4 && flat[0] == flat[n - 2] && flat[1] == flat[n - 1]) {
      flat.erase(n - 1);
      flat.erase(n - 2);
    }
    r.segmentation.push_back(std::move(flat));
  }
  *out = std::move(r);
  return true;
}

SliceResult SliceCoco(const io::CocoDataset& input, const SlicingOptions& options,
                      const std::string& source) {
  SlicingOptions::Table().Validate(options, "slicing options");
  SliceResult result;
  result.coco.categories = input.categories;
  result.coco.info = input.info;
  std::map<int64_t, std::vector<size_t>> by_image;
  for (size_t i = 0; i < input.annotations.size(); ++i)
    by_image[input.annotations[i].image_id].push_back(i);

  int64_t next_image_id = 1, next_annotation_id = 1;
  for (size_t image_idx = 0; image_idx < input.images.size(); ++image_idx) {
    const io::CocoImage& image = input.images[image_idx];
    if (image.width <= 0 || image.height <= 0) {
      result.problems.push_back(source + ": image " + std::to_string(image.id) + " (" +
                                image.file_name + "): no positive width/height; not sliced");
      continue;
    }
    // Geometry once per annotation; a malformed one is reported and skipped, not fatal.
    std::vector<std::pair<size_t, std::vector<Polygon2d>>> geometries;
    if (auto it = by_image.find(image.id); it != by_image.end()) {
      for (size_t a_idx : it->second) {
        const auto& a = input.annotations[a_idx];
        try {
          auto g = AnnotationGeometry(a, source);
          if (Trunc(GeometryArea(g)) <= 0) {
            ++result.num_degenerate;
            result.problems.push_back(source + ": annotation " + std::to_string(a.id) +
                                      ": int(area) is 0; not sliced");
            continue;
          }
          geometries.emplace_back(a_idx, std::move(g));
        } catch (const Error& e) {
          result.problems.push_back(e.what());
        }
      }
    }
    const std::filesystem::path name(image.file_name);
    const std::string stem = name.stem().string();
    const std::string ext = options.out_ext.empty() ? name.extension().string() : options.out_ext;
    for (const SliceBox& box : SliceGrid(image.width, image.height, options)) {
      std::vector<io::CocoAnnotation> sliced;
      for (const auto& [a_idx, g] : geometries) {
        io::CocoAnnotation s;
        if (SliceAnnotation(g, input.annotations[a_idx], box, options.min_area_ratio, &s))
          sliced.push_back(std::move(s));
      }
      if (options.ignore_negative_samples && sliced.empty()) continue;
      io::CocoImage out_image;
      out_image.id = next_image_id++;
      out_image.file_name = stem + "_" + std::to_string(image_idx) + "_" + std::to_string(box[0]) +
                            "_" + std::to_string(box[1]) + "_" + std::to_string(box[2]) + "_" +
                            std::to_string(box[3]) + (ext.empty() ? ".jpg" : ext);
      out_image.width = box[2] - box[0];
      out_image.height = box[3] - box[1];
      for (auto& s : sliced) {
        s.id = next_annotation_id++;
        s.image_id = out_image.id;
        result.coco.annotations.push_back(std::move(s));
      }
      result.slices.push_back({image_idx, box, out_image.file_name});
      result.coco.images.push_back(std::move(out_image));
    }
  }
  return result;
}

}  // namespace fungraph::dataset
