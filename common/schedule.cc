#include "common/schedule.h"

#include <algorithm>
#include <cmath>

namespace socnav::common {

uint32_t RealItemsPerUpdate(double real_ratio, uint32_t batch_size) {
  const double clamped = std::clamp(real_ratio, 0.0, 1.0);
  return static_cast<uint32_t>(std::lround(clamped * batch_size));
}

uint32_t RealItemsPerUpdate(const config::Config& cfg) {
  return RealItemsPerUpdate(cfg.mbpo().real_ratio(), cfg.td3().batch_size());
}

bool StrictSchedule(const config::Config& cfg) { return cfg.mbpo().schedule() == config::STRICT; }

double EnvSamplesPerInsert(const config::Config& cfg) {
  if (!StrictSchedule(cfg)) return cfg.replay().samples_per_insert();
  return static_cast<double>(cfg.mbpo().updates_per_step()) * RealItemsPerUpdate(cfg);
}

double EnvErrorBuffer(const config::Config& cfg) {
  const double buffer = cfg.replay().error_buffer();
  return StrictSchedule(cfg) ? std::max(buffer, 2.0 * EnvSamplesPerInsert(cfg)) : buffer;
}

double ExplorationNoiseStd(const config::Td3Config& cfg, uint64_t step) {
  const double frac =
      std::min(1.0, static_cast<double>(step) / static_cast<double>(cfg.exploration_decay_steps()));
  return cfg.exploration_noise_start() +
         frac * (cfg.exploration_noise_end() - cfg.exploration_noise_start());
}

}  // namespace socnav::common
