#pragma once
// Running a command line as a user would, for tests of what a binary prints and how it exits.

#include <cstdio>
#include <string>
#include <utility>

namespace socnav::test_support {

// Runs `command` through /bin/sh with its stderr joined to its stdout; everything it printed and
// its wait status (-1 when the shell could not be started).
inline std::pair<std::string, int> RunCommand(const std::string& command) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return {"", -1};
  std::string out;
  char buf[4096];
  while (const std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  return {out, pclose(pipe)};
}

}  // namespace socnav::test_support
