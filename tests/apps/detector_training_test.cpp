// Issue 17's loop through the real tools: synthetic scenes -> fungraph-dataset -> one-batch
// training (scripts/train_detector.py, Debian's python3-torch, CPU) -> ONNX -> OpenCV DNN; and the
// shipped model (models/) building a graph whose element AP25 reaches a floor.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "fungraph/detect/dnn_detector.h"
#include "fungraph/io/image.h"
#include "support/test_support.h"

namespace fungraph {
namespace {

namespace fs = std::filesystem;

int RunCommand(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int RunTool(const std::string& command) { return RunCommand(command + " --log-level warn"); }

bool HaveTorch() { return RunCommand("/usr/bin/python3 -c 'import torch' >/dev/null 2>&1") == 0; }

nlohmann::json ReadJson(const fs::path& p) { return nlohmann::json::parse(testing::ReadText(p)); }

TEST(DetectorTraining, OneBatchSmokeEpochExportsAModelOpenCvRuns) {
  if (!HaveTorch())
    GTEST_SKIP() << "/usr/bin/python3 has no torch: install Debian's python3-torch "
                    "(scripts/setup.sh does) to run the training smoke test";
  testing::TempDir dir;
  const std::string bin = (testing::BinaryDir() / "bin").string();
  const fs::path scenes = dir / "scenes", data = dir / "T", run = dir / "run";
  ASSERT_EQ(RunTool(bin + "/fungraph-synth --out " + scenes.string() +
                    " --preset kitchen --seed 5 --frames 6 --videos 1 --size 320x240"),
            0);
  ASSERT_EQ(RunTool(bin + "/fungraph-dataset project --scenes " + scenes.string() + " --out " +
                    data.string() + " --set dataset.val_fraction=0"),
            0);
  const std::string train =
      "/usr/bin/python3 " + (testing::SourceDir() / "scripts/train_detector.py").string() +
      " train --coco " + (data / "annotations/instances_train.json").string() + " --images " +
      (data / "images/train").string() + " --val-coco " +
      (data / "annotations/instances_train.json").string() + " --val-images " +
      (data / "images/train").string() +
      " --input 320x240 --batch 2 --max-images 4 --val-max-images 2 --val-every 1 --threads 1" +
      " --steps 2 --eval-bin " + bin + "/fungraph-eval";
  const std::string quiet = " 2>/dev/null";
  ASSERT_EQ(RunCommand(train + " --out " + (dir / "whole").string() + " --export " +
                       (dir / "m.onnx").string() + quiet),
            0);
  // Interrupted after one step (--stop-after), then resumed by the same command: the same
  // losses and validation scores as the uninterrupted run.
  const std::string interrupted = train + " --out " + run.string();
  ASSERT_EQ(RunCommand(interrupted + " --stop-after 1" + quiet), 0);
  EXPECT_EQ(ReadJson(run / "history.json").size(), 1u);
  ASSERT_EQ(RunCommand(interrupted + quiet), 0);
  const auto whole = ReadJson(dir / "whole/history.json"), resumed = ReadJson(run / "history.json");
  ASSERT_EQ(whole.size(), 2u);
  ASSERT_EQ(resumed.size(), 2u);
  for (size_t i = 0; i < 2; ++i)
    for (const char* key : {"step", "loss_heatmap", "loss_regression", "val_mAP50_95"})
      EXPECT_EQ(whole[i][key], resumed[i][key]) << "entry " << i << " " << key;
  // Other options on the same run folder are refused (exit 2), not silently mixed in.
  EXPECT_EQ(RunCommand(interrupted + " --lr 0.01" + quiet), 2);
  const std::string names = testing::ReadText(dir / "m.names");
  EXPECT_EQ(names, "rotate\nkey_press\ntip_push\nhook_pull\npinch_pull\nhook_turn\nfoot_push\n");

  detect::DnnOptions options;
  options.input_width_px = 320;
  options.input_height_px = 240;
  options.min_score = 0.0;
  const detect::DnnDetector detector(dir / "m.onnx", {}, dir / "m.names", options);
  const fs::path frame = *fs::directory_iterator(data / "images/train");
  const auto raw = detector.DetectRaw(io::ReadColorImage(frame));
  for (const auto& d : raw) {
    EXPECT_GE(d.class_idx, 0);
    EXPECT_LT(d.class_idx, 7);
    EXPECT_LE(d.score, 1.0);
  }
}

// The shipped model trained on full frames, with the oracle's objects, builds a graph of a room
// outside its training seeds whose element AP25 reaches a floor a little under what it measured
// when the model was made (models/README.md).
TEST(ShippedElementModel, GraphOfAHeldOutRoomReachesTheAp25Floor) {
  testing::TempDir dir;
  const std::string bin = (testing::BinaryDir() / "bin").string();
  const fs::path models = testing::SourceDir() / "models";
  const fs::path scenes = dir / "scenes", graphs = dir / "graphs";
  const std::string config =
      " --config " + (testing::SourceDir() / "configs/fungraph.json").string();
  ASSERT_EQ(RunTool(bin + "/fungraph-synth --out " + scenes.string() +
                    " --preset kitchen --seed 111 --frames 30 --videos 1 --size 960x720"
                    " --set synth.lowres=false"),
            0);
  ASSERT_EQ(RunTool(bin + "/fungraph-build --scene " + (scenes / "900001").string() +
                    " --detector dnn --model " + (models / "fungraph-elements-T.onnx").string() +
                    " --classes " + (models / "fungraph-elements-T.names").string() +
                    " --object-detector oracle --out " + graphs.string() + config +
                    " --set dnn.input_width_px=320 --set dnn.input_height_px=240"
                    " --set dnn.letterbox=true"),
            0);
  const auto used = ReadJson(graphs / "900001/config_used.json");
  EXPECT_EQ(used["inputs"]["detector"], "elements=dnn:fungraph-elements-T.onnx+objects=oracle");
  ASSERT_EQ(
      RunTool(bin + "/fungraph-eval seg --classes paper7 --scenes " + scenes.string() +
              " --graphs " + graphs.string() + config + " --out " + (dir / "seg.json").string()),
      0);
  const auto seg = ReadJson(dir / "seg.json");
  std::cout << "shipped T model, kitchen seed 111: AP " << seg["average"]["ap"] << ", AP25 "
            << seg["average"]["ap25"] << "\n";
  EXPECT_GE(seg["average"]["ap25"].get<double>(), 0.2);  // measured: 0.240
}

}  // namespace
}  // namespace fungraph
