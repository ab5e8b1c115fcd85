#include "learner/learner.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <utility>

#include "common/names.h"
#include "common/schedule.h"
#include "learner/evaluation.h"
#include "learner/tensorboard_sink.h"

namespace socnav::learner {

const config::Config& CheckLearnerConfig(const config::Config& cfg) {
  if (cfg.encoder().kind() != config::OBSTACLE_MAP && cfg.mbpo().real_ratio() < 1.0) {
    throw std::invalid_argument(fmt::format(
        "learner: encoder.kind {} with mbpo.real_ratio {} < 1: imagined items exist only for "
        "OBSTACLE_MAP (the world model imagines obstacle maps); model-free baselines need "
        "real_ratio 1",
        config::EncoderKind_Name(cfg.encoder().kind()), cfg.mbpo().real_ratio()));
  }
  const BatchAssembler assembler(cfg);  // throws when it cannot rebuild the encoder's windows
  return cfg;
}

std::string CheckpointDir(const config::Config& cfg, const std::string& run_dir) {
  const std::filesystem::path dir(cfg.learner().checkpoint_dir());
  return dir.is_absolute() ? dir.string() : (std::filesystem::path(run_dir) / dir).string();
}

std::string ResolveCheckpoint(const config::Config& cfg, const std::string& run_dir,
                              const std::string& checkpoint) {
  if (checkpoint != "best") return checkpoint;
  return (std::filesystem::path(CheckpointDir(cfg, run_dir)) / common::kBestCheckpointFile)
      .string();
}

Learner::Learner(const config::Config& cfg, LearnerOptions options, torch::Device device,
                 PublishFn publish, EvaluateFn evaluate)
    : cfg_(CheckLearnerConfig(cfg)),
      options_(std::move(options)),
      device_(device),
      publish_(std::move(publish)),
      evaluate_(std::move(evaluate)),
      td3_(
          cfg.td3(), [this] { return std::make_shared<common::nn::PolicyActor>(cfg_); },
          [this] { return std::make_shared<common::nn::PolicyCritic>(cfg_); }, device),
      assembler_(cfg),
      store_(CheckpointDir(cfg, options_.run_dir)),
      eval_dir_((std::filesystem::path(options_.run_dir) / "eval").string()),
      tensorboard_(options_.run_dir.empty() ? nullptr
                                            : std::make_unique<TensorBoardSink>(
                                                  LearnerTensorBoardDir(options_.run_dir))) {}

Learner::~Learner() { JoinEvaluation(); }

bool Learner::Start() {
  bool resumed = false;
  if (options_.resume) {
    std::vector<std::string> warnings;
    const std::optional<CheckpointCounters> c = store_.LoadNewest(cfg_, &td3_, &warnings);
    for (const std::string& w : warnings) spdlog::warn("{}", w);
    if (c) {
      const uint64_t every = cfg_.learner().publish_every();
      const uint64_t skip = (cfg_.learner().checkpoint_every() + every - 1) / every;
      updates_ = c->updates;
      env_inserts_ = c->env_inserts;
      last_eval_env_steps_ = c->env_inserts;
      version_ = c->policy_version + skip;
      resumed = true;
      spdlog::info("resumed from {}: {} updates, policy version {} (next published: {})",
                   store_.List().front(), c->updates, c->policy_version, version_.load() + 1);
      warnings.clear();
      const std::optional<EvalScore> best = store_.LoadBest(cfg_, &warnings);
      for (const std::string& w : warnings) spdlog::warn("{}", w);
      if (best) {
        spdlog::info("best checkpoint {}: {:.1f}% success at {} updates", store_.best_path(),
                     best->success_rate, best->updates);
      }
      const std::lock_guard<std::mutex> lock(best_mutex_);
      best_ = best;
    } else {
      spdlog::info("no checkpoint in {}: starting fresh", store_.dir());
    }
  }
  Publish();
  // A fresh run checkpoints its first version at once: a learner that dies before its first
  // periodic checkpoint then resumes from this one, with versions above what it published.
  if (!resumed) Checkpoint();
  return resumed;
}

void Learner::Publish() {
  const uint64_t version = ++version_;
  publish_(dynamic_cast<const common::nn::PolicyActor&>(*td3_.actor()), version);
}

Td3UpdateStats Learner::Train(const std::vector<replay::TransitionSample>& real,
                              const std::vector<replay::ImaginedTransitionData>& imagined,
                              uint64_t env_inserts) {
  const Td3UpdateStats stats = td3_.Update(assembler_.Assemble(real, imagined));
  const uint64_t updates = ++updates_;
  if (env_inserts > env_inserts_) env_inserts_ = env_inserts;
  if (tensorboard_) tensorboard_->WriteTraining(stats, updates, env_inserts_);
  const config::LearnerConfig& lc = cfg_.learner();
  if (updates % lc.publish_every() == 0) Publish();
  if (updates % lc.checkpoint_every() == 0) Checkpoint();
  // An evaluation due by env steps while one runs waits for it (the next update asks again).
  const uint64_t per_env_steps = lc.eval_every_env_steps();
  const bool due_by_updates = lc.eval_every() > 0 && updates % lc.eval_every() == 0;
  const bool due_by_env_steps = per_env_steps > 0 && !eval_running_ &&
                                env_inserts_ / per_env_steps > last_eval_env_steps_ / per_env_steps;
  if (due_by_updates || due_by_env_steps) Evaluate();
  return stats;
}

CheckpointCounters Learner::CheckpointCountersNow() const {
  CheckpointCounters c;
  c.updates = updates_;
  c.td3_updates = td3_.updates();
  c.td3_skipped = td3_.skipped();
  c.policy_version = version_;
  c.env_inserts = env_inserts_;
  return c;
}

std::string Learner::Checkpoint() {
  const CheckpointCounters c = CheckpointCountersNow();
  const std::string path = store_.Save(cfg_, td3_, c);
  ++checkpoints_;
  spdlog::info("checkpoint {} ({} updates, policy version {})", path, c.updates, c.policy_version);
  return path;
}

void Learner::Evaluate() {
  if (eval_running_) {
    ++evals_skipped_;
    spdlog::warn("evaluation at {} updates skipped: the previous one is still running",
                 updates_.load());
    return;
  }
  JoinEvaluation();
  auto actor = std::make_shared<common::nn::PolicyActor>(cfg_);
  actor->to(device_);
  HardUpdate(*actor, *td3_.actor());
  const CheckpointCounters counters = CheckpointCountersNow();
  // The whole checkpoint as it is now, kept as best.bundle if this evaluation beats the best.
  auto checkpoint =
      std::make_shared<const bundle::TensorBundle>(MakeCheckpoint(cfg_, td3_, counters));
  last_eval_updates_ = counters.updates;
  last_eval_env_steps_ = counters.env_inserts;
  if (!options_.background_eval) {
    RunEvaluation(std::move(actor), std::move(checkpoint), counters);
    return;
  }
  eval_running_ = true;
  eval_thread_ = std::thread(
      [this, actor = std::move(actor), checkpoint = std::move(checkpoint), counters]() mutable {
        RunEvaluation(std::move(actor), std::move(checkpoint), counters);
        eval_running_ = false;
      });
}

void Learner::RunEvaluation(std::shared_ptr<common::nn::PolicyActor> actor,
                            std::shared_ptr<const bundle::TensorBundle> checkpoint,
                            const CheckpointCounters& counters) {
  const uint64_t updates = counters.updates;
  try {
    EvalResult result = evaluate_
                            ? evaluate_(*actor, updates)
                            : EvaluatePolicy(cfg_, *actor, device_, cfg_.learner().eval_rounds(),
                                             DefaultEvalSeed(cfg_));
    result.updates = updates;
    result.env_steps = counters.env_inserts;
    result.policy_version = counters.policy_version;
    const std::vector<CurvePoint> points = CurvePoints(result);
    const EvalScore score = ScoreOf(points);
    std::optional<EvalScore> best;
    {
      const std::lock_guard<std::mutex> lock(best_mutex_);
      best = best_;
    }
    const bool is_best = !best || Beats(score, *best);
    if (is_best) {
      store_.SaveBest(cfg_, *checkpoint, score);
      best = score;
      const std::lock_guard<std::mutex> lock(best_mutex_);
      best_ = score;
    }
    WriteEvalReport(eval_dir_, result, cfg_.metrics(), best->updates);
    if (tensorboard_) tensorboard_->WriteEvaluation(points, score, counters.env_inserts);
    ++evaluations_;
    std::string line;
    for (const CurvePoint& p : points) {
      line += fmt::format(" {} {:.0f}% ({:.1f})", p.scenario, p.success_rate, p.mean_return);
    }
    spdlog::info("evaluation at {} updates, {} env steps: success (mean return):{}", updates,
                 counters.env_inserts, line);
    const std::string se =
        score.success_se ? fmt::format(" (s.e. {:.1f})", *score.success_se) : std::string();
    if (is_best) {
      spdlog::info("new best checkpoint {}: {:.1f}% success{}, {:.1f}% collisions at {} updates",
                   store_.best_path(), score.success_rate, se, score.collision_rate, updates);
    } else {
      spdlog::info("{:.1f}% success{}: the best stays {:.1f}% at {} updates", score.success_rate,
                   se, best->success_rate, best->updates);
    }
  } catch (const std::exception& e) {
    spdlog::error("evaluation at {} updates failed: {}", updates, e.what());
  }
}

void Learner::JoinEvaluation() {
  if (eval_thread_.joinable()) eval_thread_.join();
}

void Learner::Finish() {
  JoinEvaluation();
  Checkpoint();
  const config::LearnerConfig& lc = cfg_.learner();
  if ((lc.eval_every() > 0 || lc.eval_every_env_steps() > 0) && last_eval_updates_ != updates_) {
    const bool background = options_.background_eval;
    options_.background_eval = false;
    Evaluate();
    options_.background_eval = background;
  }
}

bool Learner::done() const {
  const config::LearnerConfig& lc = cfg_.learner();
  if (lc.max_updates() > 0 && updates_ >= lc.max_updates()) return true;
  if (lc.max_env_steps() == 0) return false;
  if (!common::StrictSchedule(cfg_)) return env_inserts_ >= lc.max_env_steps();
  // Under STRICT the updates the budget gives: G per env step after the warm-up.
  const uint64_t warmup = cfg_.replay().min_size_to_sample();
  const uint64_t steps = lc.max_env_steps() > warmup ? lc.max_env_steps() - warmup : 0;
  return updates_ >= steps * cfg_.mbpo().updates_per_step();
}

LearnerCounters Learner::counters() const {
  LearnerCounters c;
  c.updates = updates_;
  c.policy_version = version_;
  c.env_inserts = env_inserts_;
  c.skipped = td3_.skipped();
  c.checkpoints = checkpoints_;
  c.evaluations = evaluations_;
  c.evals_skipped = evals_skipped_;
  const std::lock_guard<std::mutex> lock(best_mutex_);
  c.best = best_;
  return c;
}

}  // namespace socnav::learner
