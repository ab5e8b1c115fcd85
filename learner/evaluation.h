#pragma once
// Evaluation of the learner's actor in-process with the sim library: the four scenarios x
// `rounds` episodes, every agent on the actor without exploration noise (one batched forward
// per step), the same episodes at every evaluation (fixed seed) so curves compare like with like.

#include <torch/torch.h>

#include <cstdint>

#include "common/policy_net.h"
#include "idl/config.pb.h"
#include "learner/eval_report.h"

namespace socnav::learner {

// Runs `actor` (on `device`) on PASSING, TOWARDS, CROSSING and RANDOM for `rounds` episodes each
// with environments seeded by `seed`; returns every agent's metrics and return. Throws
// std::invalid_argument on zero rounds.
EvalResult EvaluatePolicy(const config::Config& cfg, common::ActorNet& actor, torch::Device device,
                          uint32_t rounds, uint64_t seed);

}  // namespace socnav::learner
