#pragma once
// Whole text files in one call, for the reports every tool writes (tables, CSVs, markdown).

#include <string>

namespace socnav::common {

// Writes `text` to `path`, replacing the file (appending to it with `append`). Throws
// std::runtime_error "<path>: cannot write" when it cannot.
void WriteTextFile(const std::string& path, const std::string& text, bool append = false);

// The whole of file `path`. Throws std::runtime_error "<path>: cannot read" when it cannot.
std::string ReadTextFile(const std::string& path);

}  // namespace socnav::common
