// socnav-actor: W crowd worlds on the shared policy, publishing transitions, episode results and
// stats over DDS and hot-swapping the learner's weights. Stops cleanly on SIGINT / SIGTERM.

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>

#include "actors/dds_actor.h"
#include "common/compute.h"
#include "common/config_loader.h"
#include "common/dds/open_domain.h"
#include "common/dds/participant.h"

namespace {

std::atomic<bool> g_stop{false};

void OnSignal(int) { g_stop = true; }

// Writes one line per recorded step the actor encodes: "actor world agent episode step crc32",
// the CRC-32 of its obstacle-map stack as 0/1 bytes (socnav::actors::StackDigest).
class StackDigestFile : public socnav::actors::StackObserver {
 public:
  // Creates (truncates) `path`; throws std::runtime_error when it cannot.
  explicit StackDigestFile(const std::string& path) : out_(path, std::ios::trunc) {
    if (!out_) throw std::runtime_error("cannot write --stack-digests file " + path);
  }
  void OnStack(const socnav::actors::StackId& id, const float* stack, std::size_t size) override {
    out_ << id.actor << ' ' << id.world << ' ' << id.agent << ' ' << id.episode << ' ' << id.step
         << ' ' << socnav::actors::StackDigest(stack, size) << '\n';
  }

 private:
  std::ofstream out_;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"socnav-actor: crowd worlds on the shared policy, streaming transitions"};
  std::string config_path;
  uint32_t actor_id = 0;
  uint32_t worlds = 2;
  int64_t domain_id = -1;
  double duration_s = 0.0;
  uint64_t max_steps = 0;
  bool all_agents = false;
  uint32_t batch_steps = 10;
  std::string stack_digests;
  app.add_option("--config", config_path, "config file (text proto)")->required();
  app.add_option("--actor-id", actor_id, "this actor's id, unique in the run")->required();
  app.add_option("--worlds", worlds, "crowd worlds stepped together")->check(CLI::Range(1, 1024));
  app.add_option("--domain", domain_id, "DDS domain id (default: dds.domain_id of the config)")
      ->check(CLI::Range(0, 232));
  app.add_option("--duration-s", duration_s, "stop after this many seconds (0: until a signal)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--max-steps", max_steps, "stop after this many loop steps (0: no limit)");
  app.add_option("--batch-steps", batch_steps, "loop steps per TransitionBatch")
      ->check(CLI::Range(1, 100000));
  app.add_flag("--all-agents", all_agents, "publish every agent's steps, not agent 0's only");
  app.add_option("--stack-digests", stack_digests,
                 "write the ids and stack CRC-32 of every published step the encoder sees here");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints help or the one-line usage error
    return rc == 0 ? 0 : 2;
  }

  socnav::config::Config cfg;
  try {
    cfg = socnav::common::LoadConfig(config_path);
    socnav::common::ApplyComputeConfig(cfg.compute());
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 2;
  }
  if (domain_id >= 0) cfg.mutable_dds()->set_domain_id(static_cast<uint32_t>(domain_id));

  socnav::actors::DdsActorOptions options;
  options.actor.actor_id = actor_id;
  options.actor.worlds = worlds;
  options.actor.all_agents = all_agents;
  options.actor.batch_steps = batch_steps;
  options.actor.warmup_steps = cfg.mbpo().warmup_steps();
  // Episode ids stay unique across restarts of this actor id: they start at the start time.
  options.actor.episode_id_base =
      static_cast<uint64_t>(std::chrono::duration_cast<std::chrono::seconds>(
                                std::chrono::system_clock::now().time_since_epoch())
                                .count())
      << 20;

  std::unique_ptr<StackDigestFile> digests;
  if (!stack_digests.empty()) {
    try {
      digests = std::make_unique<StackDigestFile>(stack_digests);
    } catch (const std::exception& e) {
      spdlog::error("{}", e.what());
      return 2;
    }
    options.actor.stack_observer = digests.get();
  }

  std::unique_ptr<socnav::common::dds::Domain> domain;
  try {
    domain = socnav::common::dds::OpenDomain(cfg.dds());
  } catch (const socnav::common::dds::DomainStartupError& e) {
    std::fprintf(stderr, "socnav-actor: %s\n", e.what());
    return 3;
  }
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  try {
    socnav::actors::DdsActor actor(cfg, options, *domain);
    spdlog::info("actor-{}: {} worlds, domain {}, {} agents published", actor_id, worlds,
                 domain->id(), all_agents ? "all" : "main");
    const auto start = std::chrono::steady_clock::now();
    actor.Run(g_stop, max_steps,
              std::chrono::duration_cast<std::chrono::nanoseconds>(
                  std::chrono::duration<double>(duration_s)));
    const double elapsed_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const socnav::actors::DdsActorCounters c = actor.counters();
    spdlog::info(
        "actor-{}: {} env steps ({:.1f}/s), {} episodes, {} records ({} transitions) in {} "
        "batches sent, {} unacknowledged",
        actor_id, c.loop.env_steps, c.loop.env_steps / elapsed_s, c.loop.episodes, c.loop.records,
        c.loop.transitions, c.sent_batches, c.unacked_batches);
  } catch (const std::exception& e) {
    spdlog::error("actor-{}: {}", actor_id, e.what());
    return 1;
  }
  return 0;
}
