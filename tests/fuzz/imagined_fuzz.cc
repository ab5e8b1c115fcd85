// libFuzzer target: the imagined-item decoder the replay and the learner run on every item. The
// first two bytes pick a small stack shape; the rest is the item. Any input either decodes (and
// then encodes back to the same bytes) or throws ImaginedCodecError.

#include <fuzzer/FuzzedDataProvider.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "replay/imagined_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  socnav::replay::StackShape shape;
  shape.frames = in.ConsumeIntegralInRange<uint32_t>(1, 4);
  shape.rows = in.ConsumeIntegralInRange<uint32_t>(1, 16);
  shape.cols = in.ConsumeIntegralInRange<uint32_t>(1, 16);
  const std::string bytes = in.ConsumeRemainingBytesAsString();
  try {
    const socnav::replay::ImaginedTransitionData item =
        socnav::replay::DecodeImagined(shape, bytes);
    if (socnav::replay::EncodeImagined(shape, item) != bytes) std::abort();
  } catch (const socnav::replay::ImaginedCodecError&) {
  }
  return 0;
}
