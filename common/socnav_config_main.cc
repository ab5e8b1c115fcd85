// socnav-config: prints fields of a config for scripts, loaded as every process loads it
// (overlays merged, defaults for what the file leaves unset, checks applied).
// Usage: socnav-config --config FILE --print-field PATH [--print-field PATH ...]
// Prints each PATH's value (common::FieldText) on its own line, in the order given.
// Exit codes: 0 printed; 2 bad command line, bad config or unknown field, with one line
// "socnav-config: <what is wrong>" on stderr and nothing on stdout.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>
#include <vector>

#include "common/build_info.h"
#include "common/config_field.h"
#include "common/config_loader.h"

int main(int argc, char** argv) {
  constexpr int kExitBadConfig = 2;
  CLI::App app{"socnav config: prints config fields (defaults included) for scripts"};
  socnav::common::AddVersionFlag(&app, argv[0]);
  std::string config_path;
  std::vector<std::string> paths;
  app.add_option("--config", config_path, "config file (text format, overlays merged)")->required();
  app.add_option("--print-field", paths,
                 "dotted field path, e.g. learner.publish_every; repeat for several")
      ->required();
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "socnav-config: %s\n", e.what());
    return kExitBadConfig;
  }
  std::string out;
  try {
    const socnav::config::Config cfg = socnav::common::LoadConfig(config_path);
    for (const std::string& path : paths) out += socnav::common::FieldText(cfg, path) + "\n";
  } catch (const socnav::common::ConfigError& e) {
    std::fprintf(stderr, "socnav-config: %s\n", e.what());
    return kExitBadConfig;
  }
  std::fputs(out.c_str(), stdout);
  return 0;
}
