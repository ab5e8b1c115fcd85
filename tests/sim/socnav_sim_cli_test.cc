// Runs the socnav-sim binary as a user would and checks its exit codes, messages and files.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "tests/support/child_process.h"
#include "tests/support/run_command.h"
#include "tests/support/scratch_dir.h"

namespace {

using ::testing::HasSubstr;

struct Result {
  int exit_code;
  std::string output;
};

Result RunSim(const std::string& args) {
  const auto [output, status] =
      socnav::test_support::RunCommand(std::string(SOCNAV_SIM_BIN) + " " + args);
  return {socnav::test_support::ExitCode(status), output};
}

TEST(SocnavSimCli, BadConfigExits2NamingFileLineAndField) {
  const std::string dir = socnav::test_support::FreshDir("sim", "cli_bad");
  const std::string path = dir + "/bad.textproto";
  std::ofstream(path) << "sim {\n  step_s: 0.1\n}\nlaser {\n  beams: -3\n}\n";
  Result r = RunSim("--config " + path + " --out " + dir + "/out");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_THAT(r.output, HasSubstr(path + ":5:"));
  EXPECT_THAT(r.output, HasSubstr("beams"));

  std::ofstream(path) << "laser { beams: 0 }\n";
  r = RunSim("--config " + path);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.output, HasSubstr(path + ":1:9: laser.beams: 0 is below the minimum 1"));
}

TEST(SocnavSimCli, UnknownOptionsAndMissingFilesExit2) {
  EXPECT_EQ(RunSim("--config /nonexistent.textproto").exit_code, 2);
  EXPECT_EQ(RunSim("--frobnicate").exit_code, 2);
  EXPECT_EQ(RunSim("--config x --scenario nowhere").exit_code, 2);
}

TEST(SocnavSimCli, SmokeRunWritesTableCsvAndPngs) {
  const std::string out = (socnav::test_support::FreshDir("sim", "cli_smoke") / "run").string();
  const Result r =
      RunSim("--config " + std::string(SOCNAV_SOURCE_DIR) +
             "/deploy/configs/smoke.textproto --scenario all --episodes 1 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : {"passing", "towards", "crossing", "random"}) {
    EXPECT_THAT(r.output, HasSubstr(name));
    EXPECT_TRUE(std::filesystem::exists(out + "/png/" + name + "_ep00_trajectories.png")) << name;
  }
  EXPECT_THAT(r.output, HasSubstr("safety"));
  for (const char* file : {"results.txt", "results.csv", "episodes.csv", "config.textproto"}) {
    EXPECT_GT(std::filesystem::file_size(out + "/" + file), 0u) << file;
  }
}

}  // namespace
