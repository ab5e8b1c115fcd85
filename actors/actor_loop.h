#pragma once
// The actor's stepping loop, DDS-free: W crowd worlds of the configured scenario mix, every agent
// on one shared policy with one batched forward pass per step, TD3 exploration noise, random
// actions during warm-up, and common::StepRecords plus per-episode metrics for a sink.

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "common/step_record.h"
#include "common/thread_annotations.h"
#include "idl/config.pb.h"
#include "sim/crowd_env.h"
#include "sim/encoders.h"
#include "sim/kinematics.h"
#include "sim/metrics.h"

namespace socnav::actors {

// The states of a batch of agents, each normalized to [0, 1], laid out sample after sample.
struct PolicyBatch {
  std::size_t size = 0;              // number of agents
  std::vector<int64_t> laser_shape;  // per sample, as sim::MakeEncoder(cfg)->shape()
  std::vector<float> laser;          // size * product(laser_shape)
  std::vector<float> velocity;       // size * 2
  std::vector<float> goal;           // size * 2
};

using Action = std::array<float, 2>;  // policy output in [-1, 1]^2

// The shared policy the loop runs; immutable once made (new weights come as a new Policy).
class Policy {
 public:
  virtual ~Policy() = default;
  // One action in [-1, 1]^2 per state of `batch`, in order.
  virtual std::vector<Action> Act(const PolicyBatch& batch) = 0;
  // The version of the weights (0: untrained).
  virtual uint64_t version() const = 0;
};

// Which record an encoded stack belongs to: the stack is encoded from that record's observation.
struct StackId {
  uint32_t actor = 0;
  uint32_t world = 0;
  uint32_t agent = 0;
  uint64_t episode = 0;
  uint32_t step = 0;
};

// Sees the laser input the loop's encoder produces for recorded agents (for audits and tests).
class StackObserver {
 public:
  virtual ~StackObserver() = default;
  // `stack` (`size` floats, the encoder's layout) encoded from record `id`'s observation; called
  // on the stepping thread in the step that acts on that observation.
  virtual void OnStack(const StackId& id, const float* stack, std::size_t size) = 0;
};

struct ActorOptions {
  uint32_t actor_id = 0;
  uint32_t worlds = 2;
  bool all_agents = false;       // records and episode results for every agent, not agent 0 only
  uint32_t batch_steps = 10;     // loop steps per emitted batch of records (at least 1)
  uint64_t warmup_steps = 0;     // env steps (world steps summed over worlds) of random actions
  uint64_t episode_id_base = 0;  // first episode id of each world (distinguishes restarts)
  // When set (it must outlive the loop), every step encodes the running agents' stacks, warm-up
  // steps included, and hands the recorded agents' ones to it.
  StackObserver* stack_observer = nullptr;
};

// One agent's finished episode: what wire::EpisodeResult carries.
struct EpisodeReport {
  uint32_t actor = 0;
  uint32_t world = 0;
  uint32_t agent = 0;
  uint64_t episode = 0;
  sim::EpisodeMetrics metrics;
  double episode_return = 0.0;  // undiscounted sum of the agent's rewards
  uint64_t policy_version = 0;  // of the policy running when the episode ended
};

// Where the loop's output goes; called on the stepping thread.
class ActorSink {
 public:
  virtual ~ActorSink() = default;
  // A batch of records in step order (k contiguous per episode across batches).
  virtual void OnBatch(std::vector<common::StepRecord> records) = 0;
  // One recorded agent's finished episode.
  virtual void OnEpisode(const EpisodeReport& report) = 0;
};

// Counters readable from any thread.
struct ActorCounters {
  uint64_t loop_steps = 0;      // Step() calls
  uint64_t env_steps = 0;       // world steps summed over worlds
  uint64_t agent_steps = 0;     // agent transitions (running agents stepped)
  uint64_t episodes = 0;        // finished world episodes
  uint64_t policy_version = 0;  // of the policy now installed
  uint64_t records = 0;         // StepRecords handed to the sink
  uint64_t transitions = 0;     // of those, records with step >= 1 (each completes a transition)
};

class ActorLoop {
 public:
  // Builds options.worlds CrowdEnvs seeded from cfg.run().seed() and the actor id, resets them
  // and queues their k = 0 records; throws std::invalid_argument on zero worlds or batch_steps.
  ActorLoop(const config::Config& cfg, const ActorOptions& options, std::shared_ptr<Policy> policy,
            ActorSink* sink);

  // Advances every world by one step (one Policy::Act over all running agents unless warming
  // up), resets finished worlds and emits a batch every batch_steps calls.
  void Step();

  // Emits the records not yet emitted, if any, as one batch.
  void Flush();

  // Installs `policy` for the next Step (thread-safe; a step in progress keeps the old one).
  void SwapPolicy(std::shared_ptr<Policy> policy);

  // A snapshot of the counters (thread-safe).
  ActorCounters counters() const;

  // World w's environment (for tests and inspection).
  const sim::CrowdEnv& env(std::size_t w) const { return *worlds_.at(w).env; }

 private:
  struct World {
    std::unique_ptr<sim::CrowdEnv> env;
    uint64_t episode = 0;
    std::vector<uint32_t> step;   // per agent: k of its latest record
    std::vector<double> returns;  // per agent
  };

  // Resets world w for its next episode and records k = 0 of its recorded agents.
  void StartEpisode(uint32_t w);
  // The record of agent `agent` of world `w` from its current observation.
  common::StepRecord MakeRecord(uint32_t w, uint32_t agent) const;
  // Whether records and episode results are kept for `agent`.
  bool Recorded(std::size_t agent) const { return options_.all_agents || agent == 0; }
  // The policy to use now.
  std::shared_ptr<Policy> CurrentPolicy() const SOCNAV_EXCLUDES(policy_mu_);
  // Fills batch_ with the states of `running` (world, agent) pairs, in order, and shows the
  // recorded agents' stacks to the stack observer, if any. Stacks are encoded from the scans and
  // poses as the records carry them (mm, float), so the replay rebuilds exactly what acted.
  void EncodeStates(const std::vector<std::pair<uint32_t, uint32_t>>& running);

  config::Config cfg_;
  ActorOptions options_;
  ActorSink* sink_;
  sim::VelocityLimits limits_;
  std::unique_ptr<sim::ObservationEncoder> encoder_;
  std::vector<World> worlds_;
  std::mt19937_64 rng_;  // warm-up actions and exploration noise
  PolicyBatch batch_;
  std::vector<common::StepRecord> pending_;
  std::vector<sim::ScanFrame> wire_frames_;  // EncodeStates's window at the records' resolution
  uint32_t steps_in_batch_ = 0;

  mutable common::Mutex policy_mu_;
  std::shared_ptr<Policy> policy_ SOCNAV_GUARDED_BY(policy_mu_);

  std::atomic<uint64_t> loop_steps_{0};
  std::atomic<uint64_t> env_steps_{0};
  std::atomic<uint64_t> agent_steps_{0};
  std::atomic<uint64_t> episodes_{0};
  std::atomic<uint64_t> policy_version_{0};
  std::atomic<uint64_t> records_{0};
  std::atomic<uint64_t> transitions_{0};
};

// A seed for world `world` of actor `actor` (or stream `world` of other per-actor generators)
// derived from the run seed by SplitMix64, distinct for distinct inputs in practice.
uint64_t DeriveSeed(uint64_t run_seed, uint32_t actor, uint32_t world);

// The zlib CRC-32 of `size` stack values written as bytes 1 (value != 0) and 0, which is how
// sim::ObstacleMapEncoder::EncodeBinary writes the same obstacle-map stack.
uint32_t StackDigest(const float* stack, std::size_t size);

}  // namespace socnav::actors
