#pragma once
// Helpers for tests that start socnav processes: liveness of a PID, the smoke config with test
// overrides, files; children and polling come from tests/support.

#include <gtest/gtest.h>
#include <sys/types.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/support/child_process.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/wait_until.h"

namespace socnav::integration {

using test_support::ChildProcess;
using test_support::ExitCode;
using test_support::FreshDir;
using test_support::WaitUntil;

// The whole of file `path` ("" when it cannot be read).
inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// deploy/configs/smoke.textproto plus a 2 MB DDS receive buffer (what net.core.rmem_max allows
// on CI hosts) and `extra` text, written to dir/smoke.textproto; returns its path.
inline std::string WriteSmokeConfig(const std::string& dir, const std::string& extra = "") {
  const std::string path = dir + "/smoke.textproto";
  std::ofstream(path) << ReadFile(std::string(SOCNAV_SOURCE_DIR) +
                                  "/deploy/configs/smoke.textproto")
                      << "dds { receive_buffer_mb: 2 }\n"
                      << extra;
  return path;
}

// Whether process `pid` exists and has not exited (a zombie counts as gone).
inline bool Alive(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return false;
  const std::size_t close = line.rfind(')');
  return close != std::string::npos && close + 2 < line.size() && line[close + 2] != 'Z';
}

}  // namespace socnav::integration
