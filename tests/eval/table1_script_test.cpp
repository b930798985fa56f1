// scripts/table1_gpu.py (the paper's Table I detectors on a GPU machine) cannot run its models
// here, so the tests byte-compile it and run its model-free self-test: the data.yaml reader, the
// class-name mapping and the zero-shot protocol's best-overlap relabelling. Its results file is
// then scored by fungraph's COCO evaluator and compared with hand-computed mAPs.
#include <gtest/gtest.h>

#include <cstdlib>

#include "fungraph/eval/coco_eval.h"
#include "fungraph/io/coco.h"
#include "support/test_support.h"

namespace fungraph::eval {
namespace {

bool HavePython() { return std::system("python3 -c pass > /dev/null 2>&1") == 0; }

std::string Script() { return (testing::SourceDir() / "scripts" / "table1_gpu.py").string(); }

TEST(Table1Script, ByteCompilesAndItsSelfTestScoresAsComputedByHand) {
  if (!HavePython()) GTEST_SKIP() << "skipped: python3 not found";
  testing::TempDir dir;
  const std::string compile = "PYTHONPYCACHEPREFIX='" + dir.path().string() +
                              "/pycache' python3 -m py_compile '" + Script() + "'";
  ASSERT_EQ(std::system(compile.c_str()), 0) << compile;
  const std::string self_test = "PYTHONDONTWRITEBYTECODE=1 python3 '" + Script() + "' self-test '" +
                                dir.path().string() + "' > /dev/null";
  ASSERT_EQ(std::system(self_test.c_str()), 0) << self_test;
  const io::CocoDataset gt = io::ReadCoco(dir / "gt.json");
  const auto results = io::ReadCocoResults(dir / "zeroshot.results.json");
  ASSERT_EQ(results.size(), 4u);  // one prediction had no ground truth to take a label from
  const CocoEvalResult r = EvaluateCocoBoxes(gt, results);
  // rotate: its one box found first (AP 1 at every IoU). hook_pull: IoU 0.649 and 0.5 with its
  // two boxes: AP 1 at 0.50, 51/101 at 0.55 and 0.60 (recall 0.5, precision 1), 0 above.
  const double hook_pull = (1.0 + 2 * 51.0 / 101.0) / 10;
  EXPECT_NEAR(r.map, (1.0 + hook_pull) / 2, 1e-9);
  EXPECT_NEAR(r.map50, 1.0, 1e-12);
}

TEST(Table1Script, RefusesMissingImagesAndTrainsOnlyWithTheGpuPackages) {
  if (!HavePython()) GTEST_SKIP() << "skipped: python3 not found";
  testing::TempDir dir;
  const std::string base = "PYTHONDONTWRITEBYTECODE=1 python3 '" + Script() + "' ";
  ASSERT_EQ(std::system((base + "self-test '" + dir.path().string() + "' > /dev/null").c_str()), 0);
  // The COCO set's images are not in the folder given: exit 3 before any model is loaded.
  const std::string predict = base + "predict --arch rtdetr --weights x.pt --coco '" +
                              (dir / "gt.json").string() + "' --images '" + dir.path().string() +
                              "' --out '" + (dir / "r.json").string() + "' 2> /dev/null";
  EXPECT_EQ(WEXITSTATUS(std::system(predict.c_str())), 3);
  const std::string dry = base + "train --arch yolo11 --weights yolo11x.pt --data '" +
                          (dir / "data.yaml").string() + "' --dry-run > /dev/null";
  EXPECT_EQ(std::system(dry.c_str()), 0);
}

}  // namespace
}  // namespace fungraph::eval
