// NodeBoxIndex: every node whose box touches the query (grown by the margin) is returned, in
// ascending order, after any sequence of moves and removals.
#include <gtest/gtest.h>

#include <random>

#include "fungraph/graph/merge.h"

namespace fungraph::graph {
namespace {

bool Touch(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b, double margin) {
  if (a.isEmpty() || b.isEmpty()) return false;
  return (a.min().array() - margin <= b.max().array()).all() &&
         (b.min().array() - margin <= a.max().array()).all();
}

Eigen::AlignedBox3d RandomBox(std::mt19937& rng, double extent) {
  std::uniform_real_distribution<double> pos(85, 95), size(0, extent);
  const Eigen::Vector3d lo(pos(rng), pos(rng) - 50, pos(rng) - 90);
  return {lo, lo + Eigen::Vector3d(size(rng), size(rng), size(rng))};
}

TEST(NodeBoxIndex, ReturnsEveryTouchingNodeInOrder) {
  std::mt19937 rng(3);
  NodeBoxIndex index(0.7);
  std::vector<Eigen::AlignedBox3d> boxes(300);
  std::vector<int> out;
  for (int step = 0; step < 3000; ++step) {
    const int node = static_cast<int>(rng() % boxes.size());
    // Moves, removals (empty box), a few huge boxes (kept outside the cells).
    const int kind = static_cast<int>(rng() % 20);
    boxes[static_cast<size_t>(node)] =
        kind == 0 ? Eigen::AlignedBox3d() : RandomBox(rng, kind == 1 ? 200.0 : 1.5);
    index.Set(node, boxes[static_cast<size_t>(node)]);
    if (step % 10) continue;
    const Eigen::AlignedBox3d q = RandomBox(rng, 2.0);
    const double margin = (rng() % 4) * 0.05;
    index.Query(q, margin, out);
    EXPECT_TRUE(std::is_sorted(out.begin(), out.end()));
    EXPECT_EQ(std::adjacent_find(out.begin(), out.end()), out.end());
    for (size_t i = 0; i < boxes.size(); ++i) {
      if (!Touch(q, boxes[i], margin)) continue;
      EXPECT_TRUE(std::binary_search(out.begin(), out.end(), static_cast<int>(i)))
          << "node " << i << " at step " << step;
    }
    for (int i : out) EXPECT_FALSE(boxes[static_cast<size_t>(i)].isEmpty());
  }
  // Far fewer candidates than nodes: the index prunes.
  index.Query(Eigen::AlignedBox3d(Eigen::Vector3d(90, 40, 0), Eigen::Vector3d(90.1, 40.1, 0.1)),
              0.05, out);
  EXPECT_LT(out.size(), boxes.size() / 4);
  index.Clear();
  index.Query(RandomBox(rng, 5), 0.1, out);
  EXPECT_TRUE(out.empty());
}

}  // namespace
}  // namespace fungraph::graph
