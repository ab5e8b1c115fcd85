#pragma once
// Draws one mixed batch's worth of items from sample replies (DESIGN §1, Algorithm 1's policy
// step on [D_env, D_model]): round(real_ratio x B) real and the rest imagined; all real while the
// "model" table has nothing to give (an error reply, no reply in time, or too few good items),
// unless told to wait for it (STRICT).
// Items of a reply not used by one batch are kept for the next, so no sampled item is wasted.

#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "idl/config.pb.h"
#include "replay/imagined_codec.h"
#include "replay/sample.h"
#include "replay/sample_batch.h"

namespace socnav::learner {

// The next reply for `table` within `timeout`; nullopt when none came (SampleStream::Next).
using ReplySource = std::function<std::optional<replay::SampleBatch>(
    const std::string& table, std::chrono::nanoseconds timeout)>;

// The items of one batch.
struct MixedDraw {
  std::vector<replay::TransitionSample> real;
  std::vector<replay::ImaginedTransitionData> imagined;
  uint64_t env_inserts = 0;  // the newest env insert count any reply carried
  double wait_ms = 0.0;      // time spent waiting for replies
};

struct MixedSamplerCounters {
  uint64_t real_used = 0;
  uint64_t imagined_used = 0;
  uint64_t imagined_dropped = 0;   // items that did not decode
  uint64_t model_unavailable = 0;  // batches that fell back to real only
  uint64_t model_waits = 0;        // tries that found no imagined data while waiting for it
  uint64_t env_errors = 0;         // error replies from "env"
};

struct MixedSamplerOptions {
  std::chrono::nanoseconds model_timeout = std::chrono::seconds(1);    // wait for a model reply
  std::chrono::nanoseconds env_poll = std::chrono::milliseconds(100);  // between stop checks
  // Wait for imagined items instead of falling back to an all-real batch (mbpo.schedule STRICT:
  // every update has the configured mix, and none runs before the world model's first rollouts).
  bool wait_for_model = false;
};

class MixedSampler {
 public:
  // For cfg.td3.batch_size, cfg.mbpo.real_ratio and cfg.map's stack shape.
  MixedSampler(const config::Config& cfg, ReplySource source, MixedSamplerOptions options = {});

  // One batch's items, waiting for "env" replies (and with wait_for_model for "model" ones) as
  // long as it takes (the replay's rate limiter paces this) unless `stop` returns true first:
  // then nullopt. `stop` is called at least every env_poll while waiting.
  std::optional<MixedDraw> Draw(const std::function<bool()>& stop);

  // The batch size of requests to "env" and to "model" (0: the model table is never used).
  uint32_t env_request_size() const;
  uint32_t model_request_size() const;

  const MixedSamplerCounters& counters() const { return counters_; }

 private:
  // Fills the imagined pool to `n` items; false when the model table did not give enough.
  bool FillImagined(std::size_t n, MixedDraw* draw);

  uint32_t batch_size_;
  double real_ratio_;
  replay::StackShape shape_;
  ReplySource source_;
  MixedSamplerOptions options_;
  std::deque<replay::TransitionSample> real_pool_;
  std::deque<replay::ImaginedTransitionData> imagined_pool_;
  MixedSamplerCounters counters_;
};

}  // namespace socnav::learner
