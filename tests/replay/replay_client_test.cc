// ReplayClient and SampleStream against a DdsReplayServer in this process, plus the server's
// imagined ingest, reorder buffer and policy-version check. Every test runs on a domain id of
// its own (120-130, 132, 133, 138, 144), loopback only.

#include "replay/replay_client.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "replay/imagined_codec.h"
#include "replay/policy_version_watch.h"
#include "tests/replay/replay_dds_fixture.h"
#include "tests/replay/test_records.h"

namespace socnav::replay {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using testing_dds::ServerFixture;
using testing_dds::WaitUntil;
using testing_records::MakeEpisode;

namespace dds = common::dds;

constexpr uint32_t kBeams = 90;
constexpr uint32_t kFrames = 3;
const StackShape kShape{kFrames, 8, 12};

config::Config TestConfig() {
  return common::ParseConfig(
      "laser { beams: 90 } map { frames: 3 rows: 8 cols: 12 } "
      "replay { min_size_to_sample: 1 model_min_size_to_sample: 1 fsync: false "
      "segment_bytes: 65536 }",
      "test");
}

// The server accepts policy versions up to 1000 unless a test says otherwise.
void KnownUpTo1000(DdsReplayServerOptions* o) {
  o->known_policy_version = dds::PolicyVersionAtMost(1000);
}

// Imagined item `i`: its own stack pattern and numbers, so every item's bytes differ.
ImaginedTransitionData MakeImagined(uint32_t i) {
  ImaginedTransitionData d;
  d.stack.resize(kShape.voxels());
  d.next_stack.resize(kShape.voxels());
  for (std::size_t v = 0; v < d.stack.size(); ++v) {
    d.stack[v] = (v * 7 + i) % 5 == 0;
    d.next_stack[v] = (v + 3 * i) % 4 == 0;
  }
  d.velocity = {0.1f * i, 0.5f};
  d.goal = {0.3f, -0.01f * i};
  d.action = {0.5f, -0.25f};
  d.reward = -0.5f + 0.01f * i;
  d.next_velocity = {0.2f, 0.1f};
  d.next_goal = {0.25f, 0.0f};
  d.terminal = i % 3 == 0;
  return d;
}

ImaginedItem MakeItem(uint32_t i, uint64_t model_version, uint64_t policy_version) {
  return ImaginedItem{EncodeImagined(kShape, MakeImagined(i)), model_version, policy_version};
}

// Publishes ImaginedBatch samples as they are (malformed ones included), as a modelserver would.
// A client that writes imagined items, as the model server's rollout client does.
ReplayClientOptions Inserting() {
  ReplayClientOptions options;
  options.inserts_imagined = true;
  return options;
}

class RawImaginedWriter {
 public:
  explicit RawImaginedWriter(const dds::Participant& p)
      : topic_(p), writer_(p, topic_, dds::qos::Imagined()) {
    EXPECT_TRUE(writer_.WaitForMatch(1, seconds(5)));
  }

  void Send(uint64_t sequence, const std::vector<ImaginedItem>& items) {
    std::vector<wire::ImaginedTransition> wire_items(items.size());
    for (std::size_t i = 0; i < items.size(); ++i) {
      wire_items[i].data._buffer =
          reinterpret_cast<uint8_t*>(const_cast<char*>(items[i].data.data()));
      wire_items[i].data._length = wire_items[i].data._maximum =
          static_cast<uint32_t>(items[i].data.size());
      wire_items[i].model_version = items[i].model_version;
      wire_items[i].policy_version = items[i].policy_version;
    }
    wire::ImaginedBatch batch{};
    batch.source = const_cast<char*>("raw-modelserver");
    batch.sequence_number = sequence;
    batch.items._buffer = wire_items.data();
    batch.items._length = batch.items._maximum = static_cast<uint32_t>(wire_items.size());
    writer_.Write(batch);
  }

 private:
  dds::Topic<wire::ImaginedBatch> topic_;
  dds::Writer<wire::ImaginedBatch> writer_;
};

TEST(ReplayClient, EnvSampleEqualsWhatWasStored) {
  ServerFixture f(120, "client_env", TestConfig(), KnownUpTo1000);
  const std::vector<common::StepRecord> episode = MakeEpisode(4, 1, 6, kBeams);
  f.Send(4, 1, episode);
  ASSERT_TRUE(f.AwaitWatermark(4, 1));

  ReplayClient client(f.cfg(), f.participant(), "learner");
  const uint64_t id = client.Request(kEnvTable, 16);
  const std::optional<SampleBatch> reply = client.NextReply(kEnvTable, seconds(10));
  ASSERT_TRUE(reply);
  EXPECT_EQ(reply->correlation_id, id);
  EXPECT_EQ(reply->table, kEnvTable);
  EXPECT_EQ(reply->error, "");
  EXPECT_EQ(reply->env_inserts, 5u);  // steps 1..5 complete transitions
  EXPECT_TRUE(reply->imagined.empty());
  ASSERT_EQ(reply->transitions.size(), 16u);
  std::map<std::size_t, uint64_t> key_of_step;  // the key travels: one per stored transition
  std::set<uint64_t> keys;
  for (const TransitionSample& s : reply->transitions) {
    ASSERT_FALSE(s.frames.empty());
    // The newest frame names the step: scans differ from step to step.
    std::size_t k = 0;
    while (k < episode.size() && episode[k].scan_mm != s.frames.back().scan_mm) ++k;
    ASSERT_TRUE(k >= 1 && k < episode.size());
    const std::size_t first = k >= kFrames ? k - kFrames : 0;
    ASSERT_EQ(s.frames.size(), k - first + 1);
    for (std::size_t j = 0; j < s.frames.size(); ++j) {
      EXPECT_EQ(s.frames[j].scan_mm, episode[first + j].scan_mm);
      EXPECT_EQ(s.frames[j].pose, episode[first + j].pose);
    }
    EXPECT_EQ(s.obs_velocity, episode[k - 1].velocity);
    EXPECT_EQ(s.obs_goal, episode[k - 1].goal_local);
    EXPECT_EQ(s.next_velocity, episode[k].velocity);
    EXPECT_EQ(s.next_goal, episode[k].goal_local);
    EXPECT_EQ(s.action, episode[k].action);
    EXPECT_EQ(s.reward, episode[k].reward);
    EXPECT_EQ(s.terminal, episode[k].terminal);
    EXPECT_EQ(s.truncated, episode[k].truncated);
    EXPECT_EQ(s.policy_version, episode[k].policy_version);
    const auto [it, first_draw] = key_of_step.emplace(k, s.key);
    EXPECT_EQ(it->second, s.key) << "step " << k << " came with two keys";
    if (first_draw) keys.insert(s.key);
  }
  EXPECT_EQ(keys.size(), key_of_step.size()) << "two steps came with one key";
  EXPECT_GT(keys.size(), 1u);
  EXPECT_EQ(client.in_flight(kEnvTable), 0u);
}

TEST(ReplayClient, KRequestsInFlightAreAllAnsweredAndTablesKeptApart) {
  ServerFixture f(121, "client_k", TestConfig(), KnownUpTo1000);
  f.Send(1, 1, MakeEpisode(1, 1, 4, kBeams));
  ASSERT_TRUE(f.AwaitWatermark(1, 1));
  ReplayClient client(f.cfg(), f.participant(), "learner", Inserting());
  client.InsertImagined({MakeItem(1, 2, 3)}, 8);
  ASSERT_TRUE(WaitUntil([&] { return f.service().Counters().model.items == 1; }));

  std::set<uint64_t> env_ids;
  for (int i = 0; i < 6; ++i) env_ids.insert(client.Request(kEnvTable, 2));
  const uint64_t model_id = client.Request(kModelTable, 3);
  EXPECT_EQ(env_ids.size(), 6u);
  EXPECT_EQ(env_ids.count(model_id), 0u);
  EXPECT_EQ(client.in_flight(kEnvTable) + client.in_flight(kModelTable), 7u);

  std::set<uint64_t> answered;
  for (int i = 0; i < 6; ++i) {
    const std::optional<SampleBatch> r = client.NextReply(kEnvTable, seconds(10));
    ASSERT_TRUE(r);
    EXPECT_EQ(r->table, kEnvTable);
    EXPECT_EQ(r->transitions.size(), 2u);
    answered.insert(r->correlation_id);
  }
  EXPECT_EQ(answered, env_ids);
  EXPECT_FALSE(client.NextReply(kEnvTable, milliseconds(200)));
  // The model reply waited for its own caller while the env ones were taken.
  const std::optional<SampleBatch> m = client.NextReply(kModelTable, seconds(10));
  ASSERT_TRUE(m);
  EXPECT_EQ(m->correlation_id, model_id);
  EXPECT_EQ(m->imagined.size(), 3u);
  EXPECT_EQ(client.in_flight(kEnvTable) + client.in_flight(kModelTable), 0u);
}

TEST(ReplayClient, ImaginedItemsComeBackByteIdenticalWithTheirVersions) {
  ServerFixture f(122, "client_model", TestConfig(), KnownUpTo1000);
  ReplayClient client(f.cfg(), f.participant(), "modelserver", Inserting());
  std::vector<ImaginedItem> items;
  for (uint32_t i = 0; i < 7; ++i) items.push_back(MakeItem(i, 40 + i, 500 + i));
  client.InsertImagined(items, 3);  // samples of 3, 3 and 1
  ASSERT_TRUE(WaitUntil([&] { return f.service().Counters().model.items == 7; }));
  EXPECT_EQ(f.server().counters().imagined_batches_received, 3u);
  EXPECT_EQ(f.server().counters().imagined_stored, 7u);

  std::map<std::string, std::pair<uint64_t, uint64_t>> sent;
  for (const ImaginedItem& item : items) {
    sent[item.data] = {item.model_version, item.policy_version};
  }
  SampleStream stream(&client, kModelTable, 20, 2);
  for (int r = 0; r < 3; ++r) {
    const std::optional<SampleBatch> reply = stream.Next(seconds(10));
    ASSERT_TRUE(reply);
    EXPECT_EQ(reply->error, "");
    EXPECT_EQ(reply->env_inserts, 0u);
    ASSERT_EQ(reply->imagined.size(), 20u);
    for (const ImaginedItem& got : reply->imagined) {
      const auto it = sent.find(got.data);
      ASSERT_NE(it, sent.end()) << "an item that was never inserted";
      EXPECT_EQ(got.model_version, it->second.first);
      EXPECT_EQ(got.policy_version, it->second.second);
      EXPECT_NO_THROW(DecodeImagined(kShape, got.data));
    }
  }
  // The stream keeps its depth: one new request per reply taken (3 taken + 2), and 2 outstanding
  // whether still in flight or arrived and waiting to be taken.
  EXPECT_TRUE(WaitUntil([&] { return f.server().counters().requests >= 5; }));
  EXPECT_EQ(client.outstanding(kModelTable), 2u);
  EXPECT_EQ(f.server().counters().requests, 5u);
}

TEST(ReplayClient, StreamDepthCountsRepliesWaitingToBeTaken) {
  ServerFixture f(132, "client_depth", TestConfig(), KnownUpTo1000);
  f.Send(1, 1, MakeEpisode(1, 1, 4, kBeams));
  ASSERT_TRUE(f.AwaitWatermark(1, 1));
  ReplayClient client(f.cfg(), f.participant(), "learner");
  constexpr uint32_t kDepth = 2;
  SampleStream stream(&client, kEnvTable, 2, kDepth);
  for (uint32_t taken = 1; taken <= 4; ++taken) {
    // Every reply asked for arrives before the next one is taken: a stream that counted only
    // the requests in flight would ask for kDepth more each time.
    ASSERT_TRUE(WaitUntil([&] { return client.in_flight(kEnvTable) == 0; }));
    EXPECT_EQ(client.outstanding(kEnvTable), kDepth);
    ASSERT_TRUE(stream.Next(seconds(10)));
    EXPECT_EQ(client.outstanding(kEnvTable), kDepth) << "after " << taken << " taken";
    ASSERT_TRUE(WaitUntil([&] { return f.server().counters().requests >= kDepth + taken; }));
  }
  ASSERT_TRUE(WaitUntil([&] { return client.in_flight(kEnvTable) == 0; }));
  EXPECT_EQ(f.server().counters().requests, kDepth + 4);
  EXPECT_EQ(client.outstanding(kEnvTable), kDepth);
}

TEST(ReplayClient, BadInsertsAndOversizedRequestsAreErrors) {
  ServerFixture f(123, "client_errors", TestConfig(), KnownUpTo1000);
  ReplayClient client(f.cfg(), f.participant(), "modelserver", Inserting());
  std::vector<ImaginedItem> items = {MakeItem(1, 1, 1), MakeItem(2, 1, 1)};
  items[1].data.pop_back();
  ReplayClient sampling_only(f.cfg(), f.participant(), "learner");
  EXPECT_THROW(sampling_only.InsertImagined({MakeItem(1, 1, 1)}, 4), std::logic_error)
      << "no imagined writer without inserts_imagined";
  EXPECT_THROW(client.InsertImagined(items, 4), std::invalid_argument);
  EXPECT_THROW(client.InsertImagined({MakeItem(1, 1, 1)}, 0), std::invalid_argument);

  client.Request(kModelTable, 1u << 30);
  const std::optional<SampleBatch> r = client.NextReply(kModelTable, seconds(10));
  ASSERT_TRUE(r);
  EXPECT_NE(r->error.find("above the limit"), std::string::npos) << r->error;
  client.Request(kModelTable, 1);  // the table is empty: the rate limiter times out
  const std::optional<SampleBatch> empty = client.NextReply(kModelTable, seconds(10));
  ASSERT_TRUE(empty);
  EXPECT_NE(empty->error.find("rate limiter timeout: table 'model'"), std::string::npos)
      << empty->error;
  EXPECT_EQ(f.service().Counters().model.items, 0u);
}

TEST(DdsReplayServerImagined, MalformedItemsAreDroppedPerKindAndGoodOnesStored) {
  ServerFixture f(124, "imagined_malformed", TestConfig(), KnownUpTo1000);
  RawImaginedWriter writer(f.participant());
  ImaginedItem short_data = MakeItem(1, 1, 1);
  short_data.data.resize(short_data.data.size() - 1);
  ImaginedItem nan_reward = MakeItem(2, 1, 1);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // The reward follows both stacks and three pairs of floats.
  std::memcpy(&nan_reward.data[2 * ((kShape.voxels() + 7) / 8) + 24], &nan, 4);
  ImaginedItem bad_flag = MakeItem(3, 1, 1);
  bad_flag.data.back() = '\7';
  ImaginedItem unknown_policy = MakeItem(4, 1, 1001);
  writer.Send(1, {short_data, MakeItem(5, 9, 1000), nan_reward, bad_flag, unknown_policy,
                  MakeItem(6, 9, 0)});
  ASSERT_TRUE(WaitUntil([&] { return f.server().counters().imagined_batches_received == 1; }));

  const DdsReplayServerCounters d = f.server().counters();
  const std::map<std::string, uint64_t> expected = {
      {"size", 1}, {"non_finite", 1}, {"flag", 1}, {"policy_version", 1}};
  EXPECT_EQ(d.dropped_imagined, expected);
  EXPECT_EQ(d.imagined_stored, 2u);
  EXPECT_EQ(f.service().Counters().model.items, 2u);
  EXPECT_TRUE(d.dropped.empty());  // transition drops are counted apart

  std::map<std::string, double> stats;
  for (const auto& [name, value] : f.server().StatValues()) stats[name] = value;
  EXPECT_EQ(stats["dropped_imagined"], 4.0);
  EXPECT_EQ(stats["dropped_imagined_size"], 1.0);
  EXPECT_EQ(stats["dropped_total"], 0.0);
  EXPECT_EQ(stats[replay_stats::kImaginedBatches], 1.0);
  EXPECT_TRUE(stats.count(replay_stats::kModelInsertsPerS));
}

TEST(DdsReplayServerReorder, NewestBatchFirstStillStoresAllInOrder) {
  ServerFixture f(125, "reorder", TestConfig(), KnownUpTo1000);
  constexpr uint64_t kN = 6;
  f.Send(2, kN, MakeEpisode(2, kN, 3, kBeams));  // the newest overtakes the resent ones
  ASSERT_TRUE(WaitUntil([&] { return f.server().counters().reorder.held == 1; }));
  EXPECT_EQ(f.service().Watermark(2), 0u);  // neither stored nor acknowledged yet
  EXPECT_EQ(f.service().Counters().log.appends, 0u);
  for (uint64_t s = 1; s < kN; ++s) f.Send(2, s, MakeEpisode(2, s, 3, kBeams));
  ASSERT_TRUE(f.AwaitWatermark(2, kN));

  const ServiceCounters c = f.service().Counters();
  EXPECT_EQ(c.watermarks.at(2), kN);
  EXPECT_EQ(c.batches, kN);
  EXPECT_EQ(c.duplicate_batches, 0u);
  EXPECT_EQ(c.env.items, kN * 2);
  const ReorderCounters r = f.server().counters().reorder;
  EXPECT_EQ(r.held, 0u);
  EXPECT_EQ(r.held_ever, 1u);
  EXPECT_EQ(r.released, 1u);
}

TEST(DdsReplayServerReorder, AMalformedBatchDoesNotHoldBackTheOnesAfterIt) {
  ServerFixture f(126, "reorder_malformed", TestConfig(), KnownUpTo1000);
  std::vector<common::StepRecord> bad = MakeEpisode(3, 2, 3, kBeams);
  bad[1].scan_mm.resize(kBeams - 1);
  f.Send(3, 1, MakeEpisode(3, 1, 3, kBeams));
  f.Send(3, 3, MakeEpisode(3, 3, 3, kBeams));
  f.Send(3, 2, bad);
  ASSERT_TRUE(f.AwaitWatermark(3, 3));
  EXPECT_EQ(f.service().Counters().batches, 2u);
  EXPECT_EQ(f.server().counters().dropped.at("scan_total"), 1u);
  EXPECT_EQ(f.server().counters().reorder.held, 0u);
}

TEST(DdsReplayServerVersions, VersionsAboveTheNewestPublishedAreDropped) {
  // The watch needs the fixture's participant and the server the watch: it is made once the
  // fixture is, before any batch is sent, and outlives the server.
  std::unique_ptr<PolicyVersionWatch> watch;
  ServerFixture f(127, "versions", TestConfig(), [&watch](DdsReplayServerOptions* o) {
    o->known_policy_version = [&watch](uint64_t v) { return watch->Known(v); };
  });
  watch = std::make_unique<PolicyVersionWatch>(f.participant(), std::chrono::nanoseconds::zero());
  EXPECT_TRUE(watch->Known(0));
  EXPECT_FALSE(watch->Known(1));

  dds::Topic<wire::PolicyWeights> topic(f.participant());
  dds::Writer<wire::PolicyWeights> weights(f.participant(), topic, dds::qos::Weights());
  wire::PolicyWeights w{};
  w.policy_id = 0;
  w.version = 103;
  w.architecture_id = const_cast<char*>("test");
  weights.Write(w);
  ASSERT_TRUE(WaitUntil([&] { return watch->Newest() == 103; }));

  std::vector<common::StepRecord> too_new = MakeEpisode(6, 1, 3, kBeams);  // versions 100..102
  too_new[2].policy_version = 104;
  f.Send(6, 1, too_new);
  f.Send(6, 2, MakeEpisode(6, 2, 4, kBeams));  // versions 100..103: stored
  ASSERT_TRUE(f.AwaitWatermark(6, 2));
  EXPECT_EQ(f.server().counters().dropped.at("policy_version"), 1u);
  EXPECT_EQ(f.service().Counters().batches, 1u);

  RawImaginedWriter writer(f.participant());
  writer.Send(1, {MakeItem(1, 1, 103), MakeItem(2, 1, 104), MakeItem(3, 1, 0)});
  ASSERT_TRUE(WaitUntil([&] { return f.server().counters().imagined_batches_received == 1; }));
  EXPECT_EQ(f.server().counters().dropped_imagined.at("policy_version"), 1u);
  EXPECT_EQ(f.service().Counters().model.items, 2u);

  w.version = 110;  // a newer policy makes 104 known
  weights.Write(w);
  ASSERT_TRUE(WaitUntil([&] { return watch->Known(104); }));
}

TEST(PolicyVersionWatch, WithinTheStartupGraceAVersionWaitsForItsWeights) {
  dds::Domain domain(testing_dds::TestOptions(130));
  dds::Participant participant(domain);
  PolicyVersionWatch watch(participant, seconds(20));
  dds::Topic<wire::PolicyWeights> topic(participant);
  dds::Writer<wire::PolicyWeights> weights(participant, topic, dds::qos::Weights());
  ASSERT_TRUE(weights.WaitForMatch(1, seconds(5)));
  std::thread late([&] {
    std::this_thread::sleep_for(milliseconds(200));
    wire::PolicyWeights w{};
    w.version = 7;
    w.architecture_id = const_cast<char*>("test");
    weights.Write(w);
  });
  EXPECT_TRUE(watch.Known(7));  // the weights came after the question, within the grace
  late.join();
  EXPECT_EQ(watch.Newest(), 7u);
}

TEST(ReplayClient, RepliesToRequestsNotInFlightAreDropped) {
  ServerFixture f(128, "client_stray", TestConfig(), KnownUpTo1000);
  f.Send(1, 1, MakeEpisode(1, 1, 4, kBeams));
  ASSERT_TRUE(f.AwaitWatermark(1, 1));
  ReplayClient client(f.cfg(), f.participant(), "learner");
  // A reply to a request this client never sent (e.g. one of an earlier client of its id).
  dds::Topic<wire::SampleReply> topic(f.participant());
  dds::Writer<wire::SampleReply> stray(
      f.participant(), topic, dds::qos::RequestReply(dds::qos::ClientPartition("learner")));
  ASSERT_TRUE(stray.WaitForMatch(1, seconds(5)));
  wire::SampleReply reply{};
  reply.header.client_id = const_cast<char*>("learner");
  reply.header.correlation_id = 42;
  reply.error = const_cast<char*>("");
  stray.Write(reply);
  EXPECT_FALSE(client.NextReply(kEnvTable, milliseconds(300)));

  const uint64_t id = client.Request(kEnvTable, 1);
  const std::optional<SampleBatch> r = client.NextReply(kEnvTable, seconds(10));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->correlation_id, id);
  EXPECT_FALSE(client.NextReply(kEnvTable, milliseconds(100)));
}

TEST(ReplayClient, RequestsOfAReplayThatWentAwayAreNoLongerInFlight) {
  dds::Domain domain(testing_dds::TestOptions(129));
  dds::Participant participant(domain);
  const config::Config cfg = TestConfig();
  ReplayClientOptions quick;
  quick.match_timeout = milliseconds(200);
  ReplayClient client(cfg, participant, "learner", quick);
  EXPECT_FALSE(client.connected());
  client.Request(kEnvTable, 1);  // nobody to send it to: not in flight
  EXPECT_EQ(client.in_flight(kEnvTable), 0u);

  // A replay that takes requests and never answers, then goes.
  dds::Topic<wire::SampleRequest> topic(participant);
  auto silent = std::make_unique<dds::Reader<wire::SampleRequest>>(
      participant, topic, dds::qos::RequestReply(dds::qos::kAllClientsPartition));
  ASSERT_TRUE(WaitUntil([&] { return client.connected(); }));
  SampleStream stream(&client, kEnvTable, 4, 3);
  EXPECT_EQ(client.in_flight(kEnvTable), 3u);
  ASSERT_TRUE(WaitUntil([&] { return silent->TakeLoan().size() > 0; }));
  silent.reset();
  ASSERT_TRUE(WaitUntil([&] { return client.in_flight(kEnvTable) == 0; }));
  EXPECT_FALSE(stream.Next(milliseconds(50)));
  EXPECT_EQ(client.in_flight(kEnvTable), 0u);  // no replay: nothing is sent
}

TEST(ReplayClient, ARequestWhoseReplyNeverComesIsAskedAgainAfterTheReplyTimeout) {
  dds::Domain domain(testing_dds::TestOptions(144));
  dds::Participant participant(domain);
  ReplayClientOptions quick;
  quick.reply_timeout = milliseconds(400);
  ReplayClient client(TestConfig(), participant, "learner", quick);
  // A replay that stays matched and never answers (as if every reply were lost).
  dds::Topic<wire::SampleRequest> topic(participant);
  dds::Reader<wire::SampleRequest> silent(participant, topic,
                                          dds::qos::RequestReply(dds::qos::kAllClientsPartition));
  ASSERT_TRUE(WaitUntil([&] { return client.connected(); }));
  SampleStream stream(&client, kEnvTable, 4, 2);
  EXPECT_EQ(client.in_flight(kEnvTable), 2u);
  EXPECT_FALSE(stream.Next(milliseconds(100)));
  EXPECT_EQ(client.in_flight(kEnvTable), 2u);  // not yet expired
  ASSERT_TRUE(WaitUntil([&] { return client.in_flight(kEnvTable) == 0; }, seconds(5)));
  EXPECT_FALSE(stream.Next(milliseconds(10)));
  EXPECT_EQ(client.in_flight(kEnvTable), 2u);  // asked again
  std::size_t received = 0;
  ASSERT_TRUE(WaitUntil([&] {
    received += silent.TakeLoan(16).size();
    return received >= 4;
  }));
}

TEST(DdsReplayServerClients, AStreamOfNewClientIdsDoesNotStallARealClient) {
  ServerFixture f(138, "client_flood", TestConfig(), KnownUpTo1000);
  f.Send(1, 1, MakeEpisode(1, 1, 4, kBeams));
  ASSERT_TRUE(f.AwaitWatermark(1, 1));
  // 80 requests of client ids nobody reads replies for; each once held the request thread for
  // reply_match_timeout (2 s) while its new reply writer waited for a reader.
  dds::Topic<wire::SampleRequest> topic(f.participant());
  dds::Writer<wire::SampleRequest> ghosts(
      f.participant(), topic, dds::qos::RequestReply(dds::qos::ClientPartition("ghost")));
  ASSERT_TRUE(ghosts.WaitForMatch(1, seconds(5)));
  std::vector<std::string> ids;
  for (int i = 0; i < 80; ++i) ids.push_back("ghost-" + std::to_string(i));
  for (const std::string& id : ids) {
    wire::SampleRequest request{};
    request.header.client_id = const_cast<char*>(id.c_str());
    request.header.correlation_id = 1;
    request.table = const_cast<char*>(kEnvTable);
    request.batch_size = 1;
    ghosts.Write(request);
  }
  ReplayClient client(f.cfg(), f.participant(), "learner");
  const uint64_t id = client.Request(kEnvTable, 2);
  const std::optional<SampleBatch> reply = client.NextReply(kEnvTable, seconds(20));
  ASSERT_TRUE(reply) << "the real client's request waited behind the ghosts";
  EXPECT_EQ(reply->correlation_id, id);
  EXPECT_TRUE(reply->error.empty()) << reply->error;
}

TEST(ReplayClient, AMalformedReplyComesBackAsAnErrorWithNoItems) {
  dds::Domain domain(testing_dds::TestOptions(133));
  dds::Participant participant(domain);
  const config::Config cfg = TestConfig();
  ReplayClient client(cfg, participant, "learner");
  // A broken or hostile replay: it answers with a transition of 3-range scans.
  dds::Topic<wire::SampleRequest> requests_topic(participant);
  dds::Topic<wire::SampleReply> replies_topic(participant);
  dds::Reader<wire::SampleRequest> requests(participant, requests_topic,
                                            dds::qos::RequestReply(dds::qos::kAllClientsPartition));
  dds::Writer<wire::SampleReply> replies(
      participant, replies_topic, dds::qos::RequestReply(dds::qos::ClientPartition("learner")));
  ASSERT_TRUE(WaitUntil([&] { return client.connected(); }));
  ASSERT_TRUE(replies.WaitForMatch(1, seconds(5)));

  const uint64_t id = client.Request(kEnvTable, 1);
  ASSERT_TRUE(WaitUntil([&] { return requests.TakeLoan().size() > 0; }));
  std::vector<uint16_t> scan = {1000, 1000, 1000};
  std::vector<wire::ScanFrame> frames(2);
  for (wire::ScanFrame& f : frames) {
    f.scan_mm._buffer = scan.data();
    f.scan_mm._length = f.scan_mm._maximum = static_cast<uint32_t>(scan.size());
    f.scan_mm._release = false;
  }
  wire::SampledTransition item{};
  item.frames._buffer = frames.data();
  item.frames._length = item.frames._maximum = static_cast<uint32_t>(frames.size());
  item.frames._release = false;
  wire::SampleReply reply{};
  reply.header.client_id = const_cast<char*>("learner");
  reply.header.correlation_id = id;
  reply.error = const_cast<char*>("");
  reply.items._buffer = &item;
  reply.items._length = reply.items._maximum = 1;
  reply.items._release = false;
  replies.Write(reply);

  const std::optional<SampleBatch> r = client.NextReply(kEnvTable, seconds(10));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->correlation_id, id);
  EXPECT_TRUE(r->transitions.empty());
  EXPECT_EQ(r->error.rfind("malformed reply: ", 0), 0u) << r->error;
  EXPECT_EQ(client.malformed_replies(), 1u);
  EXPECT_EQ(client.in_flight(kEnvTable), 0u) << "answered, though with an error";
}

}  // namespace
}  // namespace socnav::replay
