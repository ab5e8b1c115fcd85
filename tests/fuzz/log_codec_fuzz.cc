// libFuzzer target: the segment log's payload codec on raw bytes (a record whose CRC-32 matched
// but whose payload is damaged or foreign). Any input either decodes (and a decoded step batch
// encodes back to the same bytes) or throws CodecError.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "replay/log_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  namespace replay = socnav::replay;
  const std::string_view payload(reinterpret_cast<const char*>(data), size);
  try {
    if (replay::PeekPayloadKind(payload) == replay::PayloadKind::kStepBatch) {
      const replay::StepBatch batch = replay::DecodeStepBatch(payload);
      if (replay::EncodeStepBatch(batch.actor, batch.sequence, batch.records) != payload) {
        std::abort();
      }
    } else {
      replay::DecodeWatermarks(payload);
    }
  } catch (const replay::CodecError&) {
  }
  return 0;
}
