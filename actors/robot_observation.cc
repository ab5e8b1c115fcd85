#include "actors/robot_observation.h"

#include <algorithm>
#include <functional>
#include <numeric>

#include "sim/state_normalization.h"

namespace socnav::actors {

RobotObservation::RobotObservation(const config::Config& cfg)
    : limits_(sim::LimitsFromConfig(cfg.sim())),
      encoder_(sim::MakeEncoder(cfg)),
      frames_(encoder_->frames()) {
  batch_.size = 1;
  batch_.laser_shape = encoder_->shape();
  batch_.laser.resize(std::accumulate(batch_.laser_shape.begin(), batch_.laser_shape.end(),
                                      std::size_t{1}, std::multiplies<std::size_t>()));
  batch_.velocity.resize(2);
  batch_.goal.resize(2);
}

void RobotObservation::Push(const RobotSensors& sensors) {
  history_.push_back({sensors.scan, sensors.odom});
  if (history_.size() > frames_) history_.pop_front();
  sim::ScanWindow window;
  for (const sim::ScanFrame& frame : history_) window.push_back(&frame);
  encoder_->Encode(window, batch_.laser.data());
  const auto velocity = sim::NormalizeVelocity(sensors.velocity, limits_);
  const auto goal = sim::NormalizeGoal(sensors.goal_local);
  std::copy(velocity.begin(), velocity.end(), batch_.velocity.begin());
  std::copy(goal.begin(), goal.end(), batch_.goal.begin());
}

}  // namespace socnav::actors
