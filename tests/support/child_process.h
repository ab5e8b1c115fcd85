#pragma once
// A child process for multi-process tests: started by fork/exec with its output in a log file,
// signalled and reaped by PID, killed (SIGKILL) and reaped if still running when this goes.

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "tests/support/wait_until.h"

namespace socnav::test_support {

// The exit code of wait status `status`, or -1 when the process did not exit normally.
inline int ExitCode(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : -1; }

// The exit code of an optional wait status; -1 when there is none (the process still runs).
inline int ExitCode(const std::optional<int>& status) { return status ? ExitCode(*status) : -1; }

class ChildProcess {
 public:
  // Starts args[0] with `args`, stdout and stderr appended to `log_path`.
  ChildProcess(std::vector<std::string> args, std::string log_path)
      : args_(std::move(args)), log_path_(std::move(log_path)) {
    pid_ = fork();
    if (pid_ == 0) {
      const int fd = open(log_path_.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (fd >= 0) {
        dup2(fd, STDOUT_FILENO);
        dup2(fd, STDERR_FILENO);
        close(fd);
      }
      std::vector<char*> argv;
      for (const std::string& a : args_) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(argv[0], argv.data());
      _exit(127);
    }
  }
  ~ChildProcess() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  // Sends `signal` to the child while it has not been reaped.
  void Signal(int signal) const {
    if (pid_ > 0) kill(pid_, signal);
  }

  // Sends `signal`, waits up to `grace` for the exit, then SIGKILLs; the wait status.
  int Stop(int signal, std::chrono::nanoseconds grace = std::chrono::seconds(20)) {
    Signal(signal);
    if (Wait(grace)) return status_;
    kill(pid_, SIGKILL);
    waitpid(pid_, &status_, 0);
    pid_ = -1;
    return status_;
  }

  // The wait status once the child has exited (at once if it was reaped before); nothing when it
  // still runs after `timeout`.
  std::optional<int> Wait(std::chrono::nanoseconds timeout = std::chrono::seconds(60)) {
    if (WaitUntil([this] { return !Running(); }, timeout)) return status_;
    return std::nullopt;
  }

  // Whether the child still runs (reaps it, keeping its status, once it has exited).
  bool Running() {
    if (pid_ <= 0) return false;
    if (waitpid(pid_, &status_, WNOHANG) == pid_) {
      pid_ = -1;
      return false;
    }
    return true;
  }

  // The wait status once the child has exited (after Running() returned false or Stop()).
  int status() const { return status_; }
  // The child's PID while it has not been reaped, else -1.
  pid_t pid() const { return pid_; }
  // The child's log so far.
  std::string Log() const {
    std::ifstream in(log_path_);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }
  const std::string& log_path() const { return log_path_; }

 private:
  std::vector<std::string> args_;
  std::string log_path_;
  pid_t pid_ = -1;
  int status_ = 0;
};

}  // namespace socnav::test_support
