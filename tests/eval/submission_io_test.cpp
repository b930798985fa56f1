// GT txt folders and submission folders: reading, warnings, every user-facing error, round trip.

#include "fungraph/eval/submission_io.h"

#include <gtest/gtest.h>

#include "fungraph/core/error.h"
#include "support/test_support.h"

namespace fungraph::eval {
namespace {

using fungraph::testing::TempDir;
using fungraph::testing::WriteText;
namespace fs = std::filesystem;

std::string ErrorOf(const std::function<void()>& f, ErrorKind* kind = nullptr) {
  try {
    f();
  } catch (const Error& e) {
    if (kind) *kind = e.kind();
    return e.what();
  }
  return "";
}

TEST(SubmissionIo, ReadsGtFileAndRejectsMalformedLines) {
  TempDir dir;
  WriteText(dir / "a.txt", "0\n4001\n255\n 12 \n");
  EXPECT_EQ(ReadGtFile(dir / "a.txt"), (std::vector<uint32_t>{0, 4001, 255, 12}));
  WriteText(dir / "b.txt", "0\n4001\nx7\n");
  const auto msg = ErrorOf([&] { ReadGtFile(dir / "b.txt"); });
  EXPECT_NE(msg.find("b.txt:3"), std::string::npos) << msg;
  EXPECT_NE(msg.find("x7"), std::string::npos) << msg;
  WriteText(dir / "c.txt", "1\n\n2\n");
  EXPECT_NE(ErrorOf([&] { ReadGtFile(dir / "c.txt"); }).find("c.txt:2"), std::string::npos);
  ErrorKind kind{};
  ErrorOf([&] { ReadGtFile(dir / "missing.txt"); }, &kind);
  EXPECT_EQ(kind, ErrorKind::kMissingInput);
  WriteGtFile(dir / "w.txt", {0, 1002, 255});
  EXPECT_EQ(fungraph::testing::ReadText(dir / "w.txt"), "0\n1002\n255\n");
}

TEST(SubmissionIo, ReadsTask1SubmissionWithWarningsForMissingAndEmptyFiles) {
  TempDir gt, pred;
  WriteGtFile(gt / "100001.txt", std::vector<uint32_t>(12, 0));
  WriteGtFile(gt / "100002.txt", std::vector<uint32_t>(12, 0));
  WriteGtFile(gt / "100003.txt", std::vector<uint32_t>(12, 0));
  fs::create_directories(pred / "predicted_masks");
  WriteText(pred / "100001.txt",
            "predicted_masks/100001_000.txt 4 0.75\n\npredicted_masks/100001_001.txt 1 1e-1\n");
  WriteText(pred / "predicted_masks/100001_000.txt", "2 2 6 3 10 2");
  WriteText(pred / "predicted_masks/100001_001.txt", "");
  WriteText(pred / "100002.txt", "");
  ReadReport report;
  const auto units = LoadUnitsFromGtDir(gt.path(), pred.path(), GtEncoding::kTask1, report);
  ASSERT_EQ(units.size(), 3u);
  ASSERT_EQ(units[0].predictions.size(), 2u);
  EXPECT_EQ(units[0].predictions[0].class_id, 4);
  EXPECT_EQ(units[0].predictions[0].confidence, 0.75);
  EXPECT_EQ(units[0].predictions[0].vertex_indices, (std::vector<uint32_t>{1, 2, 5, 6, 7, 9, 10}));
  EXPECT_TRUE(units[0].predictions[1].vertex_indices.empty());
  EXPECT_EQ(units[0].predictions[1].source, (pred / "100001.txt").string() + ":3");
  EXPECT_EQ(report.units_with_empty_prediction_file, std::vector<std::string>{"100002"});
  EXPECT_EQ(report.units_without_prediction_file, std::vector<std::string>{"100003"});
  ASSERT_EQ(report.warnings.size(), 2u);
  EXPECT_NE(report.warnings[1].find("100003.txt"), std::string::npos);
  EXPECT_TRUE(units[2].predictions_missing);
}

TEST(SubmissionIo, ErrorsNameFileLineAndValue) {
  TempDir pred;
  fs::create_directories(pred / "predicted_masks");
  WriteText(pred / "predicted_masks/m.txt", "1 3");
  auto read = [&](const std::string& listing, GtEncoding enc = GtEncoding::kTask1) {
    WriteText(pred / "100001.txt", listing);
    bool missing = false, empty = false;
    return ErrorOf([&] { ReadPredictionFile(pred.path(), "100001", enc, 10, &missing, &empty); });
  };
  std::string m = read("predicted_masks/m.txt 1 0.5\npredicted_masks/m.txt 10 0.5\n");
  EXPECT_NE(m.find("100001.txt:2"), std::string::npos) << m;
  EXPECT_NE(m.find("1..9"), std::string::npos) << m;
  EXPECT_NE(m.find("10"), std::string::npos) << m;
  m = read("predicted_masks/m.txt 2.5 0.5\n");
  EXPECT_NE(m.find("2.5"), std::string::npos) << m;
  m = read("predicted_masks/m.txt 0.5\n");
  EXPECT_NE(m.find("expected 3 fields"), std::string::npos) << m;
  m = read("predicted_masks/m.txt 2 0.5\n", GtEncoding::kTask2);
  EXPECT_NE(m.find("expected 2 fields"), std::string::npos) << m;
  m = read("predicted_masks/m.txt 2 high\n");
  EXPECT_NE(m.find("high"), std::string::npos) << m;
  m = read("predicted_masks/m.txt 2 nan\n");
  EXPECT_NE(m.find("finite"), std::string::npos) << m;
  m = read("../outside.txt 2 0.5\n");
  EXPECT_NE(m.find("outside the submission folder"), std::string::npos) << m;
  m = read("predicted_masks/none.txt 2 0.5\n");
  EXPECT_NE(m.find("none.txt"), std::string::npos) << m;
  WriteText(pred / "predicted_masks/long.txt", "8 5");  // vertices 7..11 of 10
  m = read("predicted_masks/long.txt 2 0.5\n");
  EXPECT_NE(m.find("long.txt"), std::string::npos) << m;
  EXPECT_NE(m.find("vertex count 10"), std::string::npos) << m;
  EXPECT_NE(m.find("100001.txt:1"), std::string::npos) << m;
}

TEST(SubmissionIo, Task2GtLengthsMustAgreePerVisit) {
  TempDir gt, pred;
  WriteGtFile(gt / "100001_a.txt", std::vector<uint32_t>(12, 0));
  WriteGtFile(gt / "100001_b.txt", std::vector<uint32_t>(13, 0));
  ReadReport report;
  const auto m =
      ErrorOf([&] { LoadUnitsFromGtDir(gt.path(), pred.path(), GtEncoding::kTask2, report); });
  EXPECT_NE(m.find("100001_b.txt"), std::string::npos) << m;
  EXPECT_NE(m.find("13"), std::string::npos) << m;
}

TEST(SubmissionIo, ExportRoundTrips) {
  TempDir out;
  std::vector<PredictionMask> preds(2);
  preds[0].class_id = 5;
  preds[0].confidence = 0.1 + 0.2;  // needs 17 digits
  preds[0].vertex_indices = {1, 2, 5, 6, 7, 9, 10};
  preds[1].class_id = 2;
  preds[1].confidence = 1;
  WriteSubmissionUnit(out.path(), "420683", preds, 12, GtEncoding::kTask1);
  EXPECT_EQ(fungraph::testing::ReadText(out / "predicted_masks/420683_000.txt"), "2 2 6 3 10 2");
  EXPECT_EQ(fungraph::testing::ReadText(out / "420683.txt"),
            "predicted_masks/420683_000.txt 5 0.30000000000000004\n"
            "predicted_masks/420683_001.txt 2 1\n");
  bool missing = false, empty = false;
  const auto back =
      ReadPredictionFile(out.path(), "420683", GtEncoding::kTask1, 12, &missing, &empty);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].confidence, preds[0].confidence);
  EXPECT_EQ(back[0].vertex_indices, preds[0].vertex_indices);
  EXPECT_TRUE(back[1].vertex_indices.empty());
  WriteSubmissionUnit(out.path(), "420683_d1", {preds[0]}, 12, GtEncoding::kTask2);
  EXPECT_EQ(fungraph::testing::ReadText(out / "420683_d1.txt"),
            "predicted_masks/420683_d1_000.txt 0.30000000000000004\n");
}

}  // namespace
}  // namespace fungraph::eval
