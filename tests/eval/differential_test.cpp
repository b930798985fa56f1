// Differential test: fungraph's scorer against the independent numpy reference
// (benchmarks/eval_reference.py) on randomized Task 1 and Task 2 folders built to provoke every
// rule: tied confidences, duplicates, overlapping and superset predictions, predictions inside
// the excluded region, empty masks, classes without GT and GT without predictions, missing files.
// All numbers must agree to 1e-9. Skips when no python3 with numpy is installed.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>

#include "fungraph/core/logging.h"
#include "fungraph/core/random.h"
#include "fungraph/eval/segmentation_ap.h"
#include "fungraph/eval/submission_io.h"
#include "fungraph/io/files.h"
#include "support/test_support.h"

namespace fungraph::eval {
namespace {

namespace fs = std::filesystem;
using fungraph::testing::TempDir;

std::string PythonWithNumpy() {
  for (const char* py : {"/usr/bin/python3", "python3"}) {
    const std::string cmd = std::string(py) + " -c 'import numpy' > /dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0) return py;
  }
  return "";
}

std::vector<uint32_t> Segment(Rng& rng, uint32_t n, uint32_t max_len) {
  const uint32_t len = 1 + static_cast<uint32_t>(rng.Index(max_len));
  const uint32_t lo = static_cast<uint32_t>(rng.Index(n - len));
  std::vector<uint32_t> v;
  for (uint32_t i = lo; i < lo + len; ++i) v.push_back(i);
  return v;
}

// Writes one randomized case. With `with_plug`, Task 1 classes 3 and 4 are written as 8 (plug_in)
// and 9 (unplug), for the class-set cases (the random stream is the same).
// The same mask written the way other tools may write it, all of which the official rle_decode
// reads: runs shuffled, split into overlapping pieces, a run past the end, empty runs, `0 k`
// pairs, an odd trailing value. The decoded mask may gain the last vertices (past-end run, `0 k`
// with k > n); both decoders must agree on it.
std::string NonCanonicalRle(Rng& rng, const std::vector<uint8_t>& mask) {
  const uint32_t n = static_cast<uint32_t>(mask.size());
  std::vector<std::pair<int64_t, int64_t>> runs;  // (start 1-based, length)
  for (uint32_t i = 0; i < n;) {
    if (!mask[i]) {
      ++i;
      continue;
    }
    uint32_t j = i;
    while (j < n && mask[j]) ++j;
    if (j - i >= 4 && rng.Bernoulli(0.5)) {  // two overlapping pieces
      const uint32_t cut = i + 1 + static_cast<uint32_t>(rng.Index(j - i - 2));
      runs.emplace_back(i + 1, cut - i + 2);
      runs.emplace_back(cut + 1, j - cut);
    } else {
      runs.emplace_back(i + 1, j - i);
    }
    i = j;
  }
  if (rng.Bernoulli(0.2)) runs.emplace_back(n - 1, 5);  // past the end: n-2, n-1
  if (rng.Bernoulli(0.2)) runs.emplace_back(rng.Int(1, 20), rng.Bernoulli(0.5) ? 0 : -3);
  if (rng.Bernoulli(0.2)) runs.emplace_back(0, rng.Bernoulli(0.5) ? 3 : n + 4);
  for (size_t k = runs.size(); k > 1; --k) std::swap(runs[k - 1], runs[rng.Index(k)]);
  std::string s;
  for (const auto& [a, b] : runs) s += std::to_string(a) + " " + std::to_string(b) + "\n";
  if (rng.Bernoulli(0.2)) s += "7";
  return s;
}

void WriteCase(uint64_t seed, GtEncoding enc, const fs::path& gt_dir, const fs::path& pred_dir,
               bool with_plug = false, bool noncanonical = false) {
  auto remap = [&](int c) { return !with_plug ? c : c == 3 ? 8 : c == 4 ? 9 : c; };
  Rng rng(seed);
  fs::create_directories(gt_dir);
  fs::create_directories(pred_dir / "predicted_masks");
  const int num_units = rng.Int(1, 4);
  const double conf_levels[] = {0.1, 0.25, 0.5, 0.5, 0.75, 0.9, 1.0};
  for (int u = 0; u < num_units; ++u) {
    const uint32_t n = static_cast<uint32_t>(rng.Int(80, 400));
    std::vector<uint32_t> ids(n, 0);
    std::vector<std::pair<int, std::vector<uint32_t>>> gts;  // (class, vertices)
    const int num_gt = rng.Int(0, 5);
    for (int k = 0; k < num_gt; ++k) {
      const int cls = enc == GtEncoding::kTask1 ? remap(rng.Int(1, 3)) : 1;
      auto seg = Segment(rng, n, 30);
      const uint32_t value = enc == GtEncoding::kTask1 ? cls * 1000 + k + 1 : k + 1;
      for (uint32_t v : seg) ids[v] = value;  // later ones overwrite
      gts.emplace_back(cls, seg);
    }
    if (rng.Bernoulli(0.7))
      for (uint32_t v : Segment(rng, n, 40)) ids[v] = kExcludeId;
    std::string name = std::to_string(100000 + seed % 1000) + std::to_string(u);
    if (enc == GtEncoding::kTask2) name += "_desc" + std::to_string(rng.Int(0, 99));
    WriteGtFile(gt_dir / (name + ".txt"), ids);
    if (rng.Bernoulli(0.1)) continue;  // no prediction file for this unit
    std::string listing;
    const int num_pred = rng.Int(0, 8);
    for (int p = 0; p < num_pred; ++p) {
      std::vector<uint8_t> mask(n, 0);
      const int kind = rng.Int(0, 5);
      int cls = enc == GtEncoding::kTask1 ? rng.Int(1, 4) : 1;
      if (kind <= 2 && !gts.empty()) {  // a perturbed copy of a GT (duplicates arise often)
        const auto& g = gts[rng.Index(gts.size())];
        if (enc == GtEncoding::kTask1 && rng.Bernoulli(0.8)) cls = g.first;
        for (uint32_t v : g.second)
          if (!rng.Bernoulli(kind == 0 ? 0.0 : 0.3)) mask[v] = 1;
        if (kind == 2)
          for (uint32_t v : Segment(rng, n, 20)) mask[v] = 1;
      } else if (kind == 3 && gts.size() >= 2) {  // union of two GTs (IoU ~ .5 with each)
        for (int j = 0; j < 2; ++j)
          for (uint32_t v : gts[rng.Index(gts.size())].second) mask[v] = 1;
      } else if (kind == 4) {  // nothing at all
      } else {
        for (uint32_t v : Segment(rng, n, 40)) mask[v] = 1;
      }
      const std::string rel = "predicted_masks/" + name + "_" + std::to_string(p) + ".txt";
      if (noncanonical) {
        io::WriteTextAtomically(pred_dir / rel, NonCanonicalRle(rng, mask));
        const double c = rng.Bernoulli(0.5) ? conf_levels[rng.Index(7)] : rng.Uniform();
        char conf[40];
        std::snprintf(conf, sizeof conf, "%s%.17g", rng.Bernoulli(0.3) ? "+" : "", c);
        std::string conf_text = c == 0.5 ? ".5" : c == 1.0 ? "1." : conf;
        listing += rel;
        if (enc == GtEncoding::kTask1) {
          int written = remap(cls);
          if (rng.Bernoulli(0.15)) written = rng.Bernoulli(0.5) ? 0 : 10;  // skipped officially
          listing += ' ' + std::to_string(written);
        }
        listing += ' ' + conf_text + (rng.Bernoulli(0.2) ? " # note\n" : "\n");
        continue;
      }
      io::WriteTextAtomically(pred_dir / rel, [&] {
        std::string s;
        for (uint32_t i = 0; i < n;) {
          if (!mask[i]) {
            ++i;
            continue;
          }
          uint32_t j = i;
          while (j < n && mask[j]) ++j;
          if (!s.empty()) s += ' ';
          s += std::to_string(i + 1);
          s += ' ';
          s += std::to_string(j - i);
          i = j;
        }
        return s;
      }());
      char conf[32];
      std::snprintf(conf, sizeof conf, "%.17g",
                    rng.Bernoulli(0.5) ? conf_levels[rng.Index(7)] : rng.Uniform());
      listing += rel;
      if (enc == GtEncoding::kTask1) {
        listing += ' ';
        listing += std::to_string(remap(cls));
      }
      listing += ' ';
      listing += conf;
      listing += '\n';
    }
    io::WriteTextAtomically(pred_dir / (name + ".txt"), listing);
  }
}

void ExpectNear(const nlohmann::json& ref, double ours, const std::string& what) {
  if (ref.is_null()) {
    EXPECT_TRUE(std::isnan(ours)) << what << ": reference null, ours " << ours;
  } else {
    EXPECT_NEAR(ref.get<double>(), ours, 1e-9) << what;
  }
}

void RunCases(GtEncoding enc, int num_cases, uint64_t seed0, ClassSet classes = ClassSet::kAll,
              bool with_plug = false, bool noncanonical = false) {
  const std::string py = PythonWithNumpy();
  if (py.empty()) GTEST_SKIP() << "skipped: no python3 with numpy (Debian python3-numpy)";
  const fs::path script = fungraph::testing::SourceDir() / "benchmarks" / "eval_reference.py";
  TempDir tmp;
  auto case_dir = [&](int c) { return tmp / ("case" + std::to_string(1000 + c)); };
  for (int c = 0; c < num_cases; ++c)
    WriteCase(seed0 + c, enc, case_dir(c) / "gt", case_dir(c) / "pred", with_plug, noncanonical);
  // One python start for all cases (importing numpy dominates the reference's run time).
  const std::string cmd = py + " " + script.string() +
                          (enc == GtEncoding::kTask1 ? " seg" : " ground") + " --cases " +
                          tmp.path().string() + " --classes " + ClassSetName(classes) +
                          (noncanonical ? " --official" : "");
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::map<std::string, size_t> leniencies;
  for (int c = 0; c < num_cases; ++c) {
    const fs::path gt = case_dir(c) / "gt", pred = case_dir(c) / "pred";
    const fs::path out = case_dir(c) / "reference.json";
    const auto ref = io::ReadJsonFile(out);
    ReadReport report;
    const LogLevel level = GetLogLevel();
    SetLogLevel(LogLevel::kError);  // the cases have missing/empty files on purpose
    const auto units = LoadUnitsFromGtDir(gt, pred, enc, report);
    SetLogLevel(level);
    for (const auto& l : report.leniencies) ++leniencies[l.kind];
    const auto ours = ScoreSegmentation(units, enc, classes);
    const std::string tag = "case " + std::to_string(c) + " ";
    ExpectNear(ref["average"]["ap"], ours.ap, tag + "ap");
    ExpectNear(ref["average"]["ap50"], ours.ap50, tag + "ap50");
    ExpectNear(ref["average"]["ap25"], ours.ap25, tag + "ap25");
    ExpectNear(ref["average"]["ap10"], ours.ap10, tag + "ap10");
    ASSERT_EQ(ref["classes"].size(), ours.classes.size());
    for (size_t k = 0; k < ours.classes.size(); ++k)
      for (size_t t = 0; t < kNumThresholds; ++t)
        ExpectNear(ref["classes"][k]["ap_per_threshold"][t], ours.classes[k].ap_at[t],
                   tag + "class " + std::to_string(k + 1) + " threshold " + std::to_string(t));
  }
  if (noncanonical) {  // every leniency kind was exercised
    for (const auto& kind : LeniencyKinds())
      if (kind != "confidence_python_float" &&
          (enc == GtEncoding::kTask1 || kind != "class_id_out_of_range")) {
        EXPECT_GT(leniencies[kind], 0u) << kind;
      }
  } else {
    EXPECT_TRUE(leniencies.empty());
  }
}

TEST(Differential, Task1RandomizedAgainstNumpyReference) { RunCases(GtEncoding::kTask1, 60, 1000); }
TEST(Differential, Task2RandomizedAgainstNumpyReference) { RunCases(GtEncoding::kTask2, 30, 5000); }
// Classes 8 and 9 present: scored under all nine, dropped under the paper's seven.
TEST(Differential, Task1WithPlugClassesAllAndPaper7AgainstNumpyReference) {
  RunCases(GtEncoding::kTask1, 30, 7000, ClassSet::kAll, /*with_plug=*/true);
  RunCases(GtEncoding::kTask1, 30, 7000, ClassSet::kPaper7, /*with_plug=*/true);
}

// Non-canonical submissions the official scripts score (issue 11): fungraph's default reading
// against the reference's --official reading.
TEST(Differential, Task1NonCanonicalAgainstOfficialNumpyReading) {
  RunCases(GtEncoding::kTask1, 40, 9000, ClassSet::kAll, false, /*noncanonical=*/true);
}
TEST(Differential, Task2NonCanonicalAgainstOfficialNumpyReading) {
  RunCases(GtEncoding::kTask2, 20, 9500, ClassSet::kAll, false, /*noncanonical=*/true);
}

}  // namespace
}  // namespace fungraph::eval
