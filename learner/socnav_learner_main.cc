// socnav-learner: TD3 on mixed real + imagined batches sampled from socnav-replay, weights
// published every learner.publish_every updates (the initial policy first), checkpoints, and
// evaluations on a background thread; until learner.max_updates, --duration-s or SIGINT/SIGTERM,
// then a last checkpoint and a last evaluation.
// Exit codes: 0 clean stop, 1 unusable checkpoint or runtime failure, 2 bad config or
// arguments, 3 no DDS domain.

#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/compute.h"
#include "common/config_loader.h"
#include "common/dds/dds_error.h"
#include "common/dds/open_domain.h"
#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/topic.h"
#include "common/dds/wire_types.h"
#include "common/dds/writer.h"
#include "common/policy_weights.h"
#include "learner/learner.h"
#include "learner/mixed_sampler.h"
#include "replay/replay_client.h"

namespace {

namespace dds = socnav::common::dds;
namespace learner = socnav::learner;
using Clock = std::chrono::steady_clock;

volatile std::sig_atomic_t g_stop = 0;

void OnSignal(int) { g_stop = 1; }

int64_t WallClockNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Publishes `values` as the Stats of `process` (role "learner"); logs a failure.
void PublishStats(const dds::Writer<socnav::wire::Stats>& writer, const std::string& process,
                  const std::vector<std::pair<std::string, double>>& values) {
  std::vector<socnav::wire::StatValue> wire_values(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    wire_values[i].name = const_cast<char*>(values[i].first.c_str());
    wire_values[i].value = values[i].second;
  }
  socnav::wire::Stats stats{};
  stats.process = const_cast<char*>(process.c_str());
  stats.role = const_cast<char*>("learner");
  stats.timestamp_ns = WallClockNs();
  stats.values._buffer = wire_values.data();
  stats.values._length = stats.values._maximum = static_cast<uint32_t>(wire_values.size());
  stats.values._release = false;
  try {
    writer.Write(stats);
  } catch (const dds::DdsError& e) {
    spdlog::warn("stats not published: {}", e.what());
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"socnav learner: TD3 on real + imagined replay samples, publishes policy weights"};
  std::string config_path;
  std::string run_dir;
  std::string client_id = "learner";
  int64_t domain = -1;
  double duration_s = 0.0;
  bool resume = false;
  app.add_option("--config", config_path, "config file (protobuf text format)")->required();
  app.add_option("--run-dir", run_dir,
                 "run directory: DIR/<learner.checkpoint_dir> and DIR/eval (default: "
                 "<run.output_dir>/<run.name>)");
  app.add_option("--domain", domain, "DDS domain id (overrides dds.domain_id)")
      ->check(CLI::Range(0, 232));
  app.add_option("--duration-s", duration_s, "seconds to train; 0: until SIGINT/SIGTERM")
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--resume", resume, "continue from the newest checkpoint that loads");
  app.add_option("--client-id", client_id, "replay client id (names the sample partition)");
  CLI11_PARSE(app, argc, argv);

  socnav::config::Config cfg;
  torch::Device device(torch::kCPU);
  try {
    cfg = socnav::common::LoadConfig(config_path);
    device = socnav::common::ApplyComputeConfig(cfg.compute());
  } catch (const socnav::common::ConfigError& e) {
    std::fprintf(stderr, "socnav-learner: bad config: %s\n", e.what());
    return 2;
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "socnav-learner: bad config: compute.device: %s\n", e.what());
    return 2;
  }
  if (domain >= 0) cfg.mutable_dds()->set_domain_id(static_cast<uint32_t>(domain));
  if (run_dir.empty()) {
    run_dir = (std::filesystem::path(cfg.run().output_dir()) / cfg.run().name()).string();
  }

  std::unique_ptr<dds::Domain> dds_domain;
  try {
    dds_domain = dds::OpenDomain(cfg.dds());
  } catch (const dds::DomainStartupError& e) {
    std::fprintf(stderr, "socnav-learner: %s\n", e.what());
    return 3;
  }
  dds::Participant participant(*dds_domain);

  try {
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    socnav::common::WeightsPublisher publisher(cfg, participant);
    learner::LearnerOptions options;
    options.run_dir = run_dir;
    options.resume = resume;
    learner::Learner core(cfg, options, device,
                          [&publisher](const socnav::common::PolicyActor& actor, uint64_t v) {
                            const std::size_t bytes = publisher.Publish(actor, v);
                            spdlog::debug("published policy version {} ({} bytes)", v, bytes);
                          });

    socnav::replay::ReplayClient client(cfg, participant, client_id);
    std::unique_ptr<socnav::replay::SampleStream> env_stream, model_stream;
    learner::MixedSampler sampler(
        cfg, [&](const std::string& table, std::chrono::nanoseconds timeout) {
          return table == "env" ? env_stream->Next(timeout) : model_stream->Next(timeout);
        });
    const uint32_t depth = cfg.learner().requests_in_flight();
    env_stream = std::make_unique<socnav::replay::SampleStream>(&client, "env",
                                                                sampler.env_request_size(), depth);
    if (sampler.model_request_size() > 0) {
      model_stream = std::make_unique<socnav::replay::SampleStream>(
          &client, "model", sampler.model_request_size(), depth);
    }

    dds::Topic<socnav::wire::Stats> stats_topic(participant);
    dds::Writer<socnav::wire::Stats> stats_writer(participant, stats_topic, dds::qos::Stats());
    core.Start();
    spdlog::info("training on DDS domain {}: batches of {} with {} imagined, run dir {}",
                 dds_domain->id(), cfg.td3().batch_size(), sampler.model_request_size(), run_dir);

    const auto start = Clock::now();
    const auto limit = std::chrono::duration<double>(duration_s);
    const auto stop = [&] {
      return g_stop != 0 || (duration_s > 0.0 && Clock::now() - start >= limit);
    };
    auto last_stats = Clock::now();
    uint64_t last_updates = core.counters().updates, period_updates = 0;
    double period_wait_ms = 0.0, actor_loss = 0.0;
    socnav::learner::Td3UpdateStats last{};
    while (!stop() && !core.done()) {
      std::optional<learner::MixedDraw> draw = sampler.Draw(stop);
      if (!draw) break;
      last = core.Train(draw->real, draw->imagined, draw->env_inserts);
      if (last.actor_loss) actor_loss = *last.actor_loss;
      period_wait_ms += draw->wait_ms;
      ++period_updates;
      const auto now = Clock::now();
      const double elapsed = std::chrono::duration<double>(now - last_stats).count();
      if (elapsed < 1.0) continue;
      const learner::LearnerCounters c = core.counters();
      const learner::MixedSamplerCounters& s = sampler.counters();
      PublishStats(stats_writer, client_id,
                   {{"updates", static_cast<double>(c.updates)},
                    {"updates_per_s", (c.updates - last_updates) / elapsed},
                    {"policy_version", static_cast<double>(c.policy_version)},
                    {"critic_loss", last.critic_loss},
                    {"actor_loss", actor_loss},
                    {"mean_q", last.mean_q},
                    {"skipped", static_cast<double>(c.skipped)},
                    {"env_inserts", static_cast<double>(c.env_inserts)},
                    {"real_items", static_cast<double>(s.real_used)},
                    {"imagined_items", static_cast<double>(s.imagined_used)},
                    {"imagined_dropped", static_cast<double>(s.imagined_dropped)},
                    {"model_unavailable", static_cast<double>(s.model_unavailable)},
                    {"sample_wait_ms", period_wait_ms / static_cast<double>(period_updates)},
                    {"checkpoints", static_cast<double>(c.checkpoints)},
                    {"evaluations", static_cast<double>(c.evaluations)}});
      last_stats = now;
      last_updates = c.updates;
      period_updates = 0;
      period_wait_ms = 0.0;
    }
    core.Finish();
    const learner::LearnerCounters c = core.counters();
    spdlog::info("stopped: {} updates, policy version {}, {} real + {} imagined items used",
                 c.updates, c.policy_version, sampler.counters().real_used,
                 sampler.counters().imagined_used);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "socnav-learner: %s\n", e.what());
    return 1;
  }
  return 0;
}
