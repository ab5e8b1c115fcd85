#pragma once
// Scratch directories for tests, under the test temp dir (TEST_TMPDIR, else /tmp):
// socnav_<scope>_<name>_<Suite.Test>, so that ctest's parallel processes, one per test, never
// share one (outside a test, in a suite's set-up, the process id stands for the test).

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>

namespace socnav::test_support {

// "<Suite>.<Test>" of the running test with '/' made '_', else "pid<N>" outside any test.
inline std::string RunningTestTag() {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  if (info == nullptr) return "pid" + std::to_string(::getpid());
  std::string tag = std::string(info->test_suite_name()) + "." + info->name();
  std::replace(tag.begin(), tag.end(), '/', '_');
  return tag;
}

// The path of socnav_<scope>_<name>_<RunningTestTag()> under the test temp dir, with nothing
// there (what was is removed), for code that must create it itself.
inline std::filesystem::path ClearedDir(const std::string& scope, const std::string& name) {
  const std::filesystem::path dir =
      (std::filesystem::path(::testing::TempDir()) /
       ("socnav_" + scope + "_" + name + "_" + RunningTestTag()))
          .lexically_normal();
  std::filesystem::remove_all(dir);
  return dir;
}

// ClearedDir(scope, name), created empty.
inline std::filesystem::path FreshDir(const std::string& scope, const std::string& name) {
  const std::filesystem::path dir = ClearedDir(scope, name);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace socnav::test_support
