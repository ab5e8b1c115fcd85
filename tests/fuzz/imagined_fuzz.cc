// libFuzzer target: the imagined-item decoder the replay and the learner run on every item. The
// input picks a small stack shape and then holds the item (imagined_input.h). Any input either
// decodes (and then encodes back to the same bytes) or throws ImaginedCodecError.

#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "replay/imagined_codec.h"
#include "tests/fuzz/fdp_io.h"
#include "tests/fuzz/imagined_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  socnav::fuzz::FdpReader in(data, size);
  socnav::fuzz::ImaginedInput input;
  socnav::fuzz::Visit(in, input);
  try {
    const socnav::replay::ImaginedTransitionData item =
        socnav::replay::DecodeImagined(input.shape, input.bytes);
    if (socnav::replay::EncodeImagined(input.shape, item) != input.bytes) std::abort();
  } catch (const socnav::replay::ImaginedCodecError&) {
  }
  return 0;
}
