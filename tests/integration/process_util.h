#pragma once
// Helpers for tests that start socnav processes: a fork/exec child with its output in a file,
// polling with a deadline, liveness of a PID, the smoke config with test overrides, files.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

namespace socnav::integration {

// The whole of file `path` ("" when it cannot be read).
inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A fresh, empty directory under the test temp dir.
inline std::string FreshDir(const std::string& name) {
  const std::string dir =
      (std::filesystem::path(::testing::TempDir()) / ("socnav_integration_" + name))
          .lexically_normal()
          .string();
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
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

// Polls `done` every 20 ms until it holds or `timeout` passes; whether it held.
inline bool WaitUntil(const std::function<bool()>& done,
                      std::chrono::nanoseconds timeout = std::chrono::seconds(60)) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return done();
}

// Whether process `pid` exists and has not exited (a zombie counts as gone).
inline bool Alive(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(stat, line)) return false;
  const std::size_t close = line.rfind(')');
  return close != std::string::npos && close + 2 < line.size() && line[close + 2] != 'Z';
}

// A child started by fork/exec with stdout and stderr appended to `output`; SIGKILLed and reaped
// if still running when this goes.
class Child {
 public:
  Child(const std::vector<std::string>& args, const std::string& output) {
    pid_ = fork();
    if (pid_ == 0) {
      if (freopen(output.c_str(), "a", stdout) == nullptr) _exit(126);
      dup2(fileno(stdout), fileno(stderr));
      std::vector<char*> argv;
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
  }
  ~Child() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  // Sends `signal` to the child (while it has not been reaped).
  void Signal(int signal) const {
    if (pid_ > 0) kill(pid_, signal);
  }

  // Its wait status once it has exited; nothing after `timeout` (it keeps running then) or when it
  // was reaped before.
  std::optional<int> Wait(std::chrono::nanoseconds timeout = std::chrono::seconds(60)) {
    if (pid_ <= 0) return std::nullopt;
    int status = 0;
    const bool exited = WaitUntil([&] { return waitpid(pid_, &status, WNOHANG) == pid_; }, timeout);
    if (!exited) return std::nullopt;
    pid_ = -1;
    return status;
  }

  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
};

// The exit code of wait status `status`, or -1 when the process did not exit normally.
inline int ExitCode(const std::optional<int>& status) {
  return status && WIFEXITED(*status) ? WEXITSTATUS(*status) : -1;
}

}  // namespace socnav::integration
