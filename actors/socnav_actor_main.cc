// socnav-actor: W crowd worlds on the shared policy, publishing transitions, episode results and
// stats over DDS and hot-swapping the learner's weights. Stops cleanly on SIGINT / SIGTERM.
// Exit codes: 0 clean stop, 1 runtime failure, 2 bad config or arguments, 3 no DDS domain.

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <fstream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "actors/dds_actor.h"
#include "common/build_info.h"
#include "common/nn/compute.h"
#include "common/process/process_main.h"
#include "common/weights/weights_signature.h"

namespace {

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
  namespace process = socnav::common::process;
  const std::string name = "socnav-actor";
  const std::string malloc_tuning = process::TuneMalloc();

  CLI::App app{"socnav-actor: crowd worlds on the shared policy, streaming transitions"};
  process::CommonOptions common;
  uint32_t actor_id = 0;
  uint32_t worlds = 2;
  uint64_t max_steps = 0;
  bool all_agents = false;
  uint32_t batch_steps = 10;
  std::string stack_digests;
  process::AddCommonOptions(&app, &common, "");
  app.add_option("--actor-id", actor_id, "this actor's id, unique in the run")->required();
  app.add_option("--worlds", worlds, "crowd worlds stepped together")->check(CLI::Range(1, 1024));
  app.add_option("--max-steps", max_steps, "stop after this many loop steps (0: no limit)");
  app.add_option("--batch-steps", batch_steps, "loop steps per TransitionBatch")
      ->check(CLI::Range(1, 100000));
  app.add_flag("--all-agents", all_agents, "publish every agent's steps, not agent 0's only");
  app.add_option("--stack-digests", stack_digests,
                 "write the ids and stack CRC-32 of every published step the encoder sees here");
  if (const auto rc = process::ParseCommandLine(&app, argc, argv)) return *rc;
  const std::optional<socnav::config::Config> cfg =
      process::LoadProcessConfig(name, &common, [](const socnav::config::Config& c) {
        socnav::common::nn::ApplyComputeConfig(c.compute());
        socnav::common::weights::RequireWeightsKeys(c);
      });
  if (!cfg) return process::kExitBadConfig;

  socnav::actors::DdsActorOptions options;
  options.actor.actor_id = actor_id;
  options.actor.worlds = worlds;
  options.actor.all_agents = all_agents;
  options.actor.batch_steps = batch_steps;
  options.actor.warmup_steps = cfg->mbpo().warmup_steps();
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
      return process::kExitBadConfig;
    }
    options.actor.stack_observer = digests.get();
  }

  const std::unique_ptr<socnav::common::dds::Domain> domain =
      process::OpenProcessDomain(name, *cfg);
  if (!domain) return process::kExitNoDomain;
  const process::StopCondition stop(common.duration_s);
  return process::RunReportingFailure(name + " " + std::to_string(actor_id), [&] {
    socnav::actors::DdsActor actor(*cfg, options, *domain);
    spdlog::info("{}", socnav::common::BuildInfoLine(name));
    spdlog::info("{}", malloc_tuning);
    spdlog::info("actor-{}: {} worlds, domain {}, {} agents published", actor_id, worlds,
                 domain->id(), all_agents ? "all" : "main");
    const auto start = std::chrono::steady_clock::now();
    actor.Run(stop.signal_flag(), max_steps, stop.duration());
    const double elapsed_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const socnav::actors::DdsActorCounters c = actor.counters();
    spdlog::info(
        "actor-{}: {} env steps ({:.1f}/s), {} episodes, {} records ({} transitions) in {} "
        "batches sent, {} unacknowledged",
        actor_id, c.loop.env_steps, c.loop.env_steps / elapsed_s, c.loop.episodes, c.loop.records,
        c.loop.transitions, c.sent_batches, c.unacked_batches);
    return process::kExitOk;
  });
}
