#pragma once
// A cluster of socnav processes for multi-process tests: a scratch run directory with one config
// that every process reads, processes started with the common flags on one loopback domain,
// their logs for failure messages, and the cluster-wide maxima and minima of their Stats.

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "common/dds/cyclone_config.h"
#include "tests/support/child_process.h"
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
  // A fresh run directory `dir` (removed first) with logs/ and config.textproto = `config_text`,
  // for processes on `domain`.
  TestCluster(const std::string& dir, const std::string& config_text, uint32_t domain)
      : dir_(dir), config_(dir + "/config.textproto"), domain_(domain) {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir + "/logs");
    std::ofstream(config_) << config_text;
  }

  // Starts `binary` with --config, --domain and `extra`; its log is logs/<name>.log.
  std::unique_ptr<ChildProcess> Start(const std::string& binary, const std::string& name,
                                      std::vector<std::string> extra = {}) const {
    std::vector<std::string> args = {binary, "--config", config_, "--domain",
                                     std::to_string(domain_)};
    args.insert(args.end(), extra.begin(), extra.end());
    return std::make_unique<ChildProcess>(args, dir_ + "/logs/" + name + ".log");
  }

  const std::string& dir() const { return dir_; }
  const std::string& config_path() const { return config_; }

 private:
  std::string dir_;
  std::string config_;
  uint32_t domain_;
};

}  // namespace socnav::test_support
