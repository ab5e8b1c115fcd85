#include "common/process/process_main.h"

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <stdexcept>

#include "common/build_info.h"
#include "common/config_loader.h"
#include "common/dds/open_domain.h"
#include "common/process/malloc_tuning.h"

namespace socnav::common::process {
namespace {

static_assert(std::atomic<bool>::is_always_lock_free, "the stop flag is set in a signal handler");
std::atomic<bool> g_stop{false};

void OnStopSignal(int) { g_stop.store(true); }

}  // namespace

void AddCommonOptions(CLI::App* app, CommonOptions* options, const std::string& run_dir_help) {
  app->add_option("--config", options->config_path, "config file (protobuf text format)")
      ->required();
  if (!run_dir_help.empty()) {
    app->add_option("--run-dir", options->run_dir,
                    run_dir_help + " (default: <run.output_dir>/<run.name>)");
  }
  app->add_option("--domain", options->domain, "DDS domain id (overrides dds.domain_id)")
      ->check(CLI::Range(0, 232));
  // CLI::NonNegativeNumber lets nan through (no comparison with it fails), and nan never ends.
  app->add_option("--duration-s", options->duration_s, "seconds to run; 0: until SIGINT/SIGTERM")
      ->check(CLI::Validator(
          [](const std::string& text) -> std::string {
            double value = 0.0;
            if (!CLI::detail::lexical_cast(text, value) || !std::isfinite(value) || value < 0.0) {
              return "a finite number of seconds >= 0 is needed, not " + text;
            }
            return "";
          },
          "SECONDS"));
}

std::optional<int> ParseCommandLine(CLI::App* app, int argc, char** argv) {
  AddVersionFlag(app, argc > 0 ? argv[0] : nullptr);
  try {
    app->parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app->exit(e) == 0 ? kExitOk : kExitBadConfig;
  }
  return std::nullopt;
}

std::optional<config::Config> LoadProcessConfig(
    const std::string& process, CommonOptions* options,
    const std::function<void(const config::Config&)>& check) {
  config::Config cfg;
  try {
    cfg = LoadConfig(options->config_path);
    if (check) check(cfg);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: bad config: %s\n", process.c_str(), e.what());
    return std::nullopt;
  }
  if (options->domain >= 0)
    cfg.mutable_dds()->set_domain_id(static_cast<uint32_t>(options->domain));
  if (options->run_dir.empty()) {
    options->run_dir = (std::filesystem::path(cfg.run().output_dir()) / cfg.run().name()).string();
  }
  return cfg;
}

std::string SecurityRole(const std::string& process) {
  const std::string prefix = "socnav-";
  return process.rfind(prefix, 0) == 0 ? process.substr(prefix.size()) : process;
}

std::unique_ptr<dds::Domain> OpenProcessDomain(const std::string& process,
                                               const config::Config& cfg) {
  try {
    return dds::OpenDomain(cfg.dds(), SecurityRole(process));
  } catch (const dds::DomainStartupError& e) {
    std::fprintf(stderr, "%s: %s\n", process.c_str(), e.what());
    return nullptr;
  }
}

std::string TuneMalloc(std::size_t mmap_from_bytes) {
  return DescribeMallocTuning(
      TuneMallocForLargeBuffers(std::getenv("GLIBC_TUNABLES"), mmap_from_bytes), mmap_from_bytes);
}

const std::atomic<bool>& InstallStopSignals() {
  std::signal(SIGINT, OnStopSignal);
  std::signal(SIGTERM, OnStopSignal);
  return g_stop;
}

int RunReportingFailure(const std::string& process, const std::function<int()>& body) {
  try {
    return body();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", process.c_str(), e.what());
    return kExitFailure;
  }
}

StopCondition::StopCondition(double duration_s)
    : signal_(InstallStopSignals()),
      duration_(std::chrono::duration_cast<std::chrono::nanoseconds>(
          std::chrono::duration<double>(duration_s))),
      start_(std::chrono::steady_clock::now()) {}

bool StopCondition::operator()() const {
  return signal_.load() ||
         (duration_.count() > 0 && std::chrono::steady_clock::now() - start_ >= duration_);
}

}  // namespace socnav::common::process
