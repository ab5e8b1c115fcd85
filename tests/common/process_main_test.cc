// What every process main shares: command-line parsing and its exit codes, config loading with
// its overrides and errors, failure reporting and the --duration-s stop condition.
#include "common/process/process_main.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/config_loader.h"
#include "tests/support/wait_until.h"

namespace socnav::common::process {
namespace {

using ::testing::HasSubstr;

const std::string kSmoke = std::string(SOCNAV_SOURCE_DIR) + "/deploy/configs/smoke.textproto";

// Parses `args` (after the program name) with the common options and the run dir option.
std::optional<int> Parse(std::vector<std::string> args, CommonOptions* options) {
  CLI::App app{"test"};
  AddCommonOptions(&app, options, "run directory");
  args.insert(args.begin(), "socnav-test");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  return ParseCommandLine(&app, static_cast<int>(argv.size()), argv.data());
}

TEST(ProcessMain, CommonOptionsParseAndUsageErrorsGiveTheBadConfigCode) {
  CommonOptions options;
  EXPECT_EQ(Parse({"--config", kSmoke, "--domain", "7", "--duration-s", "2.5"}, &options),
            std::nullopt);
  EXPECT_EQ(options.config_path, kSmoke);
  EXPECT_EQ(options.domain, 7);
  EXPECT_DOUBLE_EQ(options.duration_s, 2.5);
  CommonOptions missing;
  EXPECT_EQ(Parse({}, &missing), kExitBadConfig);  // --config is required
  CommonOptions out_of_range;
  EXPECT_EQ(Parse({"--config", kSmoke, "--domain", "300"}, &out_of_range), kExitBadConfig);
  CommonOptions help;
  EXPECT_EQ(Parse({"--help"}, &help), kExitOk);
}

TEST(ProcessMain, LoadProcessConfigAppliesTheDomainAndDefaultRunDir) {
  CommonOptions options;
  options.config_path = kSmoke;
  options.domain = 42;
  const std::optional<config::Config> cfg = LoadProcessConfig("socnav-test", &options);
  ASSERT_TRUE(cfg.has_value());
  EXPECT_EQ(cfg->dds().domain_id(), 42u);
  const config::Config file = LoadConfig(kSmoke);
  EXPECT_EQ(options.run_dir, file.run().output_dir() + "/" + file.run().name());

  CommonOptions explicit_dir;
  explicit_dir.config_path = kSmoke;
  explicit_dir.run_dir = "/tmp/somewhere";
  ASSERT_TRUE(LoadProcessConfig("socnav-test", &explicit_dir).has_value());
  EXPECT_EQ(explicit_dir.run_dir, "/tmp/somewhere");
  EXPECT_EQ(LoadConfig(kSmoke).dds().domain_id(), file.dds().domain_id());
}

TEST(ProcessMain, BadConfigsAndFailedChecksAreReportedWithTheProcessName) {
  CommonOptions missing;
  missing.config_path = "/nonexistent/socnav.textproto";
  testing::internal::CaptureStderr();
  EXPECT_FALSE(LoadProcessConfig("socnav-test", &missing).has_value());
  std::string err = testing::internal::GetCapturedStderr();
  EXPECT_THAT(err, HasSubstr("socnav-test: bad config: "));
  EXPECT_THAT(err, HasSubstr("/nonexistent/socnav.textproto"));

  CommonOptions checked;
  checked.config_path = kSmoke;
  testing::internal::CaptureStderr();
  EXPECT_FALSE(LoadProcessConfig("socnav-test", &checked, [](const config::Config&) {
                 throw ConfigError("encoder.kind: not for this process");
               }).has_value());
  err = testing::internal::GetCapturedStderr();
  EXPECT_THAT(err, HasSubstr("socnav-test: bad config: encoder.kind: not for this process"));
}

TEST(ProcessMain, RunReportingFailurePassesTheCodeOnAndReportsExceptions) {
  EXPECT_EQ(RunReportingFailure("socnav-test", [] { return kExitNoDomain; }), kExitNoDomain);
  testing::internal::CaptureStderr();
  EXPECT_EQ(
      RunReportingFailure("socnav-test", []() -> int { throw std::runtime_error("disk on fire"); }),
      kExitFailure);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "socnav-test: disk on fire\n");
}

TEST(ProcessMain, StopConditionEndsAfterItsDuration) {
  const StopCondition unlimited(0.0);
  EXPECT_FALSE(unlimited());
  EXPECT_EQ(unlimited.duration(), std::chrono::nanoseconds(0));
  // Not before its duration: an hour is not over in this test, however slow the machine.
  const StopCondition hour(3600.0);
  EXPECT_EQ(hour.duration(), std::chrono::hours(1));
  EXPECT_FALSE(hour());
  // Once its duration is over: it comes true, and not before 50 ms have passed since it started
  // (which is after `made`).
  const auto made = std::chrono::steady_clock::now();
  const StopCondition short_run(0.05);
  EXPECT_EQ(short_run.duration(), std::chrono::milliseconds(50));
  ASSERT_TRUE(test_support::WaitUntil([&] { return short_run(); }, std::chrono::seconds(60)))
      << "a 50 ms stop condition did not end within a minute";
  EXPECT_GE(std::chrono::steady_clock::now() - made, std::chrono::milliseconds(50))
      << "it ended before its duration";
  EXPECT_FALSE(unlimited());
  EXPECT_FALSE(hour());
}

}  // namespace
}  // namespace socnav::common::process
