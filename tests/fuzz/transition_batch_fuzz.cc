// libFuzzer target: the replay's check of a received TransitionBatch (ValidateBatch), and the
// decode it runs on a batch that passed. The input fills the batch's columns with lengths and
// values of its choosing; a batch that passes must decode into StepCount records whose scans
// have limits.beams ranges and whose numbers are finite.

#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <type_traits>
#include <vector>

#include "common/dds/sequence.h"
#include "common/dds/wire_codec.h"

namespace {

constexpr uint32_t kBeams = 8;
constexpr std::size_t kMaxSteps = 6;

// A column of up to `width` × kMaxSteps (+1, to reach past it) values from `in`.
template <class T>
std::vector<T> Column(FuzzedDataProvider& in, std::size_t width) {
  std::vector<T> out(in.ConsumeIntegralInRange<std::size_t>(0, width * kMaxSteps + 1));
  for (T& v : out) {
    if constexpr (std::is_floating_point_v<T>) {
      v = in.ConsumeBool() ? in.ConsumeFloatingPointInRange<T>(-2, 2)
                           : in.ConsumeFloatingPoint<T>();
    } else if constexpr (std::is_same_v<T, uint8_t>) {
      v = in.ConsumeBool() ? 1 : 0;
    } else {
      v = in.ConsumeIntegralInRange<T>(0, 8);
    }
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  namespace dds = socnav::common::dds;
  FuzzedDataProvider in(data, size);
  socnav::wire::TransitionBatch batch{};
  batch.actor = in.ConsumeIntegralInRange<uint32_t>(0, 3);
  batch.sequence_number = in.ConsumeIntegralInRange<uint64_t>(0, 3);
  batch.beams = in.ConsumeBool() ? kBeams : in.ConsumeIntegral<uint32_t>();
  std::vector<uint32_t> world = Column<uint32_t>(in, 1), agent = Column<uint32_t>(in, 1),
                        step = Column<uint32_t>(in, 1);
  std::vector<uint64_t> episode = Column<uint64_t>(in, 1), policy_version = Column<uint64_t>(in, 1);
  std::vector<float> pose = Column<float>(in, 3), velocity = Column<float>(in, 2),
                     goal = Column<float>(in, 2), action = Column<float>(in, 2),
                     reward = Column<float>(in, 1);
  std::vector<uint8_t> terminal = Column<uint8_t>(in, 1), truncated = Column<uint8_t>(in, 1);
  std::vector<uint16_t> scan_mm = Column<uint16_t>(in, kBeams);
  dds::BorrowSequence(&batch.world, world);
  dds::BorrowSequence(&batch.agent, agent);
  dds::BorrowSequence(&batch.step, step);
  dds::BorrowSequence(&batch.episode, episode);
  dds::BorrowSequence(&batch.policy_version, policy_version);
  dds::BorrowSequence(&batch.pose, pose);
  dds::BorrowSequence(&batch.velocity, velocity);
  dds::BorrowSequence(&batch.goal_local, goal);
  dds::BorrowSequence(&batch.action, action);
  dds::BorrowSequence(&batch.reward, reward);
  dds::BorrowSequence(&batch.terminal, terminal);
  dds::BorrowSequence(&batch.truncated, truncated);
  dds::BorrowSequence(&batch.scan_mm, scan_mm);

  dds::StepLimits limits;
  limits.beams = kBeams;
  limits.known_policy_version = dds::PolicyVersionAtMost(4);
  if (dds::ValidateBatch(batch, limits)) return 0;
  std::vector<socnav::common::StepRecord> records;
  dds::DecodeBatch(batch, &records);
  if (records.size() != dds::StepCount(batch)) std::abort();
  for (const socnav::common::StepRecord& r : records) {
    if (r.scan_mm.size() != kBeams || r.policy_version > 4) std::abort();
    for (float v : r.pose) {
      if (!std::isfinite(v)) std::abort();
    }
    for (float v : r.action) {
      if (!(v >= -1.0f && v <= 1.0f)) std::abort();
    }
  }
  return 0;
}
