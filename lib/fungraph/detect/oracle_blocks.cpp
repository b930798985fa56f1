#include "fungraph/detect/oracle_blocks.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace fungraph::detect {
namespace {

struct CellPoint {
  std::array<int64_t, 3> cell;
  uint32_t index;
  bool operator<(const CellPoint& o) const {
    return cell != o.cell ? cell < o.cell : index < o.index;
  }
};

// The end of the run of row[start]'s value that starts at `start`; 8 pixels at a time with SSE2
// (instance images are piecewise constant, with runs of hundreds of pixels).
int EndOfRun(const uint16_t* row, int start, int n) {
  const uint16_t id = row[start];
  int c = start + 1;
#if defined(__SSE2__)
  const __m128i v = _mm_set1_epi16(static_cast<short>(id));
  for (; c + 8 <= n; c += 8) {
    const int same = _mm_movemask_epi8(
        _mm_cmpeq_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(row + c)), v));
    if (same != 0xFFFF) return c + std::countr_one(static_cast<unsigned>(same)) / 2;
  }
#endif
  while (c < n && row[c] == id) ++c;
  return c;
}

// out[c] = 255 where in[c] is one of `ids`, else 0; 16 pixels at a time with SSE2.
void MaskRowOfIds(const uint16_t* in, int n, std::span<const uint16_t> ids, uint8_t* out) {
  int c = 0;
#if defined(__SSE2__)
  for (; c + 16 <= n; c += 16) {
    const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(in + c));
    const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(in + c + 8));
    __m128i hit_a = _mm_setzero_si128(), hit_b = _mm_setzero_si128();
    for (const uint16_t id : ids) {
      const __m128i v = _mm_set1_epi16(static_cast<short>(id));
      hit_a = _mm_or_si128(hit_a, _mm_cmpeq_epi16(a, v));
      hit_b = _mm_or_si128(hit_b, _mm_cmpeq_epi16(b, v));
    }
    // 0xFFFF -> 0xFF and 0 -> 0 under signed saturation.
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + c), _mm_packs_epi16(hit_a, hit_b));
  }
#endif
  for (; c < n; ++c)
    out[c] = std::find(ids.begin(), ids.end(), in[c]) != ids.end() ? uint8_t{255} : uint8_t{0};
}

}  // namespace

// Half-spaces of the camera frame outside which no point can be seen: behind z = min_depth_m and
// beyond each image edge (u >= -0.5 <=> fx x + (cx + 0.5) z >= 0 for z > 0, and so on). The
// planes are linear, so a box's corners bound every point of it.
FrameCull::FrameCull(const FrameInfo& info, const cv::Mat& depth_m,
                     const dataset::ProjectionOptions& options)
    : k_(info.intrinsics) {
  const Eigen::Isometry3d cam_from_world = info.world_from_cam.inverse();
  rotation_ = cam_from_world.linear();
  translation_ = cam_from_world.translation();
  min_z_ = options.min_depth_m;
  tolerance_m_ = options.depth_tolerance_m;
  enabled_ = k_.fx > 0 && k_.fy > 0 && k_.width > 0 && k_.height > 0 && std::isfinite(k_.cx) &&
             std::isfinite(k_.cy);
  // Each plane as (a, b): the point is on the image's side while a * (x or y) + b * z >= 0.
  planes_ = {{{k_.fx, k_.cx + 0.5},
              {-k_.fx, -(k_.cx - k_.width + 0.5)},
              {k_.fy, k_.cy + 0.5},
              {-k_.fy, -(k_.cy - k_.height + 0.5)}}};
  plane_scale_ = k_.fx + k_.fy + std::abs(k_.cx) + std::abs(k_.cy) + k_.width + k_.height + 1;
  // Occlusion tiles only where a projected pixel reads its own depth pixel (the same size) and
  // a pixel that cannot be checked is not visible.
  if (!enabled_ || depth_m.type() != CV_32FC1 || depth_m.cols != k_.width ||
      depth_m.rows != k_.height || options.invalid_depth_is_visible)
    return;
  tiles_x_ = (k_.width + kTilePx - 1) / kTilePx;
  tiles_y_ = (k_.height + kTilePx - 1) / kTilePx;
  tiles_.assign(
      static_cast<size_t>(tiles_x_) * tiles_y_,
      {std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(), false});
  for (int r = 0; r < k_.height; ++r)
    AddRowToTiles(depth_m.ptr<float>(r), k_.width,
                  &tiles_[static_cast<size_t>(r / kTilePx) * tiles_x_]);
}

// One depth row into its row of tiles; a full tile's 16 pixels at a time with SSE2 (min and max
// of the same valid values, so the same summary as the scalar loop).
void FrameCull::AddRowToTiles(const float* row, int width, Tile* tiles) {
  int c0 = 0;
#if defined(__SSE2__)
  const __m128 zero = _mm_setzero_ps(), inf = _mm_set1_ps(std::numeric_limits<float>::infinity());
  const __m128 minus_inf = _mm_set1_ps(-std::numeric_limits<float>::infinity());
  for (; c0 + kTilePx <= width; c0 += kTilePx, ++tiles) {
    __m128 lo = inf, hi = minus_inf;
    int valid_bits = 0xF;
    for (int k = 0; k < kTilePx; k += 4) {
      const __m128 d = _mm_loadu_ps(row + c0 + k);
      const __m128 valid = _mm_and_ps(_mm_cmpgt_ps(d, zero), _mm_cmplt_ps(d, inf));
      valid_bits &= _mm_movemask_ps(valid);
      lo = _mm_min_ps(lo, _mm_or_ps(_mm_and_ps(valid, d), _mm_andnot_ps(valid, inf)));
      hi = _mm_max_ps(hi, _mm_or_ps(_mm_and_ps(valid, d), _mm_andnot_ps(valid, minus_inf)));
    }
    lo = _mm_min_ps(lo, _mm_shuffle_ps(lo, lo, _MM_SHUFFLE(1, 0, 3, 2)));
    lo = _mm_min_ps(lo, _mm_shuffle_ps(lo, lo, _MM_SHUFFLE(2, 3, 0, 1)));
    hi = _mm_max_ps(hi, _mm_shuffle_ps(hi, hi, _MM_SHUFFLE(1, 0, 3, 2)));
    hi = _mm_max_ps(hi, _mm_shuffle_ps(hi, hi, _MM_SHUFFLE(2, 3, 0, 1)));
    tiles->min_depth_m = std::min(tiles->min_depth_m, _mm_cvtss_f32(lo));
    tiles->max_depth_m = std::max(tiles->max_depth_m, _mm_cvtss_f32(hi));
    tiles->any_invalid |= valid_bits != 0xF;
  }
#endif
  for (; c0 < width; c0 += kTilePx, ++tiles) {
    float lo = tiles->min_depth_m, hi = tiles->max_depth_m;
    bool invalid = false;
    for (int c = c0; c < std::min(width, c0 + kTilePx); ++c) {
      const float d = row[c];
      const bool valid = d > 0.f && std::isfinite(d);
      invalid |= !valid;
      lo = valid ? std::min(lo, d) : lo;
      hi = valid ? std::max(hi, d) : hi;
    }
    tiles->min_depth_m = lo, tiles->max_depth_m = hi;
    tiles->any_invalid |= invalid;
  }
}

bool FrameCull::Skip(const Eigen::AlignedBox3d& box_world) const {
  if (!enabled_ || box_world.isEmpty()) return false;
  std::array<Eigen::Vector3d, 8> c;
  double magnitude = 1 + translation_.norm();
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d w = box_world.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i));
    c[static_cast<size_t>(i)] = rotation_ * w + translation_;
    magnitude = std::max(magnitude, w.cwiseAbs().maxCoeff());
  }
  // Rounding of a camera coordinate is about 1e-16 of the scene's scale; 1e-9 of it leaves that
  // far behind and skips nothing a pixel could hold.
  const double margin = 1e-9 * magnitude;
  if (std::all_of(c.begin(), c.end(),
                  [&](const Eigen::Vector3d& p) { return p.z() < min_z_ - margin; }))
    return true;
  for (size_t plane = 0; plane < planes_.size(); ++plane) {
    const auto [a, b] = planes_[plane];
    const int axis = plane < 2 ? 0 : 1;
    if (std::all_of(c.begin(), c.end(), [&](const Eigen::Vector3d& p) {
          return a * p[axis] + b * p.z() < -margin * plane_scale_;
        }))
      return true;
  }
  return Hidden(c, margin);
}

// A box wholly in front of the camera projects inside the rectangle of its projected corners
// (a perspective map keeps it convex); the box is hidden when every tile under that rectangle,
// grown by a pixel, has all its valid depths nearer or all farther than the box's depths by more
// than the tolerance, and no invalid pixel (which is never visible here, see the constructor).
bool FrameCull::Hidden(const std::array<Eigen::Vector3d, 8>& corners_cam, double margin) const {
  if (tiles_x_ == 0) return false;
  double u0 = 1e300, u1 = -1e300, v0 = 1e300, v1 = -1e300, z0 = 1e300, z1 = -1e300;
  for (const Eigen::Vector3d& p : corners_cam) {
    if (!(p.z() > min_z_ + margin)) return false;
    const double u = k_.fx * p.x() / p.z() + k_.cx, v = k_.fy * p.y() / p.z() + k_.cy;
    u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
    z0 = std::min(z0, p.z()), z1 = std::max(z1, p.z());
  }
  const auto clamp_px = [](double x, int n) {
    return static_cast<int>(std::clamp(std::floor(x + 0.5), 0.0, static_cast<double>(n - 1)));
  };
  const int c0 = clamp_px(u0 - 1, k_.width), c1 = clamp_px(u1 + 1, k_.width);
  const int r0 = clamp_px(v0 - 1, k_.height), r1 = clamp_px(v1 + 1, k_.height);
  const double near_m = z0 - margin - tolerance_m_, far_m = z1 + margin + tolerance_m_;
  for (int ty = r0 / kTilePx; ty <= r1 / kTilePx; ++ty)
    for (int tx = c0 / kTilePx; tx <= c1 / kTilePx; ++tx) {
      const Tile& t = tiles_[static_cast<size_t>(ty) * tiles_x_ + tx];
      if (t.any_invalid) return false;
      // A tile with no valid pixel has min > max and passes both.
      const bool all_nearer = static_cast<double>(t.max_depth_m) < near_m;
      const bool all_farther = static_cast<double>(t.min_depth_m) > far_m;
      if (!all_nearer && !all_farther) return false;
    }
  return true;
}

PointSetBlocks::PointSetBlocks(const std::vector<Eigen::Vector3d>& scan_points_world,
                               const std::vector<std::span<const uint32_t>>& sets, double cell_m) {
  std::vector<CellPoint> cells;
  for (const auto& set : sets) {
    Set s;
    s.first_block = static_cast<uint32_t>(blocks_.size());
    cells.clear();
    for (const uint32_t idx : set) {
      if (idx >= scan_points_world.size()) {
        ++s.num_out_of_range;
        continue;
      }
      const Eigen::Vector3d& p = scan_points_world[idx];
      cells.push_back({{static_cast<int64_t>(std::floor(p.x() / cell_m)),
                        static_cast<int64_t>(std::floor(p.y() / cell_m)),
                        static_cast<int64_t>(std::floor(p.z() / cell_m))},
                       idx});
    }
    std::sort(cells.begin(), cells.end());
    for (size_t i = 0; i < cells.size();) {
      Block b;
      b.begin = static_cast<uint32_t>(indices_.size());
      const auto cell = cells[i].cell;
      for (; i < cells.size() && cells[i].cell == cell; ++i) {
        indices_.push_back(cells[i].index);
        b.box_world.extend(scan_points_world[cells[i].index]);
      }
      b.end = static_cast<uint32_t>(indices_.size());
      s.num_points += b.end - b.begin;
      s.box_world.extend(b.box_world);
      blocks_.push_back(b);
    }
    s.end_block = static_cast<uint32_t>(blocks_.size());
    sets_.push_back(s);
  }
  indices_.shrink_to_fit();
  blocks_.shrink_to_fit();
}

dataset::PointSetProjection PointSetBlocks::Project(
    size_t set_idx, const std::vector<Eigen::Vector3d>& scan_points_world, const FrameInfo& info,
    const cv::Mat& depth_m, const dataset::ProjectionOptions& options, const FrameCull& cull,
    bool want_pixels) const {
  const Set& s = sets_.at(set_idx);
  dataset::PointSetProjection out;
  out.num_out_of_range = s.num_out_of_range;
  out.num_points = s.num_points;
  if (cull.Skip(s.box_world)) return out;  // nothing visible: no box, fraction 0
  size_t blocks_with_pixels = 0;
  for (uint32_t b = s.first_block; b < s.end_block; ++b) {
    const Block& block = blocks_[b];
    if (cull.Skip(block.box_world)) continue;
    dataset::PointSetProjection p = dataset::ProjectPointSet(
        scan_points_world,
        std::span<const uint32_t>(indices_.data() + block.begin, block.end - block.begin), info,
        depth_m, options, want_pixels);
    out.num_in_front += p.num_in_front;
    out.num_in_image += p.num_in_image;
    if (p.num_visible == 0) continue;
    // Boxes of pixel edges (integers +- 0.5): their union is exact.
    out.box_px = out.num_visible == 0 ? p.box_px
                                      : Box2d{std::min(out.box_px.x_min, p.box_px.x_min),
                                              std::min(out.box_px.y_min, p.box_px.y_min),
                                              std::max(out.box_px.x_max, p.box_px.x_max),
                                              std::max(out.box_px.y_max, p.box_px.y_max)};
    out.num_visible += p.num_visible;
    if (want_pixels) {
      out.visible_pixels.insert(out.visible_pixels.end(), p.visible_pixels.begin(),
                                p.visible_pixels.end());
      ++blocks_with_pixels;
    }
  }
  out.visible_fraction =
      out.num_points ? static_cast<double>(out.num_visible) / static_cast<double>(out.num_points)
                     : 0.0;
  if (blocks_with_pixels > 1) {  // each block's pixels are sorted and distinct already
    auto& px = out.visible_pixels;
    std::sort(px.begin(), px.end(), [](const Eigen::Vector2i& a, const Eigen::Vector2i& b) {
      return a.y() != b.y() ? a.y() < b.y() : a.x() < b.x();
    });
    px.erase(std::unique(px.begin(), px.end()), px.end());
  }
  return out;
}

InstanceIndex::InstanceIndex(const cv::Mat& instance_ids) : ids_(instance_ids) {
  if (ids_.empty()) return;
  // Runs of one id along a row: the images are piecewise constant, so stats change per run.
  for (int r = 0; r < ids_.rows; ++r) {
    const uint16_t* row = ids_.ptr<uint16_t>(r);
    for (int c = 0; c < ids_.cols;) {
      const uint16_t id = row[c];
      const int start = c;
      c = EndOfRun(row, c, ids_.cols);
      if (id == 0) continue;
      if (stats_.size() <= id) stats_.resize(size_t{id} + 1);
      Stats& s = stats_[id];
      if (s.count == 0) {
        s.x0 = start, s.x1 = c - 1, s.y0 = r, s.y1 = r;
      } else {
        s.x0 = std::min(s.x0, start), s.x1 = std::max(s.x1, c - 1);
        s.y1 = r;  // rows come in order
      }
      s.count += static_cast<size_t>(c - start);
    }
  }
}

const InstanceIndex::Stats* InstanceIndex::Find(uint16_t id) const {
  if (id == 0 || id >= stats_.size() || stats_[id].count == 0) return nullptr;
  return &stats_[id];
}

size_t InstanceIndex::Count(uint16_t id) const {
  const Stats* s = Find(id);
  return s ? s->count : 0;
}

cv::Rect InstanceIndex::Bounds(std::span<const uint16_t> ids) const {
  int x0 = std::numeric_limits<int>::max(), y0 = x0, x1 = -1, y1 = -1;
  for (const uint16_t id : ids)
    if (const Stats* s = Find(id)) {
      x0 = std::min(x0, s->x0), y0 = std::min(y0, s->y0);
      x1 = std::max(x1, s->x1), y1 = std::max(y1, s->y1);
    }
  if (x1 < 0) return {};
  return {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
}

cv::Mat InstanceIndex::Mask(std::span<const uint16_t> ids) const {
  const cv::Rect bounds = Bounds(ids);
  if (bounds.area() == 0) return {};
  std::vector<uint16_t> present;  // the ids with pixels (0 never has any)
  for (const uint16_t id : ids)
    if (Find(id)) present.push_back(id);
  // Every byte written once: zeros outside `bounds`, the id test inside.
  cv::Mat mask(ids_.rows, ids_.cols, CV_8UC1);  // continuous: rows outside are one block each
  const auto cols = static_cast<size_t>(ids_.cols);
  std::memset(mask.data, 0, cols * static_cast<size_t>(bounds.y));
  std::memset(mask.ptr<uint8_t>(bounds.y + bounds.height - 1) + cols, 0,
              cols * static_cast<size_t>(ids_.rows - bounds.y - bounds.height));
  const int x0 = bounds.x, x1 = bounds.x + bounds.width;
  for (int r = bounds.y; r < bounds.y + bounds.height; ++r) {
    uint8_t* out = mask.ptr<uint8_t>(r);
    std::fill(out, out + x0, uint8_t{0});
    std::fill(out + x1, out + ids_.cols, uint8_t{0});
    MaskRowOfIds(ids_.ptr<uint16_t>(r) + x0, x1 - x0, present, out + x0);
  }
  return mask;
}

}  // namespace fungraph::detect
