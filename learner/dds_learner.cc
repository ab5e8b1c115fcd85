#include "learner/dds_learner.h"

#include <spdlog/spdlog.h>

#include <optional>
#include <utility>
#include <vector>

#include "common/names.h"
#include "common/schedule.h"

namespace socnav::learner {
namespace {

// STRICT waits for imagined items instead of falling back to all-real batches.
MixedSamplerOptions SamplerOptionsFor(const config::Config& cfg) {
  MixedSamplerOptions options;
  options.wait_for_model = common::StrictSchedule(cfg);
  return options;
}

}  // namespace

DdsLearner::DdsLearner(const config::Config& cfg, const common::dds::Participant& participant,
                       torch::Device device, DdsLearnerOptions options)
    : cfg_(cfg),
      options_(std::move(options)),
      publisher_(cfg, participant),
      core_(cfg, options_.learner, device,
            [this](const common::nn::PolicyActor& actor, uint64_t version) {
              const std::size_t bytes = publisher_.Publish(actor, version);
              spdlog::debug("published policy version {} ({} bytes)", version, bytes);
            }),
      client_(cfg, participant, options_.client_id),
      sampler_(
          cfg,
          [this](const std::string& table, std::chrono::nanoseconds timeout) {
            return table == common::kEnvTable ? env_stream_->Next(timeout)
                                              : model_stream_->Next(timeout);
          },
          SamplerOptionsFor(cfg)),
      stats_(participant, options_.client_id, "learner") {
  const uint32_t depth = cfg.learner().requests_in_flight();
  env_stream_ = std::make_unique<replay::SampleStream>(&client_, common::kEnvTable,
                                                       sampler_.env_request_size(), depth);
  if (sampler_.model_request_size() > 0) {
    model_stream_ = std::make_unique<replay::SampleStream>(&client_, common::kModelTable,
                                                           sampler_.model_request_size(), depth);
  }
}

DdsLearnerSummary DdsLearner::Run(const std::function<bool()>& stop) {
  core_.Start();
  last_stats_ = std::chrono::steady_clock::now();
  last_updates_ = core_.counters().updates;
  const auto stop_or_report = [&] {
    PublishStatsIfDue();
    return stop();
  };
  while (!stop() && !core_.done()) {
    std::optional<MixedDraw> draw = sampler_.Draw(stop_or_report);
    if (!draw) break;
    last_ = core_.Train(draw->real, draw->imagined, draw->env_inserts);
    if (last_.actor_loss) actor_loss_ = *last_.actor_loss;
    if (last_.actor_saturation) actor_saturation_ = *last_.actor_saturation;
    period_wait_ms_ += draw->wait_ms;
    ++period_updates_;
    PublishStatsIfDue();
  }
  core_.Finish();
  return {core_.counters(), sampler_.counters()};
}

void DdsLearner::PublishStatsIfDue() {
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - last_stats_).count();
  if (elapsed < 1.0) return;
  const LearnerCounters c = core_.counters();
  const MixedSamplerCounters& s = sampler_.counters();
  const double env = static_cast<double>(c.env_inserts);
  const auto warmup = static_cast<double>(cfg_.replay().min_size_to_sample());
  namespace names = common::learner_stats;
  std::vector<common::dds::StatEntry> values{
      {names::kUpdates, static_cast<double>(c.updates)},
      {names::kUpdatesPerS, (c.updates - last_updates_) / elapsed},
      {names::kUpdatesPerEnvStep,
       env > warmup ? static_cast<double>(c.updates) / (env - warmup) : 0.0},
      {names::kPolicyVersion, static_cast<double>(c.policy_version)},
      {names::kCriticLoss, last_.critic_loss},
      {names::kActorLoss, actor_loss_},
      {names::kActorSaturation, actor_saturation_},
      {names::kMeanQ, last_.mean_q},
      {names::kSkipped, static_cast<double>(c.skipped)},
      {names::kEnvInserts, env},
      {names::kRealItems, static_cast<double>(s.real_used)},
      {names::kImaginedItems, static_cast<double>(s.imagined_used)},
      {names::kImaginedDropped, static_cast<double>(s.imagined_dropped)},
      {names::kModelUnavailable, static_cast<double>(s.model_unavailable)},
      {names::kModelWaits, static_cast<double>(s.model_waits)},
      {names::kEnvErrors, static_cast<double>(s.env_errors)},
      {names::kMalformedReplies, static_cast<double>(client_.malformed_replies())},
      {names::kSampleWaitMs, period_updates_ > 0
                                 ? period_wait_ms_ / static_cast<double>(period_updates_)
                                 : elapsed * 1000.0},
      {names::kCheckpoints, static_cast<double>(c.checkpoints)},
      {names::kEvaluations, static_cast<double>(c.evaluations)}};
  if (last_.real) {
    values.push_back({names::kMeanQReal, last_.real->mean_q});
    values.push_back({names::kTdErrorReal, last_.real->mean_abs_td_error});
  }
  if (last_.imagined) {
    values.push_back({names::kMeanQImagined, last_.imagined->mean_q});
    values.push_back({names::kTdErrorImagined, last_.imagined->mean_abs_td_error});
  }
  if (c.best) {
    values.push_back({names::kBestSuccess, c.best->success_rate});
    values.push_back({names::kBestUpdates, static_cast<double>(c.best->updates)});
  }
  stats_.Publish(values);
  last_stats_ = now;
  last_updates_ = c.updates;
  period_updates_ = 0;
  period_wait_ms_ = 0.0;
}

}  // namespace socnav::learner
