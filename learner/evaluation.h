#pragma once
// Evaluation of an actor in-process with the sim library, shared by the learner's periodic
// evaluations and socnav-eval: the four scenarios x `rounds` episodes, every agent on the actor
// without exploration noise (one batched forward per step). Episode (scenario, round) runs in a
// world seeded by EpisodeSeed alone, so every evaluation and every method sees the same layouts
// whatever the policy does in other episodes.

#include <torch/torch.h>

#include <cstdint>

#include "common/nn/policy_net.h"
#include "idl/config.pb.h"
#include "learner/eval_report.h"

namespace socnav::learner {

// The evaluation seed of a run when none is given: from run.seed only.
uint64_t DefaultEvalSeed(const config::Config& cfg);

// The world seed of episode `round` of scenario `kind` in an evaluation seeded by `seed`.
uint64_t EpisodeSeed(uint64_t seed, config::ScenarioKind kind, uint32_t round);

// Runs `actor` (on `device`) on PASSING, TOWARDS, CROSSING and RANDOM for `rounds` episodes each
// (episode seeds from `seed`); returns every agent's metrics, return and round, and the paths of
// the first episode of each scenario. Throws std::invalid_argument on zero rounds.
EvalResult EvaluatePolicy(const config::Config& cfg, common::nn::ActorNet& actor,
                          torch::Device device, uint32_t rounds, uint64_t seed);

}  // namespace socnav::learner
