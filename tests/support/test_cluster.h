#pragma once
// A cluster of socnav processes for multi-process tests: a scratch run directory with one config
// that every process reads, processes started with the common flags on one loopback domain,
// their logs for failure messages, stopping them all with their exit statuses checked, and the
// cluster-wide maxima and minima of their Stats.

#include <signal.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "common/dds/cyclone_config.h"
#include "tests/support/child_process.h"
#include "tests/support/identities.h"
#include "tests/support/stats_watcher.h"

namespace socnav::test_support {

// The newest value of `name` over the processes of `role` (max), or -1 when none reports it.
inline double MaxOf(const ClusterStats& stats, const std::string& role, const std::string& name) {
  double best = -1.0;
  for (const auto& [process, p] : stats) {
    if (p.role == role) best = std::max(best, p.Get(name));
  }
  return best;
}

// The smallest value of `name` over the processes of `role`, or -1 when fewer than
// `expected_processes` of that role report.
inline double MinOf(const ClusterStats& stats, const std::string& role, const std::string& name,
                    std::size_t expected_processes) {
  std::size_t seen = 0;
  double least = 1e300;
  for (const auto& [process, p] : stats) {
    if (p.role != role) continue;
    ++seen;
    least = std::min(least, p.Get(name));
  }
  return seen >= expected_processes ? least : -1.0;
}

// Loopback Cyclone options for the test's own participant on `domain`.
inline common::dds::CycloneOptions TestDomainOptions(uint32_t domain) {
  common::dds::CycloneOptions options;
  options.domain_id = domain;
  options.receive_buffer_bytes = std::min<uint64_t>(
      2ull << 20, common::dds::GrantableReceiveBuffer(common::dds::ReadRmemMax()));
  return options;
}

// The last 3000 bytes of every process's log, for a failing assertion's message.
inline std::string Logs(const std::vector<ChildProcess*>& processes) {
  std::string text;
  for (const ChildProcess* p : processes) {
    const std::string log = p->Log();
    text += "---- " + p->log_path() + " (last 3000 bytes)\n" +
            log.substr(log.size() > 3000 ? log.size() - 3000 : 0);
  }
  return text;
}

class TestCluster {
 public:
  // A fresh run directory `dir` (removed first) with logs/ and config.textproto = `config_text`
  // plus the run's weights keys in dir/keys (as launch.sh makes them), for processes on `domain`.
  TestCluster(const std::string& dir, const std::string& config_text, uint32_t domain)
      : dir_(dir), config_(dir + "/config.textproto"), domain_(domain) {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir + "/logs");
    std::ofstream(config_) << config_text << WeightsKeysOverlay(dir);
  }

  // Starts `binary` with --config, --domain and `extra`; its log is logs/<name>.log.
  std::unique_ptr<ChildProcess> Start(const std::string& binary, const std::string& name,
                                      std::vector<std::string> extra = {}) const {
    std::vector<std::string> args = {binary, "--config", config_, "--domain",
                                     std::to_string(domain_)};
    args.insert(args.end(), extra.begin(), extra.end());
    return std::make_unique<ChildProcess>(args, dir_ + "/logs/" + name + ".log");
  }

  // Starts like Start and keeps the process, so that Logs and StopAll cover it.
  ChildProcess* Launch(const std::string& binary, const std::string& name,
                       std::vector<std::string> extra = {}) {
    launched_.push_back(Start(binary, name, std::move(extra)));
    return launched_.back().get();
  }

  // The logs of every launched process (as test_support::Logs).
  std::string Logs() const {
    std::vector<ChildProcess*> all;
    for (const auto& p : launched_) all.push_back(p.get());
    return test_support::Logs(all);
  }

  // SIGTERMs every launched process that still runs, newest first, and checks every one's exit
  // status (also of those that exited before): "" when all exited with 0, else for each that did
  // not its log path, wait status and log.
  std::string StopAll() {
    std::string failures;
    for (auto it = launched_.rbegin(); it != launched_.rend(); ++it) {
      ChildProcess& p = **it;
      const int status = p.Running() ? p.Stop(SIGTERM) : p.status();
      if (ExitCode(status) == 0) continue;
      failures += p.log_path() + " status " + std::to_string(status) + "\n" + p.Log();
    }
    return failures;
  }

  const std::string& dir() const { return dir_; }
  const std::string& config_path() const { return config_; }

 private:
  std::string dir_;
  std::string config_;
  uint32_t domain_;
  std::vector<std::unique_ptr<ChildProcess>> launched_;
};

}  // namespace socnav::test_support
