#pragma once
// What every socnav process main shares: the common command-line options and exit codes, config
// loading, the DDS domain, the stop signals and the --duration-s deadline.

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "common/dds/participant.h"
#include "idl/config.pb.h"

namespace socnav::common::process {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;    // runtime failure, unusable files
inline constexpr int kExitBadConfig = 2;  // bad config or command line
inline constexpr int kExitNoDomain = 3;   // the DDS domain could not be created

// The options every socnav process takes.
struct CommonOptions {
  std::string config_path;
  std::string run_dir;  // empty: <run.output_dir>/<run.name> once the config is loaded
  int64_t domain = -1;  // -1: dds.domain_id of the config
  double duration_s = 0.0;
};

// Adds --config (required), --domain, --duration-s and, when `run_dir_help` is not empty,
// --run-dir to `app`, all writing into `options`.
void AddCommonOptions(CLI::App* app, CommonOptions* options, const std::string& run_dir_help);

// Adds --version (common/build_info.h), then parses the command line; returns the exit code to
// leave with now (0 after --help or --version, kExitBadConfig after a usage error, CLI11's message
// printed) or nullopt to go on.
std::optional<int> ParseCommandLine(CLI::App* app, int argc, char** argv);

// Loads --config, runs `check` on it (it may throw ConfigError or std::runtime_error), applies
// --domain and fills an empty run_dir; on failure prints "<process>: bad config: <why>" to stderr
// and returns nullopt (leave with kExitBadConfig).
std::optional<config::Config> LoadProcessConfig(
    const std::string& process, CommonOptions* options,
    const std::function<void(const config::Config&)>& check = {});

// The DDS Security role of `process` ("socnav-learner" -> "learner"): the directory of its
// identity under dds.security.directory.
std::string SecurityRole(const std::string& process);

// Opens the DDS domain `cfg` names, as SecurityRole(process) when dds.security is set; on failure
// prints "<process>: <why>" to stderr and returns nullptr (leave with kExitNoDomain).
std::unique_ptr<dds::Domain> OpenProcessDomain(const std::string& process,
                                               const config::Config& cfg);

// Applies common/process/malloc_tuning.h's settings and returns the line saying what was done
// (for the process log once it runs; a bad config must still print one line only); call it first
// in main. `mmap_from_bytes` as TuneMallocForLargeBuffers takes it.
std::string TuneMalloc(std::size_t mmap_from_bytes = 0);

// Makes SIGINT and SIGTERM raise the returned flag (one flag per process).
const std::atomic<bool>& InstallStopSignals();

// Runs `body` and returns its exit code; an exception escaping it is printed as
// "<process>: <what>" to stderr and gives kExitFailure.
int RunReportingFailure(const std::string& process, const std::function<int()>& body);

// True once a stop signal arrived or `duration_s` (0: no limit) passed since construction.
class StopCondition {
 public:
  // Installs the stop signals and starts the clock.
  explicit StopCondition(double duration_s);
  // Whether the process should stop now.
  bool operator()() const;
  // The signal flag alone, for loops that take it and a duration themselves.
  const std::atomic<bool>& signal_flag() const { return signal_; }
  // --duration-s as a duration (zero: no limit).
  std::chrono::nanoseconds duration() const { return duration_; }

 private:
  const std::atomic<bool>& signal_;
  std::chrono::nanoseconds duration_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace socnav::common::process
