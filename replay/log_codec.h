#pragma once
// Versioned binary payloads of the replay's segment log: a batch of StepRecords as one actor
// sent it, and a snapshot of the per-actor watermarks. Little-endian, fixed-width fields:
//   batch:      u8 kind=1, u8 version=1, u32 actor, u64 sequence, u32 count, count x record
//   record:     u32 actor, u32 world, u32 agent, u64 episode, u32 step, u16 beams,
//               beams x u16 scan_mm, f32 x 3 pose, f32 x 2 velocity, f32 x 2 goal_local,
//               f32 x 2 action, f32 reward, u8 flags (1 terminal, 2 truncated), u64 policy_version
//   watermarks: u8 kind=2, u8 version=1, u32 count, count x (u32 actor, u64 sequence)

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "common/step_record.h"

namespace socnav::replay {

// A payload that cannot be decoded; what() says which field and why.
class CodecError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class PayloadKind : uint8_t { kStepBatch = 1, kWatermarks = 2 };

// What one actor sent under one sequence number.
struct StepBatch {
  uint32_t actor = 0;
  uint64_t sequence = 0;
  std::vector<common::StepRecord> records;
};

// Highest durably stored sequence per actor.
using Watermarks = std::map<uint32_t, uint64_t>;

// Serializes a batch (throws CodecError when a scan has more than 65535 readings).
std::string EncodeStepBatch(uint32_t actor, uint64_t sequence,
                            const std::vector<common::StepRecord>& records);

// Serializes a watermark snapshot.
std::string EncodeWatermarks(const Watermarks& watermarks);

// The kind of an encoded payload; throws CodecError on an unknown kind or version.
PayloadKind PeekPayloadKind(std::string_view payload);

// Parses EncodeStepBatch's output; throws CodecError on a short, long or foreign payload.
StepBatch DecodeStepBatch(std::string_view payload);

// Parses EncodeWatermarks's output; throws CodecError on a short, long or foreign payload.
Watermarks DecodeWatermarks(std::string_view payload);

}  // namespace socnav::replay
