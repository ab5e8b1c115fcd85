// socnav-learner: TD3 on mixed real + imagined batches sampled from socnav-replay, weights
// published every learner.publish_every updates (the initial policy first), checkpoints, and
// evaluations on a background thread; until learner.max_updates or max_env_steps, --duration-s
// or SIGINT/SIGTERM, then a last checkpoint and a last evaluation.
// Exit codes: 0 clean stop, 1 unusable checkpoint or runtime failure, 2 bad config or
// arguments, 3 no DDS domain.

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "common/compute.h"
#include "common/dds/participant.h"
#include "common/dds/stats_publisher.h"
#include "common/policy_weights.h"
#include "common/process/process_main.h"
#include "common/schedule.h"
#include "learner/learner.h"
#include "learner/mixed_sampler.h"
#include "replay/replay_client.h"

int main(int argc, char** argv) {
  namespace dds = socnav::common::dds;
  namespace learner = socnav::learner;
  namespace process = socnav::common::process;
  using Clock = std::chrono::steady_clock;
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
        device = socnav::common::ApplyComputeConfig(c.compute());
      });
  if (!cfg) return process::kExitBadConfig;
  const std::unique_ptr<dds::Domain> domain = process::OpenProcessDomain(name, *cfg);
  if (!domain) return process::kExitNoDomain;
  const process::StopCondition stop(common.duration_s);

  return process::RunReportingFailure(name, [&] {
    dds::Participant participant(*domain);
    socnav::common::WeightsPublisher publisher(*cfg, participant);
    learner::LearnerOptions options;
    options.run_dir = common.run_dir;
    options.resume = resume;
    learner::Learner core(*cfg, options, device,
                          [&publisher](const socnav::common::PolicyActor& actor, uint64_t v) {
                            const std::size_t bytes = publisher.Publish(actor, v);
                            spdlog::debug("published policy version {} ({} bytes)", v, bytes);
                          });

    socnav::replay::ReplayClient client(*cfg, participant, client_id);
    std::unique_ptr<socnav::replay::SampleStream> env_stream, model_stream;
    learner::MixedSamplerOptions sampler_options;
    sampler_options.wait_for_model = socnav::common::StrictSchedule(*cfg);
    learner::MixedSampler sampler(
        *cfg,
        [&](const std::string& table, std::chrono::nanoseconds timeout) {
          return table == "env" ? env_stream->Next(timeout) : model_stream->Next(timeout);
        },
        sampler_options);
    const uint32_t depth = cfg->learner().requests_in_flight();
    env_stream = std::make_unique<socnav::replay::SampleStream>(&client, "env",
                                                                sampler.env_request_size(), depth);
    if (sampler.model_request_size() > 0) {
      model_stream = std::make_unique<socnav::replay::SampleStream>(
          &client, "model", sampler.model_request_size(), depth);
    }

    const dds::StatsPublisher stats(participant, client_id, "learner");
    core.Start();
    spdlog::info("{}", malloc_tuning);
    spdlog::info(
        "training on DDS domain {}: batches of {} with {} imagined, {} schedule, run dir {}",
        domain->id(), cfg->td3().batch_size(), sampler.model_request_size(),
        socnav::config::Schedule_Name(cfg->mbpo().schedule()), common.run_dir);

    auto last_stats = Clock::now();
    uint64_t last_updates = core.counters().updates, period_updates = 0;
    double period_wait_ms = 0.0, actor_loss = 0.0;
    const auto warmup = static_cast<double>(cfg->replay().min_size_to_sample());
    socnav::learner::Td3UpdateStats last{};
    // Stats once a second, also while the learner waits for samples (the schedule holds it).
    const auto publish_stats = [&] {
      const auto now = Clock::now();
      const double elapsed = std::chrono::duration<double>(now - last_stats).count();
      if (elapsed < 1.0) return;
      const learner::LearnerCounters c = core.counters();
      const learner::MixedSamplerCounters& s = sampler.counters();
      const double env = static_cast<double>(c.env_inserts);
      stats.Publish({{"updates", static_cast<double>(c.updates)},
                     {"updates_per_s", (c.updates - last_updates) / elapsed},
                     {"updates_per_env_step",
                      env > warmup ? static_cast<double>(c.updates) / (env - warmup) : 0.0},
                     {"policy_version", static_cast<double>(c.policy_version)},
                     {"critic_loss", last.critic_loss},
                     {"actor_loss", actor_loss},
                     {"mean_q", last.mean_q},
                     {"skipped", static_cast<double>(c.skipped)},
                     {"env_inserts", env},
                     {"real_items", static_cast<double>(s.real_used)},
                     {"imagined_items", static_cast<double>(s.imagined_used)},
                     {"imagined_dropped", static_cast<double>(s.imagined_dropped)},
                     {"model_unavailable", static_cast<double>(s.model_unavailable)},
                     {"model_waits", static_cast<double>(s.model_waits)},
                     {"env_errors", static_cast<double>(s.env_errors)},
                     {"malformed_replies", static_cast<double>(client.malformed_replies())},
                     {"sample_wait_ms", period_updates > 0
                                            ? period_wait_ms / static_cast<double>(period_updates)
                                            : elapsed * 1000.0},
                     {"checkpoints", static_cast<double>(c.checkpoints)},
                     {"evaluations", static_cast<double>(c.evaluations)}});
      last_stats = now;
      last_updates = c.updates;
      period_updates = 0;
      period_wait_ms = 0.0;
    };
    const auto stop_or_report = [&] {
      publish_stats();
      return stop();
    };
    while (!stop() && !core.done()) {
      std::optional<learner::MixedDraw> draw = sampler.Draw(stop_or_report);
      if (!draw) break;
      last = core.Train(draw->real, draw->imagined, draw->env_inserts);
      if (last.actor_loss) actor_loss = *last.actor_loss;
      period_wait_ms += draw->wait_ms;
      ++period_updates;
      publish_stats();
    }
    core.Finish();
    const learner::LearnerCounters c = core.counters();
    spdlog::info("stopped: {} updates, policy version {}, {} real + {} imagined items used",
                 c.updates, c.policy_version, sampler.counters().real_used,
                 sampler.counters().imagined_used);
    return process::kExitOk;
  });
}
