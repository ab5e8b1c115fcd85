#include "actors/robot_node.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <torch/torch.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <exception>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "actors/torch_policy.h"
#include "common/dds/qos.h"
#include "common/names.h"
#include "common/process/realtime.h"
#include "common/weights/policy_weights.h"
#include "common/weights/tensor_bundle.h"
#include "common/weights/weights_signature.h"

namespace socnav::actors {
namespace {

using Clock = std::chrono::steady_clock;

// How much nicer than the control loop the weights loader thread runs.
constexpr int kLoaderNice = 10;

double PerTick(double total_ms, uint64_t ticks) {
  return ticks > 0 ? total_ms / static_cast<double>(ticks) : 0.0;
}

// Sleeps until `until` in slices short enough to notice `stop` soon.
void SleepUntil(Clock::time_point until, const std::atomic<bool>& stop) {
  constexpr auto kSlice = std::chrono::milliseconds(50);
  for (auto now = Clock::now(); now < until && !stop.load(); now = Clock::now()) {
    std::this_thread::sleep_until(std::min(until, now + kSlice));
  }
}

}  // namespace

CheckpointPolicy ReadCheckpointPolicy(const config::Config& cfg, const std::string& path) {
  const std::unique_ptr<common::weights::WeightsVerifier> verifier =
      common::weights::VerifierFromConfig(cfg);
  const bundle::TensorBundle file = common::weights::ReadSignedBundleFile(path, verifier.get());
  CheckpointPolicy policy{std::make_shared<common::nn::PolicyActor>(cfg), file.version()};
  policy.actor->to(torch::Device(cfg.compute().device()));
  // A learner checkpoint declares its own architecture (actor and critics); the actor entry is
  // checked tensor by tensor against this network's.
  common::weights::BundleTargets targets;
  targets.architecture_id = file.architecture_id();
  targets.architecture_hash = file.architecture_hash();
  targets.modules.emplace_back(common::weights::kActorEntry, policy.actor.get());
  try {
    common::weights::RestoreBundle(file, targets);
  } catch (const common::weights::BundleError& e) {
    throw common::weights::BundleError(fmt::format("\"{}\": {}", path, e.what()));
  }
  return policy;
}

RobotNode::RobotNode(const config::Config& cfg, std::unique_ptr<RobotDriver> driver,
                     const common::dds::Domain& domain, RobotNodeOptions options)
    : cfg_(cfg),
      options_(std::move(options)),
      participant_(domain),
      stats_(participant_, options_.process, "robot"),
      controller_(cfg, std::move(driver)),
      last_stats_(Clock::now()) {
  const torch::Device device(cfg.compute().device());
  if (options_.initial_policy) {
    controller_.Offer(
        std::make_shared<TorchPolicy>(options_.initial_policy, options_.initial_version, device),
        std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
            .count());
  }
  // A thread inherits its creator's nice value (Linux keeps one per thread): the receiver is
  // made on a helper thread niced by kLoaderNice, so its loader thread (verify, restore and the
  // warm-up run in Offer) yields the CPU to the control loop, and nothing else is niced.
  std::exception_ptr error;
  std::thread starter([&] {
    const auto tid = static_cast<id_t>(syscall(SYS_gettid));
    errno = 0;
    const int nice = getpriority(PRIO_PROCESS, tid);
    if (errno != 0 || setpriority(PRIO_PROCESS, tid, nice + kLoaderNice) != 0) {
      spdlog::warn("{}: the weights loader runs at the control loop's priority: {}",
                   options_.process, std::strerror(errno));
    }
    try {
      weights_ = std::make_unique<common::weights::WeightsReceiver>(
          cfg, participant_, options_.process,
          [this, device](common::weights::ReceivedPolicy policy) {
            controller_.Offer(std::make_shared<TorchPolicy>(policy.actor, policy.version, device),
                              policy.received_ns);
          });
    } catch (...) {
      error = std::current_exception();
    }
  });
  starter.join();
  if (error) std::rethrow_exception(error);
}

RobotNode::~RobotNode() { weights_.reset(); }

void RobotNode::Run(const std::atomic<bool>& stop, std::chrono::nanoseconds duration) {
  const common::process::RealtimeScope realtime(cfg_.robot().realtime_priority(),
                                                cfg_.robot().lock_memory());
  const common::process::RealtimeOutcome& rt = realtime.outcome();
  if ((rt.realtime || cfg_.robot().realtime_priority() == 0) &&
      (rt.memory_locked || !cfg_.robot().lock_memory())) {
    spdlog::info("{}: {}", options_.process, rt.message);
  } else {
    spdlog::warn("{}: {}", options_.process, rt.message);
  }
  realtime_ = rt.realtime;
  memory_locked_ = rt.memory_locked;
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / cfg_.robot().rate_hz()));
  const auto start = Clock::now();
  auto release = start;
  while (!stop.load() && (duration.count() <= 0 || release - start < duration)) {
    const auto deadline = release + period;
    const auto tick_start = Clock::now();
    const double late_ms = std::chrono::duration<double, std::milli>(tick_start - release).count();
    max_wake_late_ms_ = std::max(max_wake_late_ms_.load(), late_ms);
    const std::optional<RobotSwap> swap = controller_.Tick();
    const auto end = Clock::now();
    const double tick_ms = std::chrono::duration<double, std::milli>(end - tick_start).count();
    max_tick_ms_ = std::max(max_tick_ms_.load(), tick_ms);
    if (swap) {
      spdlog::info(
          "{}: policy version {} in charge ({:.1f} ms after its weights arrived; its first tick "
          "took {:.2f} ms)",
          options_.process, swap->version, (swap->swapped_ns - swap->received_ns) / 1e6, tick_ms);
      if (options_.on_swap) options_.on_swap(*swap);
    }
    if (end - last_stats_ >= options_.stats_period) PublishStats();
    if (end > deadline) {
      ++missed_;
      release = Clock::now();
    } else {
      SleepUntil(deadline, stop);
      release = deadline;
    }
  }
  PublishStats();
}

void RobotNode::PublishStats() {
  last_stats_ = Clock::now();
  const RobotNodeCounters c = counters();
  namespace names = common::robot_stats;
  stats_.Publish({
      {names::kTicks, static_cast<double>(c.control.ticks)},
      {names::kMissedDeadlines, static_cast<double>(c.missed_deadlines)},
      {names::kMaxTickMs, c.max_tick_ms},
      {names::kEpisodes, static_cast<double>(c.control.episodes)},
      {names::kSwaps, static_cast<double>(c.control.swaps)},
      {names::kPolicyVersion, static_cast<double>(c.control.policy_version)},
      {names::kLastSwapLatencyMs, c.control.last_swap_latency_ms},
      {names::kMaxSwapLatencyMs, c.control.max_swap_latency_ms},
      {names::kSenseMsPerTick, PerTick(c.control.sense_ms_total, c.control.ticks)},
      {names::kPolicyMsPerTick, PerTick(c.control.policy_ms_total, c.control.ticks)},
      {names::kActuateMsPerTick, PerTick(c.control.actuate_ms_total, c.control.ticks)},
      {names::kMaxSenseMs, c.control.max_sense_ms},
      {names::kMaxPolicyMs, c.control.max_policy_ms},
      {names::kMaxActuateMs, c.control.max_actuate_ms},
      {names::kMaxWakeLateMs, c.max_wake_late_ms},
      {names::kRealtime, c.realtime ? 1.0 : 0.0},
      {names::kMemoryLocked, c.memory_locked ? 1.0 : 0.0},
      {names::kWeightsRejected, static_cast<double>(c.weights_rejected)},
      {names::kWeightsStale, static_cast<double>(c.weights_stale)},
  });
}

RobotNodeCounters RobotNode::counters() const {
  RobotNodeCounters c;
  c.control = controller_.counters();
  c.missed_deadlines = missed_.load();
  c.max_tick_ms = max_tick_ms_.load();
  c.max_wake_late_ms = max_wake_late_ms_.load();
  c.realtime = realtime_.load();
  c.memory_locked = memory_locked_.load();
  const common::weights::WeightsReceiverCounters w = weights_->counters();
  c.weights_rejected = w.rejected;
  c.weights_stale = w.stale;
  return c;
}

}  // namespace socnav::actors
