#pragma once
// SAHI slicing (set ST of the paper) with SAHI's exact grid and cropping semantics
// (obss/sahi sahi/slicing.py and sahi/utils/shapely.py; FORMATS.md §5, shared/data/SOURCES.md §4):
//
// Grid: y_overlap = int(overlap_height_ratio * slice_height), x_overlap likewise (truncation).
// Rows start at y_min = 0, each row at x_min = 0; box [x_min, y_min, x_min + w, y_min + h]; a box
// crossing the right/bottom edge is clamped and shifted back inside (x_max = min(W, x_max),
// x_min = max(0, x_max - w), same for y); the next box starts at x_max - x_overlap (of the
// unclamped x_max) and a row ends once x_max >= W; rows likewise. Row-major order.
//
// Annotations: the geometry is the segmentation polygons (or the bbox when the segmentation is
// empty, an RLE or absent; SAHI skips RLE too). A candidate's geometry bounds must strictly
// overlap the slice. The intersection with the slice rectangle is computed exactly (each polygon
// clipped against the rectangle, Sutherland-Hodgman, area by the shoelace formula: the same area
// as shapely for any simple polygon). area = int(intersection area), original = int(original area)
// (SAHI never reads the stored "area": terrain1's stored area is the image's), kept iff
// area / original >= min_area_ratio. bbox = intersection bounds minus the slice origin, as floats;
// segmentation = clipped vertices minus the origin, int()-truncated (toward zero, like Python),
// closing duplicate removed.
// Known difference: for non-convex polygons whose intersection with the slice splits into several
// pieces, shapely returns several polygons while Sutherland-Hodgman returns one polygon joined by
// zero-area bridges along the slice border (same area and bbox). The starting vertex of each
// output polygon may differ from GEOS's (same vertex cycle).
//
// Output numbering follows slice_coco: images 1, 2, ... in slice order (over input images in file
// order), skipping slices without annotations only with ignore_negative_samples; annotations
// 1, 2, ... globally. Slice file names: <stem>_<image_index>_<x_min>_<y_min>_<x_max>_<y_max><ext>,
// image_index = 0-based position of the source image in the input's image list.

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "fungraph/core/options.h"
#include "fungraph/io/coco.h"

namespace fungraph::dataset {

struct SlicingOptions {
  int slice_width_px = 640;  // paper: 640 (SAHI's slice_coco default 512)
  int slice_height_px = 640;
  double overlap_width_ratio = 0.2;  // paper: 0.2
  double overlap_height_ratio = 0.2;
  double min_area_ratio = 0.6;           // paper: 0.6 (SAHI's default 0.1)
  bool ignore_negative_samples = false;  // drop slices with no annotation (SAHI's flag)
  std::string out_ext;                   // slice image extension, "" = the source's (".jpg")
  int jpeg_quality = 95;                 // for JPEG slices

  static const OptionTable<SlicingOptions>& Table();  // group "slicing"
};

using SliceBox = std::array<int, 4>;  // x_min, y_min, x_max, y_max (px, integer grid)

// SAHI's get_slice_bboxes: the one slice grid, used for the training set (SliceCoco) and for
// the DNN detector's sliced inference. Throws a kConfig Error for non-positive sizes or ratios
// outside [0, 1), a kBadInput Error for a non-positive image size.
std::vector<SliceBox> SliceGrid(int image_width, int image_height, int slice_width,
                                int slice_height, double overlap_width_ratio,
                                double overlap_height_ratio);
// The grid of options' slice size and overlaps.
std::vector<SliceBox> SliceGrid(int image_width, int image_height, const SlicingOptions& options);

// A polygon as (x, y) vertices without the closing point.
using Polygon2d = std::vector<std::array<double, 2>>;

// |shoelace area|.
double PolygonArea(const Polygon2d& polygon);
// Polygon clipped to the rectangle [x_min, x_max] x [y_min, y_max] (Sutherland-Hodgman),
// consecutive duplicate vertices removed.
Polygon2d ClipPolygonToRect(const Polygon2d& polygon, double x_min, double y_min, double x_max,
                            double y_max);

// The geometry SAHI slices for one COCO annotation: its polygons (COCO flat lists), or its bbox
// as a rectangle when the segmentation is not a non-empty polygon list. Throws a kBadInput Error
// naming `source` and the annotation id for polygons with an odd number of coordinates or fewer
// than three points.
std::vector<Polygon2d> AnnotationGeometry(const io::CocoAnnotation& a, const std::string& source);

// Sliced copy of one annotation, or false when it is not a candidate or is below min_area_ratio.
// The result's id and image_id are left 0 (numbered by SliceCoco).
bool SliceAnnotation(const std::vector<Polygon2d>& geometry, const io::CocoAnnotation& original,
                     const SliceBox& slice, double min_area_ratio, io::CocoAnnotation* out);

struct SlicedImage {
  size_t source_image_idx = 0;  // position in the input's images
  SliceBox box{};
  std::string file_name;  // output slice file name
};

struct SliceResult {
  io::CocoDataset coco;               // sliced images (with ids) and annotations
  std::vector<SlicedImage> slices;    // one per coco.images entry, same order
  size_t num_degenerate = 0;          // annotations with int(area) == 0 (SAHI would divide by 0)
  std::vector<std::string> problems;  // "<file>: annotation <id>: ..." for each skipped one
};

// Slices every image of `input` (sizes from its width/height). Pure: no file is read.
SliceResult SliceCoco(const io::CocoDataset& input, const SlicingOptions& options,
                      const std::string& source);

}  // namespace fungraph::dataset
