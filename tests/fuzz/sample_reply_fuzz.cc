// libFuzzer target: what the replay client does with a SampleReply before the learner or the
// model server sees it: SampleBatchFromWire, then ValidateSampleBatch. A reply that passes must
// be usable: every transition rebuilds into obs and next stacks and every imagined item decodes
// (otherwise the consumer would throw where the client promised a clean batch).

#include <fuzzer/FuzzedDataProvider.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/dds/sequence.h"
#include "idl/config.pb.h"
#include "replay/imagined_codec.h"
#include "replay/sample.h"
#include "replay/sample_batch.h"
#include "replay/sample_wire.h"
#include "sim/encoders.h"

namespace {

constexpr uint32_t kBeams = 8;
constexpr uint32_t kFrames = 2;

// The client's config: a small laser and map.
struct Client {
  socnav::config::Config cfg;
  socnav::replay::SampleLimits limits;
  Client() {
    cfg.mutable_laser()->set_beams(kBeams);
    cfg.mutable_map()->set_frames(kFrames);
    cfg.mutable_map()->set_rows(16);
    cfg.mutable_map()->set_cols(16);
    limits.beams = kBeams;
    limits.frames = kFrames;
    limits.shape = {kFrames, 16, 16};
  }
};

// Up to `max` floats, mostly in [-2, 2], sometimes anything (NaN, infinities).
float Value(FuzzedDataProvider& in) {
  return in.ConsumeBool() ? in.ConsumeFloatingPointInRange<float>(-2, 2)
                          : in.ConsumeFloatingPoint<float>();
}

template <std::size_t N>
void Fill(FuzzedDataProvider& in, float (&out)[N]) {
  for (float& v : out) v = Value(in);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  namespace replay = socnav::replay;
  namespace wire = socnav::wire;
  static const Client* client = new Client();
  FuzzedDataProvider in(data, size);

  const std::size_t items = in.ConsumeIntegralInRange<std::size_t>(0, 3);
  std::vector<wire::SampledTransition> transitions(items);
  std::vector<std::vector<wire::ScanFrame>> frames(items);
  std::vector<std::vector<std::vector<uint16_t>>> scans(items);
  for (std::size_t i = 0; i < items; ++i) {
    const std::size_t n = in.ConsumeIntegralInRange<std::size_t>(0, kFrames + 2);
    frames[i].resize(n);
    scans[i].resize(n);
    for (std::size_t f = 0; f < n; ++f) {
      scans[i][f].resize(in.ConsumeBool() ? kBeams : in.ConsumeIntegralInRange<std::size_t>(0, 12));
      for (uint16_t& mm : scans[i][f]) mm = in.ConsumeIntegral<uint16_t>();
      socnav::common::dds::BorrowSequence(&frames[i][f].scan_mm, scans[i][f].data(),
                                          scans[i][f].size());
      Fill(in, frames[i][f].pose);
    }
    wire::SampledTransition& t = transitions[i];
    socnav::common::dds::BorrowSequence(&t.frames, frames[i].data(), frames[i].size());
    Fill(in, t.obs_velocity);
    Fill(in, t.obs_goal);
    Fill(in, t.next_velocity);
    Fill(in, t.next_goal);
    Fill(in, t.action);
    t.reward = Value(in);
    t.terminal = in.ConsumeBool();
    t.truncated = in.ConsumeBool();
    t.policy_version = in.ConsumeIntegral<uint64_t>();
    t.key = in.ConsumeIntegral<uint64_t>();
  }
  const std::size_t imagined = in.ConsumeIntegralInRange<std::size_t>(0, 2);
  std::vector<std::string> bytes(imagined);
  std::vector<wire::ImaginedTransition> models(imagined);
  for (std::size_t i = 0; i < imagined; ++i) {
    bytes[i] = in.ConsumeRandomLengthString(2 * replay::EncodedImaginedSize(client->limits.shape));
    socnav::common::dds::BorrowSequence(
        &models[i].data, reinterpret_cast<uint8_t*>(bytes[i].data()), bytes[i].size());
    models[i].model_version = in.ConsumeIntegral<uint64_t>();
    models[i].policy_version = in.ConsumeIntegral<uint64_t>();
  }
  std::string error = in.ConsumeRandomLengthString(16);
  wire::SampleReply reply{};
  socnav::common::dds::BorrowSequence(&reply.items, transitions.data(), transitions.size());
  socnav::common::dds::BorrowSequence(&reply.imagined, models.data(), models.size());
  reply.error = error.data();
  reply.env_inserts = in.ConsumeIntegral<uint64_t>();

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
