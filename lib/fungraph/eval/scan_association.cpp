#include "fungraph/eval/scan_association.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>

#include "fungraph/core/error.h"

namespace fungraph::eval {
namespace {
constexpr int kKeyBits = 21;  // per axis: 2M cells (10 km at 5 mm)
constexpr int64_t kMaxCells = int64_t{1} << kKeyBits;
}  // namespace

const OptionTable<ScanAssociationOptions>& ScanAssociationOptions::Table() {
  static const OptionTable<ScanAssociationOptions> t(
      "scan_association",
      {Opt("neighbours", &ScanAssociationOptions::neighbours, "",
           "nearest scan vertices each predicted point takes", InRange(1, 1000)),
       Opt("max_distance_m", &ScanAssociationOptions::max_distance_m, "m",
           "only scan vertices within this distance of the predicted point",
           AllOf({GreaterThan(0.0), InRange(0.0, 10.0)}))});
  return t;
}

ScanIndex::ScanIndex(const std::vector<Eigen::Vector3d>& scan_positions_m, double cell_size_m)
    : num_points_(scan_positions_m.size()), cell_m_(cell_size_m) {
  if (!(cell_size_m > 0))
    ThrowConfig("scan index", "cell size must be > 0", std::to_string(cell_size_m));
  if (num_points_ >= (size_t{1} << 32))
    ThrowBadInput("scan", "more than 2^32 scan vertices", std::to_string(num_points_));
  if (num_points_ == 0) {
    cell_begin_.push_back(0);
    return;
  }
  Eigen::Vector3d lo = scan_positions_m[0], hi = scan_positions_m[0];
  for (const auto& p : scan_positions_m) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  origin_m_ = lo;
  for (int a = 0; a < 3; ++a) {
    dims_[a] = static_cast<int64_t>(std::floor((hi[a] - lo[a]) / cell_m_)) + 1;
    if (dims_[a] >= kMaxCells)
      ThrowBadInput("scan", "scan extent too large for the association grid at this radius",
                    std::to_string(hi[a] - lo[a]) + " m");
  }
  std::vector<std::pair<uint64_t, uint32_t>> keyed(num_points_);
  tbb::parallel_for(size_t{0}, num_points_, [&](size_t i) {
    int64_t c[3];
    CellOf(scan_positions_m[i], c[0], c[1], c[2]);
    keyed[i] = {KeyOf(c[0], c[1], c[2]), static_cast<uint32_t>(i)};
  });
  tbb::parallel_sort(keyed.begin(), keyed.end());  // (key, index) pairs are unique: deterministic
  sorted_index_.resize(num_points_);
  sorted_position_.resize(num_points_);
  tbb::parallel_for(size_t{0}, num_points_, [&](size_t i) {
    sorted_index_[i] = keyed[i].second;
    sorted_position_[i] = scan_positions_m[keyed[i].second] - origin_m_;
  });
  for (size_t i = 0; i < num_points_; ++i) {
    if (i == 0 || keyed[i].first != keyed[i - 1].first) {
      cell_keys_.push_back(keyed[i].first);
      cell_begin_.push_back(static_cast<uint32_t>(i));
    }
  }
  cell_begin_.push_back(static_cast<uint32_t>(num_points_));
}

uint64_t ScanIndex::KeyOf(int64_t cx, int64_t cy, int64_t cz) const {
  return (static_cast<uint64_t>(cx) << (2 * kKeyBits)) | (static_cast<uint64_t>(cy) << kKeyBits) |
         static_cast<uint64_t>(cz);
}

bool ScanIndex::CellOf(const Eigen::Vector3d& p, int64_t& cx, int64_t& cy, int64_t& cz) const {
  int64_t* c[3] = {&cx, &cy, &cz};
  bool inside = true;
  for (int a = 0; a < 3; ++a) {
    const double f = std::floor((p[a] - origin_m_[a]) / cell_m_);
    if (!(f >= 0 && f < static_cast<double>(dims_[a]))) inside = false;
    *c[a] = static_cast<int64_t>(std::clamp(f, -1.0, static_cast<double>(dims_[a])));
  }
  return inside;
}

void ScanIndex::Nearest(const Eigen::Vector3d& query_m, int k, double radius_m,
                        std::vector<uint32_t>& out) const {
  out.clear();
  if (num_points_ == 0 || k <= 0 || !query_m.allFinite()) return;
  const Eigen::Vector3d q = query_m - origin_m_;
  const double r2 = radius_m * radius_m;
  int64_t lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    // Clamped in double first so far-away queries cannot overflow the integer cast.
    const double top = static_cast<double>(dims_[a] - 1);
    lo[a] = static_cast<int64_t>(std::clamp(std::floor((q[a] - radius_m) / cell_m_), 0.0, top + 1));
    hi[a] = static_cast<int64_t>(std::clamp(std::floor((q[a] + radius_m) / cell_m_), -1.0, top));
    if (lo[a] > hi[a]) return;
  }
  std::vector<std::pair<double, uint32_t>> found;  // (squared distance, vertex index)
  for (int64_t x = lo[0]; x <= hi[0]; ++x)
    for (int64_t y = lo[1]; y <= hi[1]; ++y)
      for (int64_t z = lo[2]; z <= hi[2]; ++z) {
        const uint64_t key = KeyOf(x, y, z);
        const auto it = std::lower_bound(cell_keys_.begin(), cell_keys_.end(), key);
        if (it == cell_keys_.end() || *it != key) continue;
        const size_t c = static_cast<size_t>(it - cell_keys_.begin());
        for (uint32_t i = cell_begin_[c]; i < cell_begin_[c + 1]; ++i) {
          const double d2 = (sorted_position_[i] - q).squaredNorm();
          if (d2 <= r2) found.emplace_back(d2, sorted_index_[i]);
        }
      }
  const size_t keep = std::min(found.size(), static_cast<size_t>(k));
  std::partial_sort(found.begin(), found.begin() + keep, found.end());
  for (size_t i = 0; i < keep; ++i) out.push_back(found[i].second);
}

std::vector<uint32_t> AssociatePoints(const ScanIndex& index,
                                      const std::vector<Eigen::Vector3d>& points_m,
                                      const ScanAssociationOptions& options) {
  constexpr size_t kChunk = 1024;
  const size_t chunks = (points_m.size() + kChunk - 1) / kChunk;
  std::vector<std::vector<uint32_t>> per_chunk(chunks);
  tbb::parallel_for(size_t{0}, chunks, [&](size_t c) {
    std::vector<uint32_t> nn;
    auto& mine = per_chunk[c];
    const size_t end = std::min(points_m.size(), (c + 1) * kChunk);
    for (size_t i = c * kChunk; i < end; ++i) {
      index.Nearest(points_m[i], options.neighbours, options.max_distance_m, nn);
      mine.insert(mine.end(), nn.begin(), nn.end());
    }
    std::sort(mine.begin(), mine.end());
    mine.erase(std::unique(mine.begin(), mine.end()), mine.end());
  });
  std::vector<uint32_t> all;
  for (const auto& v : per_chunk) all.insert(all.end(), v.begin(), v.end());
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end()), all.end());
  return all;
}

std::vector<PointPrediction> PredictionsFromSceneGraph(const SceneGraph& graph,
                                                       const std::string& source) {
  std::vector<PointPrediction> out;
  for (const auto& node : graph.nodes()) {
    if (node.kind != NodeKind::kElement || !node.affordance ||
        *node.affordance == Affordance::kExclude)
      continue;
    PointPrediction p;
    p.class_id = AffordanceClassId(*node.affordance);
    p.confidence = node.confidence;
    p.points_m = node.points_m;
    p.source = source + " node " + node.id;
    out.push_back(std::move(p));
  }
  return out;
}

std::vector<PredictionMask> AssociatePredictions(const ScanIndex& index,
                                                 const std::vector<PointPrediction>& predictions,
                                                 const ScanAssociationOptions& options) {
  std::vector<PredictionMask> out(predictions.size());
  for (size_t i = 0; i < predictions.size(); ++i) {
    out[i].class_id = predictions[i].class_id;
    out[i].confidence = predictions[i].confidence;
    out[i].source = predictions[i].source;
    out[i].vertex_indices = AssociatePoints(index, predictions[i].points_m, options);
  }
  return out;
}

}  // namespace fungraph::eval
