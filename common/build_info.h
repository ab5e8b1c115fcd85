#pragma once
// Where a binary came from, for provenance: the commit and the build it was made in, printed by
// every binary's --version and logged first by every process (bench scripts record it beside
// their results).

#include <CLI/CLI.hpp>
#include <string>
#include <string_view>

namespace socnav::common {

// The commit the binary was built from (12 hex digits, "-dirty" when the tree had uncommitted
// changes to tracked files), or "unknown" when the source was not a git checkout.
std::string_view BuildCommit();

// The build folder's name (the preset's for the presets: release, debug-asan, fuzz), then the
// CMake build type, e.g. "release (Release)".
std::string_view BuildPreset();

// "<program> <project version>, commit <BuildCommit>, build <BuildPreset>": what --version prints.
std::string BuildInfoLine(std::string_view program);

// Adds --version to `app`: prints BuildInfoLine for the program `argv0` names, exits 0.
void AddVersionFlag(CLI::App* app, const char* argv0);

}  // namespace socnav::common
