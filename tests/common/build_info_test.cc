// Provenance (common/build_info.h): the commit a binary reports is the checkout's, and every
// binary's --version prints it with the build it came from.

#include "common/build_info.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <regex>
#include <string>
#include <utility>

namespace socnav::common {
namespace {

// What `command` prints on stdout and its exit status.
std::pair<std::string, int> RunCommand(const std::string& command) {
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return {"", -1};
  std::string out;
  char buf[512];
  while (fgets(buf, sizeof buf, pipe) != nullptr) out += buf;
  const int status = pclose(pipe);
  return {out, WIFEXITED(status) ? WEXITSTATUS(status) : -1};
}

TEST(BuildInfo, TheCommitIsTheCheckoutsHead) {
  const auto [head, status] =
      RunCommand(std::string("git -C ") + SOCNAV_SOURCE_DIR + " rev-parse --short=12 HEAD");
  ASSERT_EQ(status, 0) << "the tests run from a git checkout";
  const std::string commit(BuildCommit());
  EXPECT_TRUE(std::regex_match(commit, std::regex("[0-9a-f]{12}(-dirty)?"))) << commit;
  EXPECT_EQ(commit.substr(0, 12), head.substr(0, 12))
      << "the binaries were built from another commit than the checkout's: rebuild before ctest";
}

TEST(BuildInfo, TheLineNamesProgramVersionCommitAndBuild) {
  EXPECT_EQ(BuildInfoLine("socnav-x"), "socnav-x 0.1.0, commit " + std::string(BuildCommit()) +
                                           ", build " + std::string(BuildPreset()));
  EXPECT_TRUE(std::regex_match(std::string(BuildPreset()), std::regex("[^ ]+ \\([A-Za-z]*\\)")))
      << BuildPreset();
}

TEST(BuildInfo, EveryKindOfBinaryPrintsItWithVersionAndExitsZero) {
  for (const char* binary : {SOCNAV_CONFIG_BIN, SOCNAV_REPLAY_BIN, SOCNAV_SIM_BIN}) {
    const std::string path(binary);
    const std::string name = path.substr(path.rfind('/') + 1);
    const auto [out, status] = RunCommand(path + " --version 2>&1");
    EXPECT_EQ(status, 0) << out;
    EXPECT_EQ(out, BuildInfoLine(name) + "\n");
  }
}

}  // namespace
}  // namespace socnav::common
