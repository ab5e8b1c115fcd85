#pragma once
// The update-to-data arithmetic of Algorithm 1 (mbpo.schedule), shared by the config checks, the
// replay's "env" rate limiter and the learner's batch split, so all three agree on one number.

#include <cstdint>

#include "idl/config.pb.h"

namespace socnav::common {

// Real ("env") items in one TD3 batch: round(clamp(real_ratio, 0, 1) x batch_size).
uint32_t RealItemsPerUpdate(double real_ratio, uint32_t batch_size);

// RealItemsPerUpdate for cfg.mbpo().real_ratio() and cfg.td3().batch_size().
uint32_t RealItemsPerUpdate(const config::Config& cfg);

// Whether cfg holds G updates per stored env step (mbpo.schedule STRICT).
bool StrictSchedule(const config::Config& cfg);

// The "env" rate limiter's samples per insert: G x RealItemsPerUpdate under STRICT,
// replay.samples_per_insert (0: no ratio, minimum size only) under FREE_RUNNING.
double EnvSamplesPerInsert(const config::Config& cfg);

// The "env" rate limiter's error buffer in samples: replay.error_buffer, widened under STRICT to
// at least two inserts' worth (2 x EnvSamplesPerInsert), so that a method's G never stalls it.
double EnvErrorBuffer(const config::Config& cfg);

// Exploration noise std at env step `step` (actors add it to the policy's actions): linear from
// exploration_noise_start to exploration_noise_end over exploration_decay_steps, then constant.
double ExplorationNoiseStd(const config::Td3Config& cfg, uint64_t step);

}  // namespace socnav::common
