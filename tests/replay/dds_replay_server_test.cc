// DdsReplayServer in this process against in-test writers and readers. Every test runs on a
// domain id of its own (200-204), loopback only.

#include "replay/dds_replay_server.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/config_loader.h"
#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/reader.h"
#include "common/dds/topic.h"
#include "common/dds/wire_codec.h"
#include "common/dds/writer.h"
#include "replay/sample.h"
#include "replay/sample_wire.h"
#include "sim/encoders.h"
#include "tests/replay/replay_dds_fixture.h"
#include "tests/replay/test_records.h"

namespace socnav::replay {
namespace {

namespace dds = common::dds;
using std::chrono::milliseconds;
using std::chrono::seconds;
using testing_dds::ServerFixture;
using testing_dds::WaitUntil;
using testing_records::MakeEpisode;

constexpr uint32_t kBeams = 90;
constexpr uint64_t kNewestPolicy = 1000;

config::Config TestConfig() {
  return common::ParseConfig(
      "laser { beams: 90 } replay { min_size_to_sample: 1 fsync: false segment_bytes: 65536 }",
      "test");
}

// Server options accepting policy versions up to kNewestPolicy.
void KnownUpToNewest(DdsReplayServerOptions* options) {
  options->known_policy_version = dds::PolicyVersionAtMost(kNewestPolicy);
}

// A sampling client: requests in its own partition, replies read from it.
class Client {
 public:
  Client(const dds::Participant& p, const std::string& id)
      : id_(id),
        requests_topic_(p),
        replies_topic_(p),
        requests_(p, requests_topic_, dds::qos::RequestReply(dds::qos::ClientPartition(id))),
        replies_(p, replies_topic_, dds::qos::RequestReply(dds::qos::ClientPartition(id))) {
    EXPECT_TRUE(requests_.WaitForMatch(1, seconds(5)));
  }

  void Request(uint64_t correlation, const std::string& table, uint32_t batch_size) {
    wire::SampleRequest r{};
    r.header.client_id = const_cast<char*>(id_.c_str());
    r.header.correlation_id = correlation;
    r.table = const_cast<char*>(table.c_str());
    r.batch_size = batch_size;
    requests_.Write(r);
  }

  // Waits up to `timeout` for the next reply and hands it to `check`; false if none came.
  bool Next(const std::function<void(const wire::SampleReply&)>& check,
            std::chrono::nanoseconds timeout = seconds(10)) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (!replies_.WaitForData(milliseconds(50))) continue;
      const auto loan = replies_.TakeLoan(1);
      if (loan.size() == 1 && loan.valid(0)) {
        check(loan[0]);
        return true;
      }
    }
    return false;
  }

 private:
  std::string id_;
  dds::Topic<wire::SampleRequest> requests_topic_;
  dds::Topic<wire::SampleReply> replies_topic_;
  dds::Writer<wire::SampleRequest> requests_;
  dds::Reader<wire::SampleReply> replies_;
};

TEST(DdsReplayServer, PublishedBatchIsStoredAndWatermarked) {
  ServerFixture f(200, "stored", TestConfig(), KnownUpToNewest);
  f.Send(3, 1, MakeEpisode(3, 1, 5, kBeams));
  ASSERT_TRUE(f.AwaitWatermark(3, 1));
  EXPECT_EQ(f.marks()[3], 1u);
  EXPECT_EQ(f.service().Watermark(3), 1u);
  EXPECT_EQ(f.service().Counters().env.items, 4u);  // steps 1..4 complete transitions
  EXPECT_EQ(f.server().counters().watermarks_published, 1u);
}

TEST(DdsReplayServer, CountsMatchPerActorAcrossTwoActors) {
  ServerFixture f(201, "two_actors", TestConfig(), KnownUpToNewest);
  for (uint64_t s = 1; s <= 3; ++s) f.Send(1, s, MakeEpisode(1, s, 4, kBeams));
  for (uint64_t s = 1; s <= 2; ++s) f.Send(2, s, MakeEpisode(2, 100 + s, 6, kBeams));
  f.Send(1, 2, MakeEpisode(1, 2, 4, kBeams));  // a resend: dropped as a duplicate
  ASSERT_TRUE(f.AwaitWatermark(1, 3));
  ASSERT_TRUE(f.AwaitWatermark(2, 2));
  ASSERT_TRUE(WaitUntil([&] { return f.service().Counters().duplicate_batches == 1; }));
  const ServiceCounters c = f.service().Counters();
  EXPECT_EQ(c.batches, 5u);
  EXPECT_EQ(c.env.items, 3u * 3 + 2u * 5);
  EXPECT_EQ(c.watermarks.at(1), 3u);
  EXPECT_EQ(c.watermarks.at(2), 2u);
}

TEST(DdsReplayServer, MalformedBatchesAreDroppedPerKindAndGoodOnesStillStored) {
  ServerFixture f(202, "malformed", TestConfig(), KnownUpToNewest);
  std::vector<common::StepRecord> short_scan = MakeEpisode(5, 1, 3, kBeams);
  for (common::StepRecord& r : short_scan) r.scan_mm.resize(kBeams - 1);
  std::vector<common::StepRecord> ragged = MakeEpisode(5, 6, 3, kBeams);
  ragged[1].scan_mm.resize(kBeams - 1);
  std::vector<common::StepRecord> nan_reward = MakeEpisode(5, 2, 3, kBeams);
  nan_reward[2].reward = std::numeric_limits<float>::quiet_NaN();
  std::vector<common::StepRecord> bad_action = MakeEpisode(5, 3, 3, kBeams);
  bad_action[1].action = {1.5f, 0.0f};
  std::vector<common::StepRecord> bad_version = MakeEpisode(5, 4, 3, kBeams);
  bad_version[2].policy_version = kNewestPolicy + 1;
  f.Send(5, 1, short_scan);
  f.Send(5, 2, nan_reward);
  f.Send(5, 3, bad_action);
  f.Send(5, 4, bad_version);
  f.Send(5, 5, ragged);
  f.Send(5, 6, MakeEpisode(5, 5, 3, kBeams));
  ASSERT_TRUE(f.AwaitWatermark(5, 6));

  const DdsReplayServerCounters d = f.server().counters();
  EXPECT_EQ(d.batches_received, 6u);
  const std::map<std::string, uint64_t> expected = {{"scan_length", 1},
                                                    {"scan_total", 1},
                                                    {"non_finite", 1},
                                                    {"action_range", 1},
                                                    {"policy_version", 1}};
  EXPECT_EQ(d.dropped, expected);
  const ServiceCounters c = f.service().Counters();
  EXPECT_EQ(c.batches, 1u);
  EXPECT_EQ(c.env.items, 2u);
  EXPECT_EQ(c.log.appends, 2u);  // the segment preamble and the good batch only
}

TEST(DdsReplayServer, SampleReplyCarriesRebuildableFramesOnlyToTheRequester) {
  ServerFixture f(203, "sample", TestConfig(), KnownUpToNewest,
                  [](ReplayService* s) { s->InsertBatch(7, 1, MakeEpisode(7, 1, 15, kBeams)); });
  Client a(f.participant(), "learner-a");
  Client b(f.participant(), "learner-b");
  for (uint64_t id = 10; id < 13; ++id) a.Request(id, kEnvTable, 4);  // several in flight
  a.Request(13, "nope", 4);

  const sim::ObstacleMapEncoder encoder(f.cfg().map(), f.cfg().laser());
  std::size_t stack = 1;
  for (int64_t d : encoder.shape()) stack *= static_cast<std::size_t>(d);
  std::vector<uint8_t> obs(stack), next(stack);
  for (uint64_t id = 10; id < 13; ++id) {
    ASSERT_TRUE(a.Next([&](const wire::SampleReply& r) {
      EXPECT_STREQ(r.header.client_id, "learner-a");
      EXPECT_EQ(r.header.correlation_id, id);
      EXPECT_STREQ(r.error, "");
      ASSERT_EQ(r.items._length, 4u);
      for (uint32_t i = 0; i < r.items._length; ++i) {
        const TransitionSample s = FromWire(r.items._buffer[i]);
        ASSERT_GE(s.frames.size(), 2u);
        EXPECT_LE(s.frames.size(), f.cfg().map().frames() + 1u);
        for (const SampleFrame& frame : s.frames) EXPECT_EQ(frame.scan_mm.size(), kBeams);
        EXPECT_NO_THROW(RebuildStacks(s, encoder, f.cfg().laser(), obs.data(), next.data()));
      }
    }));
  }
  ASSERT_TRUE(a.Next([](const wire::SampleReply& r) {
    EXPECT_EQ(r.header.correlation_id, 13u);
    EXPECT_EQ(r.items._length, 0u);
    EXPECT_NE(std::string(r.error).find("unknown table 'nope'"), std::string::npos) << r.error;
  }));
  EXPECT_FALSE(b.Next([](const wire::SampleReply&) {}, milliseconds(300)));
  EXPECT_EQ(f.server().counters().requests, 4u);
  EXPECT_EQ(f.server().counters().request_errors, 1u);
}

TEST(DdsReplayServer, RateLimiterTimeoutIsAReplyErrorAndStatsArePublished) {
  ServerFixture f(204, "stats", TestConfig(), KnownUpToNewest);
  Client a(f.participant(), "modelserver");
  a.Request(1, kEnvTable, 2);  // the table is empty: the limiter holds the sample back
  ASSERT_TRUE(a.Next([](const wire::SampleReply& r) {
    EXPECT_EQ(r.header.correlation_id, 1u);
    EXPECT_NE(std::string(r.error).find("rate limiter timeout"), std::string::npos) << r.error;
  }));

  std::vector<common::StepRecord> bad = MakeEpisode(9, 1, 3, kBeams);
  bad[0].scan_mm.clear();
  f.Send(9, 1, bad);
  f.Send(9, 2, MakeEpisode(9, 2, 3, kBeams));
  ASSERT_TRUE(f.AwaitWatermark(9, 2));

  dds::Topic<wire::Stats> topic(f.participant());
  dds::Reader<wire::Stats> stats(f.participant(), topic, dds::qos::Stats());
  std::map<std::string, double> values;
  ASSERT_TRUE(WaitUntil([&] {
    const auto loan = stats.TakeLoan();
    for (std::size_t i = 0; i < loan.size(); ++i) {
      if (!loan.valid(i)) continue;
      EXPECT_STREQ(loan[i].process, "replay-test");
      EXPECT_STREQ(loan[i].role, "replay");
      EXPECT_GT(loan[i].timestamp_ns, 0);
      values.clear();
      for (uint32_t k = 0; k < loan[i].values._length; ++k) {
        values[loan[i].values._buffer[k].name] = loan[i].values._buffer[k].value;
      }
    }
    return values.count(replay_stats::kEnvItems) && values[replay_stats::kEnvItems] == 2.0;
  }));
  EXPECT_EQ(values["dropped_scan_length"], 1.0);
  EXPECT_EQ(values["dropped_total"], 1.0);
  EXPECT_EQ(values[replay_stats::kWatermarks], 1.0);
  EXPECT_EQ(values[replay_stats::kRequestErrors], 1.0);
  EXPECT_GT(values[replay_stats::kEnvBytes], 0.0);
  EXPECT_TRUE(values.count(replay_stats::kInsertsPerS));
  EXPECT_TRUE(values.count(replay_stats::kSamplesPerS));
  EXPECT_TRUE(values.count(replay_stats::kTornTailBytes));
}

}  // namespace
}  // namespace socnav::replay
