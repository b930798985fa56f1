// docs/detections.md must list every option of the detect stages with its current default.
#include <gtest/gtest.h>

#include "fungraph/detect/box_segmenter.h"
#include "fungraph/detect/dnn_detector.h"
#include "fungraph/detect/oracle.h"
#include "support/test_support.h"

namespace fungraph::detect {
namespace {

TEST(DetectDocs, OptionTablesAreDocumented) {
  const std::string doc = testing::ReadText(testing::SourceDir() / "docs" / "detections.md");
  for (const std::string& table :
       {OracleOptions::Table().Describe(), DnnOptions::Table().Describe(),
        BoxSegmenterOptions::Table().Describe()})
    EXPECT_NE(doc.find(table), std::string::npos) << "docs/detections.md lacks:\n" << table;
}

}  // namespace
}  // namespace fungraph::detect
