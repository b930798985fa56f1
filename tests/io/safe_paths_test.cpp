// io/safe_paths and io/output_dir: ids that become file names, paths read from listings, staged
// output folders and the output lock.

#include "fungraph/io/safe_paths.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <functional>
#include <string>

#include "fungraph/core/error.h"
#include "fungraph/io/output_dir.h"
#include "support/test_support.h"

namespace fungraph::io {
namespace {

namespace fs = std::filesystem;

ErrorKind KindOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.kind();
  }
  ADD_FAILURE() << "no Error thrown";
  return ErrorKind::kUsage;
}

TEST(ValidateFileNameId, AcceptsPlainIdsOnly) {
  for (const char* ok : {"420673", "f1bf3868-02ff-453b-ace7-6c0cd73eae1f", "a.b_c-D9"})
    EXPECT_TRUE(IsSafeFileNameId(ok)) << ok;
  for (const char* bad : {"", ".", "..", "../x", "a/b", ".hidden", "a b", "a\\b", "x\n"})
    EXPECT_FALSE(IsSafeFileNameId(bad)) << bad;
  EXPECT_TRUE(IsSafeFileNameId(std::string(kMaxFileNameIdLength, 'a')));
  EXPECT_FALSE(IsSafeFileNameId(std::string(kMaxFileNameIdLength + 1, 'a')));
  EXPECT_FALSE(IsSafeFileNameId(std::string("a\0b", 3)));
}

TEST(ValidateFileNameId, ErrorNamesSourceAndValue) {
  try {
    ValidateFileNameId("../evil", "desc_id", "answers.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBadInput);
    EXPECT_NE(std::string(e.what()).find("answers.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("desc_id"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'../evil'"), std::string::npos) << e.what();
  }
  // Control bytes are shown escaped, not printed raw.
  try {
    ValidateFileNameId("a\x01", "visit id", "--visits");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("a\\x01"), std::string::npos) << e.what();
  }
}

TEST(PathInside, LexicalAndThroughSymlinkedFolders) {
  testing::TempDir dir;
  fs::create_directories(dir / "out/sub");
  fs::create_directories(dir / "elsewhere");
  EXPECT_TRUE(PathInside(dir / "out", dir / "out/sub/a.txt"));
  EXPECT_TRUE(PathInside(dir / "out", dir / "out"));
  EXPECT_TRUE(PathInside(dir / "out/", dir / "out/./a.txt"));
  EXPECT_FALSE(PathInside(dir / "out", dir / "out/../elsewhere/a.txt"));
  EXPECT_FALSE(PathInside(dir / "out", dir / "outside.txt"));
  EXPECT_FALSE(PathInside(dir / "out", dir / "out-2/a.txt"));
  // A folder inside the output that links elsewhere does not count as inside.
  fs::create_directory_symlink(dir / "elsewhere", dir / "out/link");
  EXPECT_FALSE(PathInside(dir / "out", dir / "out/link/a.txt"));
  // A file that is itself a symlink (a dataset's symlinked image) is where it is named.
  fs::create_symlink(dir / "elsewhere/img.jpg", dir / "out/sub/img.jpg");
  EXPECT_TRUE(PathInside(dir / "out", dir / "out/sub/img.jpg"));
  EXPECT_EQ(KindOf([&] { RequireInsideOutput(dir / "out", dir / "x.txt"); }), ErrorKind::kOutput);
}

TEST(ResolveListedPath, RefusesAbsoluteAndDotDot) {
  EXPECT_EQ(ResolveListedPath("/data/images", "a/b.jpg", "coco.json"), "/data/images/a/b.jpg");
  for (const char* bad : {"", "/etc/passwd", "../b.jpg", "a/../../b.jpg"})
    EXPECT_EQ(KindOf([&] { ResolveListedPath("/data/images", bad, "coco.json"); }),
              ErrorKind::kBadInput)
        << bad;
}

TEST(CreateOutputFolder, FileInTheWayIsAnOutputError) {
  testing::TempDir dir;
  testing::WriteText(dir / "file", "x");
  try {
    CreateOutputFolder(dir / "file/a/b");
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kOutput);
    EXPECT_NE(std::string(e.what()).find((dir / "file").string() + ": is a file, not a folder"),
              std::string::npos)
        << e.what();
  }
  CreateOutputFolder(dir / "new/a/b");
  EXPECT_TRUE(fs::is_directory(dir / "new/a/b"));
}

TEST(StagedOutputDir, NothingUntilCommitThenReplaces) {
  testing::TempDir dir;
  const fs::path target = dir / "sub";
  {
    StagedOutputDir staged(target, false);
    testing::WriteText(staged.path() / "a.txt", "1");
    EXPECT_FALSE(fs::exists(target));
    // Destroyed without a commit: nothing stays.
  }
  EXPECT_FALSE(fs::exists(target));
  EXPECT_TRUE(fs::is_empty(dir.path()));
  {
    StagedOutputDir staged(target, false);
    testing::WriteText(staged.path() / "a.txt", "1");
    staged.CommitToTarget();
  }
  EXPECT_EQ(testing::ReadText(target / "a.txt"), "1");
  EXPECT_EQ(KindOf([&] { StagedOutputDir again(target, false); }), ErrorKind::kOutput);
  {
    StagedOutputDir staged(target, true);
    testing::WriteText(staged.path() / "b.txt", "2");
    staged.CommitToTarget();
  }
  EXPECT_FALSE(fs::exists(target / "a.txt"));  // replaced whole
  EXPECT_EQ(testing::ReadText(target / "b.txt"), "2");
  {
    StagedOutputDir staged(target, true, StagedOutputDir::Commit::kReplaceEntries);
    testing::WriteText(staged.path() / "b.txt", "3");
    testing::WriteText(staged.path() / "c.txt", "4");
    staged.CommitToTarget();
  }
  EXPECT_EQ(testing::ReadText(target / "b.txt"), "3");
  EXPECT_EQ(testing::ReadText(target / "c.txt"), "4");
  size_t entries = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) entries += e.path() != target;
  EXPECT_EQ(entries, 0u) << "staging folders left beside the target";
  testing::WriteText(dir / "file", "x");
  EXPECT_EQ(KindOf([&] { StagedOutputDir s(dir / "file", true); }), ErrorKind::kOutput);
}

TEST(StagedOutputDir, RemovesTheStagingOfADeadProcess) {
  testing::TempDir dir;
  const pid_t child = fork();
  if (child == 0) _exit(0);
  waitpid(child, nullptr, 0);  // a pid no process has now
  const fs::path stale = dir / (".sub.partial-" + std::to_string(child) + "-0");
  fs::create_directories(stale);
  StagedOutputDir staged(dir / "sub", false);
  EXPECT_FALSE(fs::exists(stale));
}

TEST(OutputLock, SecondLockerIsRefusedAndTheFileGoes) {
  testing::TempDir dir;
  const fs::path out = dir / "out";
  {
    OutputLock first(out, "fungraph-test first");
    EXPECT_EQ(first.lock_path(), dir / ".out.fungraph-lock");
    try {
      OutputLock second(out, "fungraph-test second");
      FAIL() << "two locks on one output";
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kOutput);
      const std::string m = e.what();
      EXPECT_NE(m.find("another fungraph run (pid " + std::to_string(getpid()) +
                       ", command fungraph-test first) is writing " + out.string()),
                std::string::npos)
          << m;
    }
    // Another output is free.
    OutputLock other(dir / "out2", "x");
  }
  EXPECT_FALSE(fs::exists(dir / ".out.fungraph-lock"));
  OutputLock again(out, "third");
}

}  // namespace
}  // namespace fungraph::io
