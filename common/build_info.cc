#include "common/build_info.h"

#include <fmt/format.h>

#include "common/build_info_values.h"

namespace socnav::common {

std::string_view BuildCommit() { return build_values::kCommit; }

std::string_view BuildPreset() { return build_values::kPreset; }

std::string BuildInfoLine(std::string_view program) {
  return fmt::format("{} {}, commit {}, build {}", program, build_values::kVersion, BuildCommit(),
                     BuildPreset());
}

void AddVersionFlag(CLI::App* app, const char* argv0) {
  const std::string_view path = argv0 == nullptr ? "socnav" : argv0;
  const std::size_t slash = path.rfind('/');
  const std::string_view program = slash == std::string_view::npos ? path : path.substr(slash + 1);
  app->set_version_flag("--version", BuildInfoLine(program), "print the commit and build, exit");
}

}  // namespace socnav::common
