#pragma once
// The transition_batch target's input: a TransitionBatch whose columns have lengths and values
// of the input's choosing (transition_batch_fuzz.cc reads it, make_corpus.cc writes valid ones).
// Layout, in reading order: actor in [0, 3], sequence number in [0, 3], beams (a bool: kBeams,
// else any uint32), then each column as a length in [0, width x kMaxSteps + 1] and its values:
// floats mostly in [-2, 2] (a bool: in range, else any float), flags as bools, integers in
// [0, 8].

#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "common/dds/sequence.h"
#include "common/dds/wire_codec.h"
#include "common/dds/wire_types.h"
#include "tests/fuzz/fdp_io.h"

namespace socnav::fuzz {

inline constexpr uint32_t kBatchBeams = 8;
inline constexpr std::size_t kBatchMaxSteps = 6;

// What the replay checks the batch against: kBatchBeams ranges, policy versions up to 4.
inline socnav::common::dds::StepLimits BatchLimits() {
  socnav::common::dds::StepLimits limits;
  limits.beams = kBatchBeams;
  limits.known_policy_version = socnav::common::dds::PolicyVersionAtMost(4);
  return limits;
}

// The batch's fields, owning their columns.
struct BatchInput {
  uint32_t actor = 0;
  uint64_t sequence_number = 0;
  uint32_t beams = 0;
  std::vector<uint32_t> world, agent, step;
  std::vector<uint64_t> episode, policy_version;
  std::vector<float> pose, velocity, goal, action, reward;
  std::vector<uint8_t> terminal, truncated;
  std::vector<uint16_t> scan_mm;
};

// A column of up to `width` x kBatchMaxSteps (+1, to reach past it) values.
template <class IO, class T>
void VisitColumn(IO& io, std::vector<T>& column, std::size_t width) {
  std::size_t length = column.size();
  io.Int(length, 0, width * kBatchMaxSteps + 1);
  column.resize(length);
  for (T& v : column) {
    if constexpr (std::is_floating_point_v<T>) {
      VisitMostlyBoundedFloat(io, v);
    } else if constexpr (std::is_same_v<T, uint8_t>) {
      bool set = v != 0;
      io.Bool(set);
      v = set ? 1 : 0;
    } else {
      io.Int(v, 0, 8);
    }
  }
}

template <class IO>
void Visit(IO& io, BatchInput& b) {
  io.Int(b.actor, 0, 3);
  io.Int(b.sequence_number, 0, 3);
  bool standard_beams = b.beams == kBatchBeams;
  io.Bool(standard_beams);
  if (standard_beams) {
    b.beams = kBatchBeams;
  } else {
    io.Int(b.beams);
  }
  VisitColumn(io, b.world, 1);
  VisitColumn(io, b.agent, 1);
  VisitColumn(io, b.step, 1);
  VisitColumn(io, b.episode, 1);
  VisitColumn(io, b.policy_version, 1);
  VisitColumn(io, b.pose, 3);
  VisitColumn(io, b.velocity, 2);
  VisitColumn(io, b.goal, 2);
  VisitColumn(io, b.action, 2);
  VisitColumn(io, b.reward, 1);
  VisitColumn(io, b.terminal, 1);
  VisitColumn(io, b.truncated, 1);
  VisitColumn(io, b.scan_mm, kBatchBeams);
}

// The wire batch over `b`'s columns (valid while `b` is unchanged).
inline wire::TransitionBatch BorrowBatch(BatchInput& b) {
  namespace dds = socnav::common::dds;
  wire::TransitionBatch batch{};
  batch.actor = b.actor;
  batch.sequence_number = b.sequence_number;
  batch.beams = b.beams;
  dds::BorrowSequence(&batch.world, b.world);
  dds::BorrowSequence(&batch.agent, b.agent);
  dds::BorrowSequence(&batch.step, b.step);
  dds::BorrowSequence(&batch.episode, b.episode);
  dds::BorrowSequence(&batch.policy_version, b.policy_version);
  dds::BorrowSequence(&batch.pose, b.pose);
  dds::BorrowSequence(&batch.velocity, b.velocity);
  dds::BorrowSequence(&batch.goal_local, b.goal);
  dds::BorrowSequence(&batch.action, b.action);
  dds::BorrowSequence(&batch.reward, b.reward);
  dds::BorrowSequence(&batch.terminal, b.terminal);
  dds::BorrowSequence(&batch.truncated, b.truncated);
  dds::BorrowSequence(&batch.scan_mm, b.scan_mm);
  return batch;
}

}  // namespace socnav::fuzz
