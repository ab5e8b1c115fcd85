#pragma once
// One reply of the replay as its clients (the learner, the model server) use it, DDS-free, and
// the check that a reply fits what the client can use before anything reads it.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "replay/imagined_codec.h"
#include "replay/model_table.h"
#include "replay/sample.h"

namespace socnav::replay {

// One reply of the replay.
struct SampleBatch {
  uint64_t correlation_id = 0;
  std::string table;                          // "env" or "model"
  std::vector<TransitionSample> transitions;  // for "env"
  std::vector<ImaginedItem> imagined;         // for "model"
  std::string error;         // non-empty: not served (e.g. the table is below its min size yet)
  uint64_t env_inserts = 0;  // the replay's "env" insert count when it replied
};

// What the client's config lets it use: scans of `beams` ranges, at most frames + 1 records per
// transition, imagined stacks of `shape`.
struct SampleLimits {
  uint32_t beams = 0;
  uint32_t frames = 0;
  StackShape shape;
};

// The first thing in `batch` a client of `limits` cannot use, as "<kind>: item <i> ..." (the
// kind before the colon, as the replay names dropped batches), or nullopt when every item fits:
// frame counts, scan lengths, finite numbers, actions in [-1, 1], imagined items that decode.
std::optional<std::string> ValidateSampleBatch(const SampleBatch& batch,
                                               const SampleLimits& limits);

}  // namespace socnav::replay
