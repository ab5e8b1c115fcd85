// Provenance (common/build_info.h): the commit a binary reports is the checkout's, and every
// binary's --version prints it with the build it came from.

#include "common/build_info.h"

#include <gtest/gtest.h>

#include <regex>
#include <string>

#include "tests/support/child_process.h"
#include "tests/support/run_command.h"

namespace socnav::common {
namespace {

using test_support::ExitCode;
using test_support::RunCommand;

TEST(BuildInfo, TheCommitIsTheCheckoutsHead) {
  const auto [head, status] =
      RunCommand(std::string("git -C ") + SOCNAV_SOURCE_DIR + " rev-parse --short=12 HEAD");
  ASSERT_EQ(ExitCode(status), 0) << "the tests run from a git checkout";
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
    const auto [out, status] = RunCommand(path + " --version");
    EXPECT_EQ(ExitCode(status), 0) << out;
    EXPECT_EQ(out, BuildInfoLine(name) + "\n");
  }
}

}  // namespace
}  // namespace socnav::common
