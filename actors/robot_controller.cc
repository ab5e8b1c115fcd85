#include "actors/robot_controller.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <utility>
#include <vector>

namespace socnav::actors {
namespace {

using Clock = std::chrono::steady_clock;

int64_t SteadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

// Adds `ms` to a counter only the control thread writes.
void Add(std::atomic<double>* total, double ms) { total->store(total->load() + ms); }

}  // namespace

RobotController::RobotController(const config::Config& cfg, std::unique_ptr<RobotDriver> driver)
    : driver_(std::move(driver)),
      limits_(sim::LimitsFromConfig(cfg.sim())),
      observation_(cfg),
      blank_(observation_.batch()) {
  if (!driver_) throw std::invalid_argument("RobotController: a driver is required");
}

void RobotController::Offer(std::shared_ptr<Policy> policy, int64_t received_ns) {
  if (!policy) throw std::invalid_argument("RobotController::Offer: null policy");
  policy->Act(blank_);
  common::MutexLock lock(standby_mu_);
  standby_ = {std::move(policy), received_ns};
}

std::optional<RobotSwap> RobotController::TakeStandby() {
  Standby next;
  {
    common::MutexLock lock(standby_mu_);
    if (!standby_.policy) return std::nullopt;
    std::swap(next, standby_);
  }
  policy_ = std::move(next.policy);
  RobotSwap swap{policy_->version(), next.received_ns, SteadyNowNs()};
  const double latency_ms = (swap.swapped_ns - swap.received_ns) / 1e6;
  last_swap_ms_ = latency_ms;
  max_swap_ms_ = std::max(max_swap_ms_.load(), latency_ms);
  policy_version_ = swap.version;
  ++swaps_;
  return swap;
}

std::optional<RobotSwap> RobotController::Tick() {
  const std::optional<RobotSwap> swap = TakeStandby();
  const auto start = Clock::now();
  const RobotSensors sensors = driver_->Read();
  observation_.Push(sensors);
  const auto sensed = Clock::now();
  const double sense_ms = Ms(sensed - start);
  Add(&sense_ms_, sense_ms);
  max_sense_ms_ = std::max(max_sense_ms_.load(), sense_ms);
  sim::Velocity command;  // standing still until a policy is in charge
  auto decided = sensed;
  if (policy_) {
    const std::vector<Action> actions = policy_->Act(observation_.batch());
    decided = Clock::now();
    const double policy_ms = Ms(decided - sensed);
    Add(&policy_ms_, policy_ms);
    max_policy_ms_ = std::max(max_policy_ms_.load(), policy_ms);
    if (actions.size() != 1) {
      throw std::runtime_error("RobotController: the policy returned a wrong number of actions");
    }
    const float a0 = std::clamp(actions[0][0], -1.0f, 1.0f);
    const float a1 = std::clamp(actions[0][1], -1.0f, 1.0f);
    command = sim::ActionToCommand(a0, a1, limits_);
  }
  driver_->Apply(command);
  if (driver_->EpisodeOver()) {
    driver_->Reset();
    observation_.Clear();
    ++episodes_;
  }
  const double actuate_ms = Ms(Clock::now() - decided);
  Add(&actuate_ms_, actuate_ms);
  max_actuate_ms_ = std::max(max_actuate_ms_.load(), actuate_ms);
  ++ticks_;
  return swap;
}

RobotCounters RobotController::counters() const {
  RobotCounters c;
  c.ticks = ticks_.load();
  c.episodes = episodes_.load();
  c.swaps = swaps_.load();
  c.policy_version = policy_version_.load();
  c.last_swap_latency_ms = last_swap_ms_.load();
  c.max_swap_latency_ms = max_swap_ms_.load();
  c.sense_ms_total = sense_ms_.load();
  c.policy_ms_total = policy_ms_.load();
  c.actuate_ms_total = actuate_ms_.load();
  c.max_sense_ms = max_sense_ms_.load();
  c.max_policy_ms = max_policy_ms_.load();
  c.max_actuate_ms = max_actuate_ms_.load();
  return c;
}

}  // namespace socnav::actors
