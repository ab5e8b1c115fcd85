#pragma once
// A deploy/launch.sh child for tests over the built binaries (SOCNAV_BUILD_DIR) with the smoke
// config, and the run directory's `pids` file it writes.

#include <signal.h>

#include <cstddef>
#include <cstdint>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "tests/integration/process_util.h"

namespace socnav::integration {

// The "<process> <pid>" lines of run_dir/pids, in order.
inline std::vector<std::pair<std::string, pid_t>> ReadPids(const std::string& run_dir) {
  std::vector<std::pair<std::string, pid_t>> pids;
  std::ifstream in(run_dir + "/pids");
  std::string name;
  pid_t pid = 0;
  while (in >> name >> pid) pids.emplace_back(name, pid);
  return pids;
}

// The PIDs `name` was started with, in order.
inline std::vector<pid_t> PidsOf(const std::string& run_dir, const std::string& name) {
  std::vector<pid_t> out;
  for (const auto& [n, pid] : ReadPids(run_dir)) {
    if (n == name) out.push_back(pid);
  }
  return out;
}

// How many times `text` occurs in `log`.
inline std::size_t Count(const std::string& log, const std::string& text) {
  std::size_t n = 0;
  for (std::size_t at = log.find(text); at != std::string::npos; at = log.find(text, at + 1)) ++n;
  return n;
}

// A launch.sh child whose output goes to dir/launch.out; on destruction it and every process in
// the run's pids file still running are SIGKILLed (they are this test's processes).
class Launch {
 public:
  // `config_extra` is appended to the smoke config; output goes to dir/`output`.
  Launch(const std::string& dir, const std::string& run_dir, uint32_t domain,
         const std::vector<std::string>& extra, const std::string& config_extra = "",
         const std::string& output = "launch.out")
      : run_dir_(run_dir),
        output_(dir + "/" + output),
        child_(Args(dir, run_dir, domain, extra, config_extra), output_) {}
  ~Launch() {
    child_.Signal(SIGKILL);
    child_.Wait();
    for (const auto& [name, pid] : ReadPids(run_dir_)) {
      if (name != "launch" && Alive(pid)) kill(pid, SIGKILL);
    }
  }

  ChildProcess& child() { return child_; }
  std::string output() const { return ReadFile(output_); }

 private:
  static std::vector<std::string> Args(const std::string& dir, const std::string& run_dir,
                                       uint32_t domain, const std::vector<std::string>& extra,
                                       const std::string& config_extra) {
    std::vector<std::string> args = {std::string(SOCNAV_SOURCE_DIR) + "/deploy/launch.sh",
                                     "--config",
                                     WriteSmokeConfig(dir, config_extra),
                                     "--build-dir",
                                     SOCNAV_BUILD_DIR,
                                     "--run-dir",
                                     run_dir,
                                     "--domain",
                                     std::to_string(domain),
                                     "--actors",
                                     "2"};
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }

  std::string run_dir_;
  std::string output_;
  ChildProcess child_;
};

}  // namespace socnav::integration
