// libFuzzer target: the replay's check of a received TransitionBatch (ValidateBatch), and the
// decode it runs on a batch that passed. The input fills the batch's columns with lengths and
// values of its choosing (transition_batch_input.h); a batch that passes must decode into
// StepCount records whose scans have limits.beams ranges and whose numbers are finite.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "common/dds/wire_codec.h"
#include "tests/fuzz/fdp_io.h"
#include "tests/fuzz/transition_batch_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  namespace dds = socnav::common::dds;
  using socnav::fuzz::kBatchBeams;
  socnav::fuzz::FdpReader in(data, size);
  socnav::fuzz::BatchInput input;
  socnav::fuzz::Visit(in, input);
  const socnav::wire::TransitionBatch batch = socnav::fuzz::BorrowBatch(input);

  static const dds::StepLimits limits = socnav::fuzz::BatchLimits();
  if (dds::ValidateBatch(batch, limits)) return 0;
  std::vector<socnav::common::StepRecord> records;
  dds::DecodeBatch(batch, &records);
  if (records.size() != dds::StepCount(batch)) std::abort();
  for (const socnav::common::StepRecord& r : records) {
    if (r.scan_mm.size() != kBatchBeams || r.policy_version > 4) std::abort();
    for (float v : r.pose) {
      if (!std::isfinite(v)) std::abort();
    }
    for (float v : r.action) {
      if (!(v >= -1.0f && v <= 1.0f)) std::abort();
    }
  }
  return 0;
}
