#pragma once
// Scratch directories for tests, under the test temp dir (TEST_TMPDIR, else /tmp):
// socnav_<scope>_<name>, scope naming the test suite so names need only differ within it.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace socnav::test_support {

// The path of socnav_<scope>_<name> under the test temp dir, with nothing there (what was is
// removed), for code that must create it itself.
inline std::filesystem::path ClearedDir(const std::string& scope, const std::string& name) {
  const std::filesystem::path dir =
      (std::filesystem::path(::testing::TempDir()) / ("socnav_" + scope + "_" + name))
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
