// DdsActor on loopback, one domain per test (216-231): contiguous transition sequences, the
// resend buffer against an in-test replay's watermarks (rematch, timeout, forged marks),
// back-pressure at max_unacked_batches, and weight hot-swap with bad blobs.

#include "actors/dds_actor.h"

#include <gtest/gtest.h>
#include <torch/torch.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "common/dds/cyclone_config.h"
#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/reader.h"
#include "common/dds/topic.h"
#include "common/dds/wire_codec.h"
#include "common/dds/writer.h"
#include "common/nn/policy_net.h"
#include "common/weights/tensor_bundle.h"
#include "tests/actors/actor_test_util.h"

namespace socnav::actors {
namespace {

namespace dds = common::dds;
using std::chrono::seconds;

dds::CycloneOptions TestOptions(uint32_t domain) {
  dds::CycloneOptions options;
  options.domain_id = domain;
  options.receive_buffer_bytes =
      std::min<uint64_t>(4ull << 20, dds::GrantableReceiveBuffer(dds::ReadRmemMax()));
  return options;
}

DdsActorOptions ActorOptionsFor(uint32_t actor) {
  DdsActorOptions o;
  o.actor.actor_id = actor;
  o.actor.worlds = 2;
  o.actor.batch_steps = 1;
  o.final_ack_wait = std::chrono::milliseconds(0);
  return o;
}

// Steps `actor` until `done` holds; false after `timeout`.
bool StepUntil(DdsActor& actor, const std::function<bool()>& done,
               std::chrono::seconds timeout = seconds(10)) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    actor.Step();
  }
  return true;
}

// Takes every batch `reader` holds; returns their sequence numbers and appends their records.
std::vector<uint64_t> TakeSequences(const dds::Reader<wire::TransitionBatch>& reader,
                                    std::vector<common::StepRecord>* records = nullptr) {
  std::vector<uint64_t> out;
  dds::Samples<wire::TransitionBatch> samples(64);
  while (reader.Take(samples) > 0) {
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (!samples.valid(i)) continue;
      out.push_back(samples[i].sequence_number);
      if (records == nullptr) continue;
      std::vector<common::StepRecord> decoded;
      dds::DecodeBatch(samples[i], &decoded);
      records->insert(records->end(), decoded.begin(), decoded.end());
    }
  }
  return out;
}

TEST(DdsActor, PublishesContiguousSequencesFromOne) {
  dds::Domain domain(TestOptions(216));
  dds::Participant replay(domain);
  dds::Topic<wire::TransitionBatch> topic(replay);
  dds::Reader<wire::TransitionBatch> reader(replay, topic, dds::qos::Transitions());
  DdsActor actor(testing::SmallConfig(), ActorOptionsFor(5), domain);
  ASSERT_TRUE(reader.WaitForMatch(1, seconds(5)));

  std::vector<uint64_t> got;
  std::vector<common::StepRecord> records;
  ASSERT_TRUE(StepUntil(actor, [&] {
    for (uint64_t s : TakeSequences(reader, &records)) got.push_back(s);
    return got.size() >= 12;
  }));
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], i + 1);
  for (const common::StepRecord& r : records) EXPECT_EQ(r.actor, 5u);
  EXPECT_EQ(actor.counters().resent_batches, 0u);
}

TEST(DdsActor, ResendsWhatIsAboveTheWatermarkWhenAReplayReappears) {
  dds::Domain domain(TestOptions(217));
  dds::Participant replay(domain);
  dds::Topic<wire::TransitionBatch> topic(replay);
  dds::Topic<wire::Watermark> marks_topic(replay);
  dds::Writer<wire::Watermark> marks(replay, marks_topic, dds::qos::Watermarks());
  DdsActor actor(testing::SmallConfig(), ActorOptionsFor(6), domain);

  // No replay yet: batches 1..6 wait in the buffer.
  for (int i = 0; i < 6; ++i) actor.Step();
  EXPECT_EQ(actor.counters().unacked_batches, 6u);

  // The replay appears: everything goes, oldest first.
  auto reader =
      std::make_unique<dds::Reader<wire::TransitionBatch>>(replay, topic, dds::qos::Transitions());
  std::vector<uint64_t> got;
  ASSERT_TRUE(StepUntil(actor, [&] {
    for (uint64_t s : TakeSequences(*reader)) got.push_back(s);
    return got.size() >= 8;
  }));
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], i + 1);

  // It acknowledges 4, then crashes and comes back: 5 and later are sent again, 1..4 are not.
  marks.Write(wire::Watermark{6, 4});
  marks.Write(wire::Watermark{99, 1000});  // another actor's: ignored
  ASSERT_TRUE(StepUntil(actor, [&] { return actor.counters().watermark == 4; }));
  const uint64_t newest = got.back();
  TakeSequences(*reader);
  reader.reset();
  const uint64_t sent_before = actor.counters().sent_batches;
  const uint64_t buffered = actor.counters().unacked_batches;
  EXPECT_GE(sent_before, 8u);
  EXPECT_EQ(buffered + 4, sent_before);
  reader =
      std::make_unique<dds::Reader<wire::TransitionBatch>>(replay, topic, dds::qos::Transitions());
  got.clear();
  ASSERT_TRUE(StepUntil(actor, [&] {
    for (uint64_t s : TakeSequences(*reader)) got.push_back(s);
    return !got.empty() && got.back() > newest + 2;
  }));
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.front(), 5u);
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], i + 5);
  EXPECT_GE(actor.counters().resent_batches, newest - 4);

  // Acknowledging everything empties the buffer.
  const uint64_t last = got.back();
  marks.Write(wire::Watermark{6, last});
  ASSERT_TRUE(StepUntil(actor, [&] { return actor.counters().watermark == last; }));
  EXPECT_LE(actor.counters().unacked_batches, 1u);  // at most the batch of the last step
}

TEST(DdsActor, StopsSteppingAtMaxUnackedBatchesAndGoesOnOnceAcknowledged) {
  dds::Domain domain(TestOptions(219));
  dds::Participant replay(domain);
  dds::Topic<wire::Watermark> marks_topic(replay);
  dds::Writer<wire::Watermark> marks(replay, marks_topic, dds::qos::Watermarks());
  config::Config cfg = testing::SmallConfig();
  cfg.mutable_actor()->set_max_unacked_batches(3);
  DdsActor actor(cfg, ActorOptionsFor(7), domain);

  // No replay acknowledges anything: three batches (one per step), then the actor waits.
  for (int i = 0; i < 10; ++i) actor.Step();
  DdsActorCounters c = actor.counters();
  EXPECT_EQ(c.unacked_batches, 3u);
  EXPECT_EQ(c.loop.loop_steps, 3u);
  EXPECT_EQ(c.held_steps, 7u);

  // Two acknowledged: two more steps, then it waits again.
  marks.Write(wire::Watermark{7, 2});
  ASSERT_TRUE(StepUntil(actor, [&] { return actor.counters().watermark == 2; }));
  for (int i = 0; i < 10; ++i) actor.Step();
  c = actor.counters();
  EXPECT_EQ(c.unacked_batches, 3u);
  EXPECT_EQ(c.loop.loop_steps, 5u);
}

TEST(DdsActor, ResendsAfterTheTimeoutWithoutAcknowledgementAndRefusesForgedWatermarks) {
  dds::Domain domain(TestOptions(220));
  dds::Participant replay(domain);
  dds::Topic<wire::TransitionBatch> topic(replay);
  dds::Reader<wire::TransitionBatch> reader(replay, topic, dds::qos::Transitions());
  dds::Topic<wire::Watermark> marks_topic(replay);
  dds::Writer<wire::Watermark> marks(replay, marks_topic, dds::qos::Watermarks());
  config::Config cfg = testing::SmallConfig();
  cfg.mutable_actor()->set_max_unacked_batches(2);
  cfg.mutable_actor()->set_resend_timeout_s(0.2);
  DdsActor actor(cfg, ActorOptionsFor(8), domain);
  ASSERT_TRUE(reader.WaitForMatch(1, seconds(5)));

  // A replay that stores nothing (a failed append): 1 and 2 come again after the timeout.
  std::vector<uint64_t> got;
  ASSERT_TRUE(StepUntil(actor, [&] {
    for (uint64_t s : TakeSequences(reader)) got.push_back(s);
    return got.size() >= 4;
  }));
  EXPECT_EQ(got, (std::vector<uint64_t>{1, 2, 1, 2}));
  EXPECT_GE(actor.counters().resend_timeouts, 1u);
  EXPECT_EQ(actor.counters().loop.loop_steps, 2u) << "held at max_unacked_batches meanwhile";

  // The replay takes them; a forged watermark far ahead acknowledges nothing.
  marks.Write(wire::Watermark{8, 2});
  ASSERT_TRUE(StepUntil(actor, [&] { return actor.counters().watermark == 2; }));
  ASSERT_TRUE(StepUntil(actor, [&] { return actor.counters().sent_batches >= 4; }));
  marks.Write(wire::Watermark{8, 1000000});
  ASSERT_TRUE(StepUntil(actor, [&] { return actor.counters().refused_watermarks == 1; }));
  const DdsActorCounters c = actor.counters();
  EXPECT_EQ(c.watermark, 2u);
  EXPECT_EQ(c.unacked_batches, 2u) << "batches 3 and 4 still wait for the real replay";
}

// A serialized bundle of a fresh actor network for `cfg`, as the learner publishes it.
std::string GoodBundle(const config::Config& cfg, uint64_t version) {
  torch::manual_seed(version);
  common::nn::PolicyActor net(cfg);
  return common::weights::SerializeBundle(common::weights::MakeBundle(
      common::nn::ArchitectureId(cfg), common::weights::ArchitectureHash(net), version,
      {common::weights::ModuleEntry("actor", net)}));
}

void WriteWeights(const dds::Writer<wire::PolicyWeights>& writer, const config::Config& cfg,
                  uint64_t version, std::string bytes, uint32_t checksum) {
  torch::manual_seed(0);
  common::nn::PolicyActor net(cfg);
  std::string arch = common::nn::ArchitectureId(cfg);
  wire::PolicyWeights w{};
  w.policy_id = 0;
  w.version = version;
  w.architecture_id = arch.data();
  w.architecture_hash = common::weights::ArchitectureHash(net);
  w.bundle._buffer = reinterpret_cast<uint8_t*>(bytes.data());
  w.bundle._length = w.bundle._maximum = static_cast<uint32_t>(bytes.size());
  w.bundle._release = false;
  w.checksum = checksum;
  writer.Write(w);
}

uint32_t Crc(const std::string& bytes) {
  return static_cast<uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
}

TEST(DdsActor, RejectsBadWeightsAndSwapsInGoodOnes) {
  const config::Config cfg = testing::SmallConfig();
  dds::Domain domain(TestOptions(218));
  dds::Participant learner(domain);
  dds::Topic<wire::PolicyWeights> weights_topic(learner);
  dds::Writer<wire::PolicyWeights> weights(learner, weights_topic, dds::qos::Weights());
  dds::Topic<wire::TransitionBatch> topic(learner);
  dds::Reader<wire::TransitionBatch> reader(learner, topic, dds::qos::Transitions());
  DdsActor actor(cfg, ActorOptionsFor(7), domain);
  ASSERT_TRUE(weights.WaitForMatch(1, seconds(5)));
  // Keeps the reader from filling up (and throttling the actor) while the test waits.
  auto drained = [&](const std::function<bool()>& done) {
    return [&reader, done] {
      TakeSequences(reader);
      return done();
    };
  };

  // A flipped byte under the original checksum.
  std::string bad = GoodBundle(cfg, 5);
  const uint32_t bad_crc = Crc(bad);
  bad[bad.size() / 2] ^= 0x5a;
  WriteWeights(weights, cfg, 5, bad, bad_crc);
  const uint64_t steps_at_bad = actor.counters().loop.env_steps;
  ASSERT_TRUE(StepUntil(actor, drained([&] { return actor.counters().weights_rejected == 1; })));
  // Sound checksum, but not a bundle.
  std::string junk(1000, 'x');
  WriteWeights(weights, cfg, 5, junk, Crc(junk));
  ASSERT_TRUE(StepUntil(actor, drained([&] { return actor.counters().weights_rejected == 2; })));
  for (int i = 0; i < 3; ++i) actor.Step();
  EXPECT_GT(actor.counters().loop.env_steps, steps_at_bad);
  EXPECT_EQ(actor.counters().loop.policy_version, 0u);

  const std::string good = GoodBundle(cfg, 6);
  WriteWeights(weights, cfg, 6, good, Crc(good));
  ASSERT_TRUE(StepUntil(actor, drained([&] { return actor.counters().loop.policy_version == 6; })));
  EXPECT_EQ(actor.counters().weights_accepted, 1u);
  EXPECT_EQ(actor.counters().weights_rejected, 2u);
  TakeSequences(reader);
  std::vector<common::StepRecord> records;
  ASSERT_TRUE(StepUntil(actor, [&] {
    TakeSequences(reader, &records);
    return std::any_of(records.begin(), records.end(),
                       [](const common::StepRecord& r) { return r.step > 0; });
  }));
  for (const common::StepRecord& r : records) {
    if (r.step > 0) {
      EXPECT_EQ(r.policy_version, 6u);
    }
  }
}

}  // namespace
}  // namespace socnav::actors
