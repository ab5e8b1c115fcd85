#pragma once
// Sampled transitions on the wire: the replay server writes them into SampleReply, the replay
// client reads them back. DDS-free but for the generated wire types.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/dds/sequence.h"
#include "common/dds/wire_types.h"
#include "replay/sample.h"
#include "replay/sample_batch.h"

namespace socnav::replay {

// A sampled transition as the reply's wire type; its scans borrow `sample`'s storage through
// `frames` (sized here), so both must stay unchanged while `out` is written.
void BorrowToWire(const TransitionSample& sample, std::vector<wire::ScanFrame>* frames,
                  wire::SampledTransition* out);

// Copies a received transition back into a TransitionSample (ready for RebuildStacks); the
// ids, which the wire does not carry, stay 0; the key comes along.
TransitionSample FromWire(const wire::SampledTransition& in);

// A received reply as the client hands it on (for `table`, which the wire does not carry):
// copies of its transitions and imagined items, its error and env insert count. Unchecked: the
// client validates it (ValidateSampleBatch) before anything reads it.
SampleBatch SampleBatchFromWire(const wire::SampleReply& in, std::string table);

}  // namespace socnav::replay
