// libFuzzer target: what the replay client does with a SampleReply before the learner or the
// model server sees it: SampleBatchFromWire, then ValidateSampleBatch. A reply that passes must
// be usable: every transition rebuilds into obs and next stacks and every imagined item decodes
// (otherwise the consumer would throw where the client promised a clean batch). The input's
// layout is sample_reply_input.h's.

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <vector>

#include "replay/imagined_codec.h"
#include "replay/sample.h"
#include "replay/sample_batch.h"
#include "replay/sample_wire.h"
#include "sim/encoders.h"
#include "tests/fuzz/fdp_io.h"
#include "tests/fuzz/sample_reply_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  namespace replay = socnav::replay;
  static const socnav::fuzz::ReplyClient* client = new socnav::fuzz::ReplyClient();
  socnav::fuzz::FdpReader in(data, size);
  socnav::fuzz::ReplyInput input;
  socnav::fuzz::Visit(in, input);
  const socnav::fuzz::WireReply wire_reply(input);
  const socnav::wire::SampleReply& reply = wire_reply.reply();

  const replay::SampleBatch batch = replay::SampleBatchFromWire(reply, "env");
  if (replay::ValidateSampleBatch(batch, client->limits)) return 0;
  static const socnav::sim::ObstacleMapEncoder encoder(client->cfg.map(), client->cfg.laser());
  std::vector<uint8_t> obs(client->limits.shape.voxels()), next(obs.size());
  for (const replay::TransitionSample& t : batch.transitions) {
    try {
      replay::RebuildStacks(t, encoder, client->cfg.laser(), obs.data(), next.data());
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "validated, yet not rebuildable: %s\n", e.what());
      std::abort();
    }
  }
  for (const replay::ImaginedItem& item : batch.imagined) {
    try {
      replay::DecodeImagined(client->limits.shape, item.data);
    } catch (const replay::ImaginedCodecError& e) {
      std::fprintf(stderr, "validated, yet not decodable: %s\n", e.what());
      std::abort();
    }
  }
  return 0;
}
