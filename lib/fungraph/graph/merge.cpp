#include "fungraph/graph/merge.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "fungraph/graph/similarity.h"

namespace fungraph::graph {
namespace {

bool BoxesTouch(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b, double margin_m) {
  if (a.isEmpty() || b.isEmpty()) return false;
  return (a.min().array() - margin_m <= b.max().array()).all() &&
         (b.min().array() - margin_m <= a.max().array()).all();
}

double Semantic(const MergeView& a, const MergeView& b) {
  return SemanticSimilarity(a.feature, a.label, b.feature, b.label);
}

// Union-find over pairs that pass; groups in order of their smallest member.
template <class Pass>
std::vector<std::vector<int>> Group(size_t n, Pass&& pass) {
  std::vector<int> root(n);
  std::iota(root.begin(), root.end(), 0);
  auto find = [&](int x) {
    while (root[x] != x) x = root[x] = root[root[x]];
    return x;
  };
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) {
      const int ri = find(static_cast<int>(i)), rj = find(static_cast<int>(j));
      if (ri == rj) continue;
      if (pass(i, j)) root[std::max(ri, rj)] = std::min(ri, rj);
    }
  std::map<int, std::vector<int>> groups;
  for (size_t i = 0; i < n; ++i) groups[find(static_cast<int>(i))].push_back(static_cast<int>(i));
  std::vector<std::vector<int>> out;
  for (auto& [r, members] : groups)
    if (members.size() >= 2) out.push_back(std::move(members));
  return out;
}

}  // namespace

NodeBoxIndex::CellRange NodeBoxIndex::RangeOf(const Eigen::AlignedBox3d& box, double grow_m) const {
  CellRange r;
  for (int a = 0; a < 3; ++a) {
    // Clamped so that any finite box maps into int cells (far boxes share the edge cells).
    const auto cell = [&](double x) {
      return static_cast<int>(std::clamp(std::floor(x / cell_m_), -1e9, 1e9));
    };
    r.lo[a] = cell(box.min()[a] - grow_m);
    r.hi[a] = cell(box.max()[a] + grow_m);
  }
  return r;
}

uint64_t NodeBoxIndex::Key(int x, int y, int z) {
  // A hash key, not a packing: distinct cells may share a key, which only adds candidates.
  uint64_t h = static_cast<uint32_t>(x);
  h = h * 0x9E3779B97F4A7C15ull ^ static_cast<uint32_t>(y);
  h = h * 0x9E3779B97F4A7C15ull ^ static_cast<uint32_t>(z);
  return h;
}

void NodeBoxIndex::Remove(int node) {
  if (node < 0 || static_cast<size_t>(node) >= ranges_.size()) return;
  CellRange& r = ranges_[static_cast<size_t>(node)];
  const auto erase = [node](std::vector<int>& v) { std::erase(v, node); };
  if (r.in_large) erase(large_);
  if (r.in_cells)
    for (int x = r.lo.x(); x <= r.hi.x(); ++x)
      for (int y = r.lo.y(); y <= r.hi.y(); ++y)
        for (int z = r.lo.z(); z <= r.hi.z(); ++z) {
          const auto it = cells_.find(Key(x, y, z));
          if (it != cells_.end()) erase(it->second);
        }
  r = {};
}

void NodeBoxIndex::Set(int node, const Eigen::AlignedBox3d& box) {
  if (node < 0) return;
  if (static_cast<size_t>(node) >= ranges_.size()) ranges_.resize(static_cast<size_t>(node) + 1);
  CellRange r = box.isEmpty() || !box.min().allFinite() || !box.max().allFinite()
                    ? CellRange{}
                    : RangeOf(box, 0.0);
  const CellRange& old = ranges_[static_cast<size_t>(node)];
  if ((old.in_cells || old.in_large) && (old.lo == r.lo).all() && (old.hi == r.hi).all()) return;
  Remove(node);
  if ((r.hi < r.lo).any()) return;  // empty: removed
  const Eigen::Array<int64_t, 3, 1> n = (r.hi - r.lo).cast<int64_t>() + 1;
  if (n.prod() > kMaxCellsPerBox) {
    r.in_large = true;
    large_.push_back(node);
  } else {
    r.in_cells = true;
    for (int x = r.lo.x(); x <= r.hi.x(); ++x)
      for (int y = r.lo.y(); y <= r.hi.y(); ++y)
        for (int z = r.lo.z(); z <= r.hi.z(); ++z) cells_[Key(x, y, z)].push_back(node);
  }
  ranges_[static_cast<size_t>(node)] = r;
}

void NodeBoxIndex::Clear() {
  cells_.clear();
  large_.clear();
  ranges_.clear();
}

void NodeBoxIndex::Query(const Eigen::AlignedBox3d& box, double margin_m,
                         std::vector<int>& out) const {
  out.clear();
  if (box.isEmpty() || !box.min().allFinite() || !box.max().allFinite()) return;
  // BoxesTouch compares min - margin with max in either order; growing the query by the margin
  // and a millimetre more keeps every such pair despite rounding.
  const CellRange q = RangeOf(box, margin_m + 1e-3);
  const Eigen::Array<int64_t, 3, 1> n = (q.hi - q.lo).cast<int64_t>() + 1;
  if (n.prod() > kMaxCellsPerBox) {  // a huge query: every indexed node
    for (size_t i = 0; i < ranges_.size(); ++i)
      if (ranges_[i].in_cells || ranges_[i].in_large) out.push_back(static_cast<int>(i));
    return;
  }
  out.insert(out.end(), large_.begin(), large_.end());
  for (int x = q.lo.x(); x <= q.hi.x(); ++x)
    for (int y = q.lo.y(); y <= q.hi.y(); ++y)
      for (int z = q.lo.z(); z <= q.hi.z(); ++z) {
        const auto it = cells_.find(Key(x, y, z));
        if (it != cells_.end()) out.insert(out.end(), it->second.begin(), it->second.end());
      }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

std::optional<double> ViewGeometricSimilarityAtLeast(const MergeView& u, const MergeView& v,
                                                     double radius_m, double min_similarity) {
  if (!u.points || !v.points || u.points->empty() || v.points->empty() ||
      !BoxesTouch(u.bbox_m, v.bbox_m, radius_m)) {
    if (0.0 >= min_similarity) return 0.0;
    return std::nullopt;
  }
  return GeometricSimilarityAtLeast({*u.points, u.grid.get(), u.bbox_m},
                                    {*v.points, v.grid.get(), v.bbox_m}, radius_m, min_similarity);
}

ObjectMergeDecision DecideObjectMerge(const MergeView& segment,
                                      const std::vector<MergeView>& candidates,
                                      const ObjectMergeOptions& options) {
  ObjectMergeDecision best;
  double best_sum = -1e300;
  for (size_t i = 0; i < candidates.size(); ++i) {
    // Box and semantic first: they are cheap and reject most candidates before a grid is built.
    if (!BoxesTouch(segment.bbox_m, candidates[i].bbox_m, options.overlap_radius_m)) continue;
    const double sem = Semantic(segment, candidates[i]);
    if (sem < options.min_semantic_similarity) continue;
    const std::optional<double> geo = ViewGeometricSimilarityAtLeast(
        segment, candidates[i], options.overlap_radius_m, options.min_geometric_similarity);
    if (!geo) continue;
    if (*geo + sem > best_sum) {
      best_sum = *geo + sem;
      best = {static_cast<int>(i), *geo, sem};
    }
  }
  return best;
}

std::vector<int> DecideElementMerge(const MergeView& segment,
                                    const std::vector<MergeView>& candidates,
                                    const ElementMergeOptions& options) {
  std::vector<int> out;
  for (size_t i = 0; i < candidates.size(); ++i)
    if (ViewGeometricSimilarityAtLeast(segment, candidates[i], options.overlap_radius_m,
                                       options.min_overlap))
      out.push_back(static_cast<int>(i));
  return out;
}

std::vector<std::vector<int>> DecideObjectBatchMerge(const std::vector<MergeView>& nodes,
                                                     const ObjectMergeOptions& options) {
  return Group(nodes.size(), [&](size_t i, size_t j) {
    return Semantic(nodes[i], nodes[j]) >= options.min_semantic_similarity &&
           ViewGeometricSimilarityAtLeast(nodes[i], nodes[j], options.overlap_radius_m,
                                          options.min_geometric_similarity);
  });
}

std::vector<std::vector<int>> DecideElementBatchMerge(const std::vector<MergeView>& nodes,
                                                      const ElementMergeOptions& options) {
  return Group(nodes.size(), [&](size_t i, size_t j) {
    return ViewGeometricSimilarityAtLeast(nodes[i], nodes[j], options.overlap_radius_m,
                                          options.min_overlap)
        .has_value();
  });
}

size_t ChooseElementSurvivor(std::span<const ElementGroupMember> group) {
  std::map<int, int> detections_per_parent;
  for (const ElementGroupMember& m : group)
    if (m.parent >= 0) detections_per_parent[m.parent] += m.num_detections;
  int parent = -1, best = 0;
  for (const auto& [p, count] : detections_per_parent)
    if (count > best) parent = p, best = count;  // ties: the older parent node
  for (size_t k = 0; k < group.size(); ++k)
    if (group[k].parent == parent) return k;
  return 0;
}

std::string MajorityLabel(const std::map<std::string, int>& votes) {
  std::string best;
  int best_count = 0;
  for (const auto& [label, count] : votes)
    if (count > best_count) {
      best = label;
      best_count = count;
    }
  return best;
}

void UpdateRunningMean(std::vector<float>& f, int n, std::span<const float> x) {
  if (x.empty()) return;
  if (f.empty() && n == 0) {
    f.assign(x.begin(), x.end());
    return;
  }
  if (f.empty()) f.assign(x.size(), 0.0f);  // paper: a new node starts with a zero feature
  if (f.size() != x.size()) return;
  for (size_t i = 0; i < f.size(); ++i)
    f[i] = static_cast<float>((static_cast<double>(f[i]) * n + x[i]) / (n + 1));
}

}  // namespace fungraph::graph
