// socnav-learner: TD3 on mixed real + imagined batches sampled from socnav-replay, weights
// published every learner.publish_every updates (the initial policy first), checkpoints, and
// evaluations on a background thread; until learner.max_updates or max_env_steps, --duration-s
// or SIGINT/SIGTERM, then a last checkpoint and a last evaluation.
// Exit codes: 0 clean stop, 1 unusable checkpoint or runtime failure, 2 bad config or
// arguments, 3 no DDS domain.

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <memory>
#include <optional>
#include <string>

#include "common/build_info.h"
#include "common/dds/participant.h"
#include "common/nn/compute.h"
#include "common/process/process_main.h"
#include "common/weights/weights_signature.h"
#include "learner/dds_learner.h"

int main(int argc, char** argv) {
  namespace dds = socnav::common::dds;
  namespace learner = socnav::learner;
  namespace process = socnav::common::process;
  const std::string name = "socnav-learner";
  const std::string malloc_tuning = process::TuneMalloc();

  CLI::App app{"socnav learner: TD3 on real + imagined replay samples, publishes policy weights"};
  process::CommonOptions common;
  std::string client_id = "learner";
  bool resume = false;
  process::AddCommonOptions(&app, &common,
                            "run directory: DIR/<learner.checkpoint_dir> and DIR/eval");
  app.add_flag("--resume", resume, "continue from the newest checkpoint that loads");
  app.add_option("--client-id", client_id, "replay client id (names the sample partition)");
  if (const auto rc = process::ParseCommandLine(&app, argc, argv)) return *rc;

  torch::Device device(torch::kCPU);
  const std::optional<socnav::config::Config> cfg =
      process::LoadProcessConfig(name, &common, [&](const socnav::config::Config& c) {
        learner::CheckLearnerConfig(c);
        socnav::common::weights::RequireWeightsKeys(c);
        device = socnav::common::nn::ApplyComputeConfig(c.compute());
      });
  if (!cfg) return process::kExitBadConfig;
  const std::unique_ptr<dds::Domain> domain = process::OpenProcessDomain(name, *cfg);
  if (!domain) return process::kExitNoDomain;
  const process::StopCondition stop(common.duration_s);

  return process::RunReportingFailure(name, [&] {
    dds::Participant participant(*domain);
    learner::DdsLearnerOptions options;
    options.learner.run_dir = common.run_dir;
    options.learner.resume = resume;
    options.client_id = client_id;
    learner::DdsLearner node(*cfg, participant, device, options);
    spdlog::info("{}", socnav::common::BuildInfoLine(name));
    spdlog::info("{}", malloc_tuning);
    spdlog::info(
        "training on DDS domain {}: batches of {} with {} imagined, {} schedule, run dir {}",
        domain->id(), cfg->td3().batch_size(), node.imagined_per_batch(),
        socnav::config::Schedule_Name(cfg->mbpo().schedule()), common.run_dir);
    const learner::DdsLearnerSummary done = node.Run([&stop] { return stop(); });
    spdlog::info("stopped: {} updates, policy version {}, {} real + {} imagined items used",
                 done.learner.updates, done.learner.policy_version, done.sampler.real_used,
                 done.sampler.imagined_used);
    return process::kExitOk;
  });
}
