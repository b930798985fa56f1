#pragma once
// What makes the oracle cheap per frame, with the same results as projecting every point:
//   PointSetBlocks - each point set (an object's or an annotation's scan indices) regrouped once
//                    into spatial blocks with their world boxes; a frame projects only the blocks
//                    FrameCull does not skip (dataset::ProjectPointSet on each), and sums what
//                    they give: the same result as projecting the whole set.
//   InstanceIndex  - one pass over a frame's instance-id image: per id its pixel count and
//                    bounding rectangle, so a mask is written only inside its rectangle instead of
//                    comparing the whole image once per id.

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <opencv2/core/mat.hpp>
#include <span>
#include <vector>

#include "fungraph/core/scene_types.h"
#include "fungraph/dataset/projection.h"

namespace fungraph::detect {

// What one frame can see, for skipping whole blocks: a block is out of view when its box lies
// entirely behind the camera or outside one side of the frustum, and hidden when every depth
// pixel its box can project onto disagrees with all of the box's depths by more than the depth
// tolerance (the depth image is summarised in tiles of min / max depth for that). Margins far
// above rounding: no point that could pass the depth test is ever skipped.
class FrameCull {
 public:
  FrameCull(const FrameInfo& info, const cv::Mat& depth_m,
            const dataset::ProjectionOptions& options);
  bool Skip(const Eigen::AlignedBox3d& box_world) const;

 private:
  static constexpr int kTilePx = 16;
  struct Tile {
    float min_depth_m, max_depth_m;  // over valid pixels (min > max: none)
    bool any_invalid;
  };
  bool Hidden(const std::array<Eigen::Vector3d, 8>& corners_cam, double margin) const;
  static void AddRowToTiles(const float* row, int width, Tile* tiles);

  Eigen::Matrix3d rotation_;
  Eigen::Vector3d translation_;
  PinholeIntrinsics k_;
  double min_z_ = 0, tolerance_m_ = 0;
  bool enabled_ = false;
  std::array<std::pair<double, double>, 4> planes_;
  double plane_scale_ = 1;
  int tiles_x_ = 0, tiles_y_ = 0;  // 0: no occlusion test (depth of another size)
  std::vector<Tile> tiles_;
};

class PointSetBlocks {
 public:
  // Cubic cells of `cell_m` group a set's points; blocks of a set never mix sets.
  static constexpr double kDefaultCellM = 0.1;

  PointSetBlocks() = default;
  PointSetBlocks(const std::vector<Eigen::Vector3d>& scan_points_world,
                 const std::vector<std::span<const uint32_t>>& sets, double cell_m = kDefaultCellM);

  size_t num_sets() const { return sets_.size(); }

  // The same counts, box, visible fraction and (sorted, distinct) pixels as
  // dataset::ProjectPointSet over the whole set `set_idx`.
  // num_in_front and num_in_image count the points of the blocks not skipped only.
  dataset::PointSetProjection Project(size_t set_idx,
                                      const std::vector<Eigen::Vector3d>& scan_points_world,
                                      const FrameInfo& info, const cv::Mat& depth_m,
                                      const dataset::ProjectionOptions& options,
                                      const FrameCull& cull, bool want_pixels) const;

 private:
  struct Block {
    Eigen::AlignedBox3d box_world;
    uint32_t begin = 0, end = 0;  // into indices_
  };
  struct Set {
    uint32_t first_block = 0, end_block = 0;
    size_t num_points = 0, num_out_of_range = 0;
    // Holds its blocks' boxes: when FrameCull skips it, it would skip each of them (their
    // corners' depths and projections lie inside its own), so one test stands for all.
    Eigen::AlignedBox3d box_world;
  };
  std::vector<uint32_t> indices_;  // in-range indices, block after block
  std::vector<Block> blocks_;
  std::vector<Set> sets_;
};

class InstanceIndex {
 public:
  InstanceIndex() = default;
  explicit InstanceIndex(const cv::Mat& instance_ids);  // CV_16UC1 or empty

  // Pixels of id (0 for id 0, an id absent from the image, or no image).
  size_t Count(uint16_t id) const;
  // CV_8UC1 mask of the image size, 255 where the pixel's id is one of `ids` (0 never is);
  // empty when none of them has a pixel. Equal to the union of (instance_ids == id).
  cv::Mat Mask(std::span<const uint16_t> ids) const;
  // Bounding rectangle of the pixels of `ids` (empty rectangle when none).
  cv::Rect Bounds(std::span<const uint16_t> ids) const;

 private:
  struct Stats {
    size_t count = 0;
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // inclusive
  };
  const Stats* Find(uint16_t id) const;
  cv::Mat ids_;
  std::vector<Stats> stats_;  // by id
};

}  // namespace fungraph::detect
