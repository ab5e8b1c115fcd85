#pragma once
// replay::StepRecord <-> wire::AgentStep / TransitionBatch, and validation of received steps.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "common/dds/wire_types.h"
#include "replay/step_record.h"

namespace socnav::common::dds {

// Fills `out` from `in`. out->scan_mm borrows in.scan_mm's storage (no copy, not released by
// DDS): `in` must stay unchanged while `out` is used, which a dds_write satisfies.
void BorrowToWire(const replay::StepRecord& in, wire::AgentStep* out);

// Copies the received step `in` into `out` (reusing out->scan_mm's storage).
void FromWire(const wire::AgentStep& in, replay::StepRecord* out);

// Builds TransitionBatch samples over borrowed StepRecords without copying scans; reuse one
// encoder per writer so its step array is allocated once.
class BatchEncoder {
 public:
  // A batch of `steps` for `actor` with `sequence_number`; valid until the next Encode or until
  // `steps` changes.
  const wire::TransitionBatch& Encode(uint32_t actor, uint64_t sequence_number,
                                      const std::vector<replay::StepRecord>& steps);

 private:
  std::vector<wire::AgentStep> steps_;
  wire::TransitionBatch batch_{};
};

// What a received step must satisfy.
struct StepLimits {
  uint32_t beams = 360;  // scan length
  // Whether a policy version may be stored; empty: any.
  std::function<bool(uint64_t)> known_policy_version;
};

// A known_policy_version that accepts versions up to and including `max`.
std::function<bool(uint64_t)> PolicyVersionAtMost(uint64_t max);

// Why `step` must be dropped, or nullopt when it is fine. The reason starts with a stable kind
// followed by ':' ("scan_length", "non_finite", "action_range", "policy_version") so a receiver
// can count drops per kind.
std::optional<std::string> ValidateStep(const wire::AgentStep& step, const StepLimits& limits);

// ValidateStep over every step, plus "actor_mismatch" for a step of another actor, "empty" for
// a batch without steps and "sequence" for sequence number 0. The reason names the step index.
std::optional<std::string> ValidateBatch(const wire::TransitionBatch& batch,
                                         const StepLimits& limits);

// The kind of a reason from ValidateStep / ValidateBatch (its text before the first ':').
std::string ReasonKind(const std::string& reason);

}  // namespace socnav::common::dds
