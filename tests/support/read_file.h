#pragma once
// The whole text of a file, for tests that check what a process or a report wrote, and the tails
// of the process logs under a directory, for a failing test's message.

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

namespace socnav::test_support {

// The bytes of `path` as a string; "" when it cannot be opened.
inline std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The last `bytes` bytes of every process log under `dir` (at any depth: *.log files in a logs/
// directory, as launch.sh and the test clusters write them, and *.out files), in path order, each
// under a line naming it; "" when there is none.
inline std::string LogTails(const std::filesystem::path& dir, std::size_t bytes = 3000) {
  std::vector<std::filesystem::path> logs;
  std::error_code error;
  for (std::filesystem::recursive_directory_iterator it(dir, error), end; !error && it != end;
       it.increment(error)) {
    std::error_code gone;  // a file removed while listed is left out
    const std::filesystem::path& path = it->path();
    const bool in_logs = path.extension() == ".log" && path.parent_path().filename() == "logs";
    if ((in_logs || path.extension() == ".out") && it->is_regular_file(gone)) logs.push_back(path);
  }
  std::sort(logs.begin(), logs.end());
  std::string text;
  for (const std::filesystem::path& log : logs) {
    const std::string all = ReadText(log);
    text += "\n---- " + log.string() + " (last " + std::to_string(bytes) + " bytes)\n" +
            all.substr(all.size() > bytes ? all.size() - bytes : 0);
  }
  return text;
}

}  // namespace socnav::test_support
