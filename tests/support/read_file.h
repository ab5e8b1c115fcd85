#pragma once
// The whole text of a file, for tests that check what a process or a report wrote.

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace socnav::test_support {

// The bytes of `path` as a string; "" when it cannot be opened.
inline std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace socnav::test_support
