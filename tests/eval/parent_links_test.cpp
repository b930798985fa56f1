// The parent-link check on hand-made ground truth and nodes: matching, shares and every status.
#include "fungraph/eval/parent_links.h"

#include <gtest/gtest.h>

namespace fungraph::eval {
namespace {

std::vector<uint32_t> Range(uint32_t a, uint32_t b) {
  std::vector<uint32_t> v;
  for (uint32_t i = a; i < b; ++i) v.push_back(i);
  return v;
}

TEST(ParentLinks, HandComputedStatuses) {
  // Scan: 0-99 cabinet, 100-199 fridge, 200-209 knob (cabinet), 210-219 handle (fridge),
  // 220-229 switch (no parent object), 230-239 a second cabinet knob.
  const std::vector<LinkGtObject> objects = {{"cabinet_0", Range(0, 100)},
                                             {"fridge_0", Range(100, 200)}};
  const std::vector<LinkGtElement> elements = {{"k", "cabinet knob", "cabinet_0", Range(200, 210)},
                                               {"h", "fridge handle", "fridge_0", Range(210, 220)},
                                               {"s", "light switch", "", Range(220, 230)},
                                               {"k2", "second knob", "cabinet_0", Range(230, 240)},
                                               {"m", "missed", "fridge_0", {250, 251}}};
  std::vector<uint32_t> o1 = Range(0, 60);  // 60 cabinet + 10 of its knob + 20 fridge: cabinet
  for (uint32_t v : Range(200, 210)) o1.push_back(v);
  for (uint32_t v : Range(100, 120)) o1.push_back(v);
  std::vector<uint32_t> o2 = Range(150, 160);  // 10 fridge + 20 unowned: share 1/3 < 0.5
  for (uint32_t v : Range(300, 320)) o2.push_back(v);
  std::vector<uint32_t> f2 = Range(212, 220);  // IoU 8 / 14 with the handle
  for (uint32_t v : Range(240, 244)) f2.push_back(v);
  const std::vector<LinkNode> nodes = {
      {"O1", false, "", o1},
      {"O2", false, "", o2},
      {"F1", true, "O1", Range(200, 210)},  // knob under the cabinet: linked
      {"F2", true, "O1", f2},               // handle under the cabinet: wrong parent
      {"F3", true, "", Range(220, 230)},    // switch: no GT parent
      {"F4", true, "", Range(230, 238)},    // second knob, IoU 0.8, orphan
  };
  const ParentLinkResult r = ScoreParentLinks(objects, elements, nodes, 400, {});
  ASSERT_EQ(r.elements.size(), 5u);
  EXPECT_EQ(r.elements[0].status, LinkStatus::kLinked);
  EXPECT_EQ(r.elements[0].element_node, "F1");
  EXPECT_DOUBLE_EQ(r.elements[0].element_iou, 1.0);
  EXPECT_EQ(r.elements[0].parent_node_gt, "cabinet_0");
  EXPECT_EQ(r.elements[1].status, LinkStatus::kWrongParent);
  EXPECT_DOUBLE_EQ(r.elements[1].element_iou, 8.0 / 14.0);  // |A u B| = 10 + 12 - 8
  EXPECT_FALSE(r.elements[1].gt_parent_detected);           // O2's fridge share is 1/3
  EXPECT_EQ(r.elements[2].status, LinkStatus::kNoGtParent);
  EXPECT_EQ(r.elements[3].status, LinkStatus::kOrphan);
  EXPECT_DOUBLE_EQ(r.elements[3].element_iou, 0.8);
  EXPECT_TRUE(r.elements[3].gt_parent_detected);
  EXPECT_EQ(r.elements[4].status, LinkStatus::kElementMissed);
  EXPECT_EQ(r.elements_total, 5);
  EXPECT_EQ(r.elements_matched, 4);
  EXPECT_EQ(r.parent_detected, 2);  // knob and second knob (cabinet detected)
  EXPECT_EQ(r.linked_with_parent_detected, 1);
  EXPECT_EQ(r.orphan_with_parent_detected, 1);
  EXPECT_EQ(r.wrong_with_parent_detected, 0);

  // A lower share threshold makes O2 the fridge: the handle's parent is now detected (and the
  // link, to O1, still wrong).
  ParentLinkOptions loose;
  loose.min_object_share = 0.3;
  const ParentLinkResult r2 = ScoreParentLinks(objects, elements, nodes, 400, loose);
  EXPECT_TRUE(r2.elements[1].gt_parent_detected);
  EXPECT_EQ(r2.wrong_with_parent_detected, 1);
  // A stricter IoU drops the handle match (8/14 < 0.6).
  ParentLinkOptions strict;
  strict.min_element_iou = 0.6;
  EXPECT_EQ(ScoreParentLinks(objects, elements, nodes, 400, strict).elements[1].status,
            LinkStatus::kElementMissed);
}

}  // namespace
}  // namespace fungraph::eval
