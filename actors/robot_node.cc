#include "actors/robot_node.h"

#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include <algorithm>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "actors/torch_policy.h"
#include "common/dds/qos.h"
#include "common/policy_weights.h"

namespace socnav::actors {
namespace {

using Clock = std::chrono::steady_clock;

int64_t WallClockNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Sleeps until `until` in slices short enough to notice `stop` soon.
void SleepUntil(Clock::time_point until, const std::atomic<bool>& stop) {
  constexpr auto kSlice = std::chrono::milliseconds(50);
  for (auto now = Clock::now(); now < until && !stop.load(); now = Clock::now()) {
    std::this_thread::sleep_until(std::min(until, now + kSlice));
  }
}

}  // namespace

RobotNode::RobotNode(const config::Config& cfg, std::unique_ptr<RobotDriver> driver,
                     const common::dds::Domain& domain, RobotNodeOptions options)
    : cfg_(cfg),
      options_(std::move(options)),
      participant_(domain),
      stats_topic_(participant_),
      stats_(participant_, stats_topic_, common::dds::qos::Stats()),
      controller_(cfg, std::move(driver)),
      last_stats_(Clock::now()) {
  const torch::Device device(cfg.compute().device());
  weights_ = std::make_unique<common::WeightsReceiver>(
      cfg, participant_, options_.process, [this, device](common::ReceivedPolicy policy) {
        controller_.Offer(std::make_shared<TorchPolicy>(policy.actor, policy.version, device),
                          policy.received_ns);
      });
}

RobotNode::~RobotNode() { weights_.reset(); }

void RobotNode::Run(const std::atomic<bool>& stop, std::chrono::nanoseconds duration) {
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(1.0 / cfg_.robot().rate_hz()));
  const auto start = Clock::now();
  auto release = start;
  while (!stop.load() && (duration.count() <= 0 || release - start < duration)) {
    const auto deadline = release + period;
    const auto tick_start = Clock::now();
    const std::optional<RobotSwap> swap = controller_.Tick();
    const auto end = Clock::now();
    const double tick_ms = std::chrono::duration<double, std::milli>(end - tick_start).count();
    max_tick_ms_ = std::max(max_tick_ms_.load(), tick_ms);
    if (swap) {
      spdlog::info("{}: policy version {} in charge ({:.1f} ms after its weights arrived)",
                   options_.process, swap->version, (swap->swapped_ns - swap->received_ns) / 1e6);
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
  const std::pair<const char*, double> values[] = {
      {"ticks", static_cast<double>(c.control.ticks)},
      {"missed_deadlines", static_cast<double>(c.missed_deadlines)},
      {"max_tick_ms", c.max_tick_ms},
      {"episodes", static_cast<double>(c.control.episodes)},
      {"swaps", static_cast<double>(c.control.swaps)},
      {"policy_version", static_cast<double>(c.control.policy_version)},
      {"last_swap_latency_ms", c.control.last_swap_latency_ms},
      {"max_swap_latency_ms", c.control.max_swap_latency_ms},
      {"weights_rejected", static_cast<double>(c.weights_rejected)},
      {"weights_stale", static_cast<double>(c.weights_stale)},
  };
  std::vector<wire::StatValue> stat_values;
  for (const auto& [name, value] : values) stat_values.push_back({const_cast<char*>(name), value});
  wire::Stats sample{};
  sample.process = const_cast<char*>(options_.process.c_str());
  sample.role = const_cast<char*>("robot");
  sample.timestamp_ns = WallClockNs();
  sample.values._buffer = stat_values.data();
  sample.values._length = sample.values._maximum = static_cast<uint32_t>(stat_values.size());
  sample.values._release = false;
  stats_.Write(sample);
}

RobotNodeCounters RobotNode::counters() const {
  RobotNodeCounters c;
  c.control = controller_.counters();
  c.missed_deadlines = missed_.load();
  c.max_tick_ms = max_tick_ms_.load();
  const common::WeightsReceiverCounters w = weights_->counters();
  c.weights_rejected = w.rejected;
  c.weights_stale = w.stale;
  return c;
}

}  // namespace socnav::actors
