// scripts/function_lengths.py (the 80-line rule of docs/conventions.md) on small C++ files whose
// function lengths are known: what counts as a function, what is data, and how braces hidden in
// comments and literals are ignored. The ctest `function_lengths` runs it over lib/.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>

#include "support/test_support.h"

namespace fungraph {
namespace {

bool HavePython() { return std::system("python3 -c pass > /dev/null 2>&1") == 0; }

struct CheckerRun {
  int code = -1;
  std::string out;
};

CheckerRun RunChecker(const std::string& args) {
  const std::string cmd = "PYTHONDONTWRITEBYTECODE=1 python3 '" +
                          (testing::SourceDir() / "scripts" / "function_lengths.py").string() +
                          "' " + args + " 2>&1";
  CheckerRun r;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  if (!pipe) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe.get())) > 0) r.out.append(buf.data(), n);
  const int status = pclose(pipe.release());
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// `text` in single quotes, for the shell.
std::string Quoted(const std::string& text) {
  std::string out = "'";
  out += text;
  out += "'";
  return out;
}

// `n` lines of statements (each one line long).
std::string Statements(int n, const std::string& text = "  ++x;\n") {
  std::string out;
  for (int i = 0; i < n; ++i) out += text;
  return out;
}

class FunctionLengths : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!HavePython()) GTEST_SKIP() << "skipped: python3 not found";
  }
  std::string Write(const std::string& name, const std::string& text) {
    const auto path = dir_ / name;
    testing::WriteText(path, text);
    return path.string();
  }
  testing::TempDir dir_;
};

TEST_F(FunctionLengths, ListsALongFunctionWithItsLineAndLength) {
  // Long spans lines 4 (its name) to 90 (its closing brace): 87 lines; Short is one line.
  const std::string path =
      Write("a.cpp", "namespace n {\nint Short() { return 1; }\n\nvoid Long() {\n" +
                         Statements(85) + "}\n}  // namespace n\n");
  const CheckerRun r = RunChecker(Quoted(path));
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_EQ(r.out, path + ":4 Long 87\n");
}

TEST_F(FunctionLengths, AllowListAndLimit) {
  const std::string path =
      Write("a.cpp", "void Long(int a,\n          int b) {\n" + Statements(20) + "}\n");
  EXPECT_EQ(RunChecker(Quoted(path)).code, 0);  // 23 lines, under the default 80
  const CheckerRun limited = RunChecker("--max-lines 22 " + Quoted(path));
  EXPECT_EQ(limited.code, 1);
  EXPECT_EQ(limited.out, path + ":1 Long 23\n");
  const CheckerRun allowed = RunChecker("--max-lines 22 --allow Other,Long " + Quoted(path));
  EXPECT_EQ(allowed.code, 0);
  EXPECT_EQ(allowed.out, path + ":1 Long 23 (allowed)\n");
  EXPECT_EQ(RunChecker("--max-lines 23 " + Quoted(path)).code, 0);
  EXPECT_EQ(RunChecker("--max-lines 0 " + Quoted(path)).code, 2);
  EXPECT_EQ(RunChecker(Quoted((dir_ / "absent.cpp").string())).code, 2);
}

TEST_F(FunctionLengths, BracesInCommentsAndLiteralsDoNotCount) {
  // Each closing brace hidden here would end Long early.
  const std::string body =
      "  // }\n  /* } */\n  const char* s = \"}\\\"}\";\n  char c = '}';\n"
      "  const char* r = R\"x(} \" })x\";\n  int big = 1'000'000;\n"
      "#define CLOSE }\n";
  const std::string path = Write("a.cpp", "void Long() {\n" + body + Statements(10) +
                                              "}\nvoid After() {\n" + Statements(5) + "}\n");
  const CheckerRun r = RunChecker("--max-lines 5 " + Quoted(path));
  EXPECT_EQ(r.out, path + ":1 Long 19\n" + path + ":20 After 7\n");
}

TEST_F(FunctionLengths, LambdasAndLocalClassesCountInsideTheirFunction) {
  const std::string path =
      Write("a.cpp", "int Outer() {\n  auto f = [](int v) {\n" + Statements(5) +
                         "  };\n  struct Local { int Get() { return 1; } };\n  return f(1);\n}\n");
  const CheckerRun r = RunChecker("--max-lines 3 " + Quoted(path));
  EXPECT_EQ(r.out, path + ":1 Outer 11\n");
}

TEST_F(FunctionLengths, MembersAreMeasuredOneByOne) {
  // A class body is a scope, not a function; a constructor's brace-initialised member is part
  // of its head, not its body.
  const std::string path =
      Write("a.cpp", "class Box {\n public:\n  Box(int a) : a_(a), b_{a} {\n" + Statements(4) +
                         "  }\n  int Get() const {\n" + Statements(4) + "    return a_;\n  }\n\n" +
                         " private:\n  int a_, b_;\n};\nBox::Box() {\n" + Statements(4) + "}\n");
  const CheckerRun r = RunChecker("--max-lines 3 " + Quoted(path));
  EXPECT_EQ(r.out, path + ":3 Box::Box 6\n" + path + ":9 Box::Get 7\n" + path + ":20 Box::Box 6\n");
}

TEST_F(FunctionLengths, ALambdaInAnInitializerListBelongsToTheConstructor) {
  // Box::Box spans lines 1 (its name) to 10 (its closing brace): the lambda that initialises t_
  // is neither a function of its own nor the end of the constructor's head.
  const std::string path =
      Write("a.cpp", "Box::Box(int a)\n    : a_(a), t_([&] {\n" + Statements(3) +
                         "        return 1;\n      }()) {\n" + Statements(2) + "}\n");
  const CheckerRun r = RunChecker("--max-lines 3 " + Quoted(path));
  EXPECT_EQ(r.out, path + ":1 Box::Box 10\n");
}

TEST_F(FunctionLengths, DataIsNoFunction) {
  const std::string path =
      Write("a.cpp", "namespace {\nconst int kTable[] = {\n" + Statements(10, "  1,\n") +
                         "};\nenum class Kind {\n" + Statements(10, "  kA,\n") + "};\n" +
                         "const Pair kPair{\n" + Statements(10, "  1,\n") + "};\n" +
                         "template <class T>\nT Twice(T t) {\n" + Statements(3) +
                         "  return t;\n}\n" + "extern \"C\" {\nint CFunction() {\n" +
                         Statements(3) + "  return 0;\n}\n}\n}\n");
  const CheckerRun r = RunChecker("--max-lines 3 " + Quoted(path));
  EXPECT_EQ(r.out, path + ":39 Twice 6\n" + path + ":46 CFunction 6\n");
}

TEST_F(FunctionLengths, SearchesFoldersForCppFiles) {
  Write("b.cpp", "void B() {\n" + Statements(3) + "}\n");
  Write("a.h", "void H() {\n" + Statements(3) + "}\n");
  const CheckerRun r = RunChecker("--max-lines 3 " + Quoted(dir_.path().string()));
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.out, (dir_ / "b.cpp").string() + ":1 B 5\n");
}

}  // namespace
}  // namespace fungraph
