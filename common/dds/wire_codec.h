#pragma once
// common::StepRecord <-> wire::TransitionBatch (one column per field, idl/socnav.idl), and
// validation of received batches.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/dds/wire_types.h"
#include "common/step_record.h"

namespace socnav::common::dds {

// Builds TransitionBatch samples from StepRecords; reuse one encoder per writer so its columns
// are allocated once.
class BatchEncoder {
 public:
  // A batch of `steps` for `actor` with `sequence_number`; valid until the next Encode. Scans
  // are concatenated as they are (beams = the first step's scan length), so ragged scans reach
  // the receiver's ValidateBatch as a "scan_total" error.
  const wire::TransitionBatch& Encode(uint32_t actor, uint64_t sequence_number,
                                      const std::vector<common::StepRecord>& steps);

 private:
  std::vector<uint32_t> world_, agent_, step_;
  std::vector<uint64_t> episode_, policy_version_;
  std::vector<float> pose_, velocity_, goal_local_, action_, reward_;
  std::vector<uint8_t> terminal_, truncated_;  // bool, one byte each, as the C struct has
  std::vector<uint16_t> scan_mm_;
  wire::TransitionBatch batch_{};
};

// The number of steps in `batch` (the length of its `step` column).
uint32_t StepCount(const wire::TransitionBatch& batch);

// What a received batch must satisfy.
struct StepLimits {
  uint32_t beams = 360;  // scan length
  // Whether a policy version may be stored; empty: any.
  std::function<bool(uint64_t)> known_policy_version;
};

// A known_policy_version that accepts versions up to and including `max`.
std::function<bool(uint64_t)> PolicyVersionAtMost(uint64_t max);

// Why `batch` must be dropped, or nullopt when it is fine. The reason starts with a stable kind
// followed by ':' so a receiver can count drops per kind: "sequence" (sequence number 0),
// "empty" (no steps), "column_length" (a column without steps x width elements),
// "scan_length" (beams is not limits.beams), "scan_total" (scan_mm is not steps x beams long),
// "non_finite", "action_range", "policy_version". Per-step reasons name the step index.
std::optional<std::string> ValidateBatch(const wire::TransitionBatch& batch,
                                         const StepLimits& limits);

// The kind of a reason from ValidateBatch (its text before the first ':').
std::string ReasonKind(const std::string& reason);

// Copies the steps of `batch`, which ValidateBatch accepted, into `out` (resized to the step
// count, reusing its scans' storage); every record gets the batch's actor. Throws
// std::invalid_argument when the columns' lengths disagree.
void DecodeBatch(const wire::TransitionBatch& batch, std::vector<common::StepRecord>* out);

}  // namespace socnav::common::dds
