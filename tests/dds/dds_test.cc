// DDS wrappers, QoS profiles, generated Cyclone config and the wire codec. Every test runs
// on a domain id of its own (180-189), loopback only, inside this process.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/dds/batching_reader.h"
#include "common/dds/cyclone_config.h"
#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/reader.h"
#include "common/dds/stats_publisher.h"
#include "common/dds/topic.h"
#include "common/dds/wire_codec.h"
#include "common/dds/writer.h"
#include "tests/replay/test_records.h"

namespace socnav::common::dds {
namespace {

using replay::testing_records::ExpectSameRecord;
using replay::testing_records::RandomRecord;
using std::chrono::milliseconds;
using std::chrono::seconds;

// Loopback options on `domain` with a receive buffer this machine grants.
CycloneOptions TestOptions(uint32_t domain) {
  CycloneOptions options;
  options.domain_id = domain;
  options.receive_buffer_bytes =
      std::min<uint64_t>(4ull << 20, GrantableReceiveBuffer(ReadRmemMax()));
  return options;
}

TEST(DdsTransport, TransitionBatchRoundTripKeepsEveryField) {
  Domain domain(TestOptions(180));
  Participant participant(domain);
  Topic<wire::TransitionBatch> topic(participant);
  Reader<wire::TransitionBatch> reader(participant, topic, qos::Transitions());
  Writer<wire::TransitionBatch> writer(participant, topic, qos::Transitions());
  ASSERT_TRUE(writer.WaitForMatch(1, seconds(5)));

  std::mt19937 rng(1);
  std::vector<common::StepRecord> steps;
  for (uint32_t i = 0; i < 64; ++i) steps.push_back(RandomRecord(rng, 7, i, 360));
  BatchEncoder encoder;
  writer.Write(encoder.Encode(7, 42, steps));

  ASSERT_TRUE(reader.WaitForData(seconds(5)));
  Samples<wire::TransitionBatch> samples(4);
  ASSERT_EQ(reader.Take(samples), 1u);
  ASSERT_TRUE(samples.valid(0));
  const wire::TransitionBatch& got = samples[0];
  EXPECT_EQ(got.actor, 7u);
  EXPECT_EQ(got.sequence_number, 42u);
  ASSERT_EQ(StepCount(got), 64u);
  std::vector<common::StepRecord> decoded;
  DecodeBatch(got, &decoded);
  ASSERT_EQ(decoded.size(), 64u);
  for (uint32_t i = 0; i < 64; ++i) ExpectSameRecord(decoded[i], steps[i]);
}

TEST(DdsTransport, BatchedWriterAndBatchingReaderDeliverEveryBatchInOrder) {
  Domain domain(TestOptions(187));
  Participant participant(domain);
  Topic<wire::TransitionBatch> topic(participant);
  // Passes of 8, fewer than are sent: several passes, some filled by the listener, some by Pop.
  BatchingReader<wire::TransitionBatch> reader(participant, topic, qos::Transitions(), 8);
  Writer<wire::TransitionBatch> writer(participant, topic, qos::Transitions(), Sending::kBatched);
  ASSERT_TRUE(writer.WaitForMatch(1, seconds(5)));

  std::mt19937 rng(2);
  std::vector<common::StepRecord> steps;
  for (uint32_t i = 0; i < 32; ++i) steps.push_back(RandomRecord(rng, 3, i, 360));
  BatchEncoder encoder;
  constexpr uint64_t kBatches = 50;
  for (uint64_t sequence = 1; sequence <= kBatches; ++sequence) {
    writer.Write(encoder.Encode(3, sequence, steps));
  }
  writer.Flush();

  std::vector<uint64_t> got;
  const auto deadline = std::chrono::steady_clock::now() + seconds(10);
  while (got.size() < kBatches && std::chrono::steady_clock::now() < deadline) {
    const Samples<wire::TransitionBatch>& taken = reader.Pop(milliseconds(100));
    EXPECT_LE(taken.size(), reader.pass_capacity());
    for (std::size_t i = 0; i < taken.size(); ++i) {
      ASSERT_TRUE(taken.valid(i));
      ASSERT_EQ(StepCount(taken[i]), 32u);
      got.push_back(taken[i].sequence_number);
    }
  }
  std::vector<uint64_t> expected(kBatches);
  std::iota(expected.begin(), expected.end(), 1);
  EXPECT_EQ(got, expected);
  EXPECT_EQ(reader.Pop(milliseconds(50)).size(), 0u);  // nothing more arrives
}

// A PolicyWeights sample with a `bytes`-long bundle whose content depends on `version`.
struct OwnedWeights {
  std::vector<uint8_t> bundle;
  std::string arch = "td3-seed";
  wire::PolicyWeights sample{};
};

void FillWeights(uint64_t version, std::size_t bytes, OwnedWeights* w) {
  w->bundle.resize(bytes);
  for (std::size_t i = 0; i < bytes; ++i) w->bundle[i] = static_cast<uint8_t>(i * 31 + version);
  w->sample.policy_id = 0;
  w->sample.version = version;
  w->sample.architecture_id = w->arch.data();
  w->sample.architecture_hash = 0x1234abcd5678ef00ull;
  w->sample.bundle._buffer = w->bundle.data();
  w->sample.bundle._length = w->sample.bundle._maximum = static_cast<uint32_t>(bytes);
  w->sample.bundle._release = false;
  w->sample.checksum = static_cast<uint32_t>(version * 7);
}

TEST(DdsTransport, LateWeightsReaderGetsOnlyTheNewestVersionIntact) {
  Domain domain(TestOptions(181));
  Participant learner(domain);
  Participant robot(domain);
  Topic<wire::PolicyWeights> learner_topic(learner);
  Writer<wire::PolicyWeights> writer(learner, learner_topic, qos::Weights());
  constexpr std::size_t kBundle = 2u << 20;
  OwnedWeights w;
  for (uint64_t version = 1; version <= 3; ++version) {
    FillWeights(version, kBundle, &w);
    writer.Write(w.sample);
  }

  Topic<wire::PolicyWeights> robot_topic(robot);
  Reader<wire::PolicyWeights> reader(robot, robot_topic, qos::Weights());
  ASSERT_TRUE(reader.WaitForData(seconds(5)));
  {
    Loan<wire::PolicyWeights> loan = reader.TakeLoan(8);
    ASSERT_EQ(loan.size(), 1u);
    ASSERT_TRUE(loan.valid(0));
    const wire::PolicyWeights& got = loan[0];
    EXPECT_EQ(got.version, 3u);
    EXPECT_STREQ(got.architecture_id, "td3-seed");
    EXPECT_EQ(got.architecture_hash, 0x1234abcd5678ef00ull);
    EXPECT_EQ(got.checksum, 21u);
    ASSERT_EQ(got.bundle._length, kBundle);
    EXPECT_EQ(std::memcmp(got.bundle._buffer, w.bundle.data(), kBundle), 0);
  }
  EXPECT_FALSE(reader.WaitForData(milliseconds(200)));
}

// One request/reply client: its own partition for both directions.
struct Client {
  Client(const Participant& p, const Topic<wire::SampleRequest>& requests,
         const Topic<wire::SampleReply>& replies, const std::string& id)
      : id(id),
        writer(p, requests, qos::RequestReply(qos::ClientPartition(id))),
        reader(p, replies, qos::RequestReply(qos::ClientPartition(id))) {}
  std::string id;
  Writer<wire::SampleRequest> writer;
  Reader<wire::SampleReply> reader;
};

TEST(DdsTransport, RequestReplyClientsGetOnlyTheirOwnReplies) {
  Domain domain(TestOptions(182));
  Participant server(domain);
  Topic<wire::SampleRequest> server_requests(server);
  Topic<wire::SampleReply> server_replies(server);
  Reader<wire::SampleRequest> request_reader(server, server_requests,
                                             qos::RequestReply(qos::kAllClientsPartition));
  std::map<std::string, Writer<wire::SampleReply>> reply_writers;
  for (const char* id : {"learner", "modelserver"}) {
    reply_writers.emplace(id,
                          Writer<wire::SampleReply>(server, server_replies,
                                                    qos::RequestReply(qos::ClientPartition(id))));
  }

  Participant clients_participant(domain);
  Topic<wire::SampleRequest> requests(clients_participant);
  Topic<wire::SampleReply> replies(clients_participant);
  Client a(clients_participant, requests, replies, "learner");
  Client b(clients_participant, requests, replies, "modelserver");
  for (Client* c : {&a, &b}) {
    ASSERT_TRUE(c->writer.WaitForMatch(1, seconds(5)));
    ASSERT_TRUE(c->reader.WaitForMatch(1, seconds(5)));
  }
  // Partitions keep each reply writer matched with its own client only.
  for (auto& [id, w] : reply_writers) EXPECT_EQ(w.MatchedReaders(), 1u) << id;

  std::string table = "env";
  for (Client* c : {&a, &b}) {
    for (uint64_t corr = 1; corr <= 3; ++corr) {
      wire::SampleRequest req{};
      req.header.client_id = c->id.data();
      req.header.correlation_id = corr + (c == &b ? 100 : 0);
      req.table = table.data();
      req.batch_size = 2;
      c->writer.Write(req);
    }
  }

  // The server answers each request on the requester's partition.
  int answered = 0;
  const auto deadline = std::chrono::steady_clock::now() + seconds(5);
  Samples<wire::SampleRequest> taken(16);
  std::string no_error;
  while (answered < 6 && std::chrono::steady_clock::now() < deadline) {
    if (!request_reader.WaitForData(milliseconds(100))) continue;
    request_reader.Take(taken);
    for (std::size_t i = 0; i < taken.size(); ++i) {
      if (!taken.valid(i)) continue;
      const wire::SampleRequest& req = taken[i];
      std::vector<wire::SampledTransition> items(req.batch_size);
      for (auto& item : items) item.reward = static_cast<float>(req.header.correlation_id);
      wire::SampleReply reply{};
      reply.header = req.header;
      reply.items._buffer = items.data();
      reply.items._length = reply.items._maximum = req.batch_size;
      reply.error = no_error.data();
      reply_writers.at(req.header.client_id).Write(reply);
      ++answered;
    }
  }
  ASSERT_EQ(answered, 6);

  for (Client* c : {&a, &b}) {
    std::set<uint64_t> got;
    Samples<wire::SampleReply> samples(16);
    const auto until = std::chrono::steady_clock::now() + seconds(5);
    while (got.size() < 3 && std::chrono::steady_clock::now() < until) {
      if (!c->reader.WaitForData(milliseconds(100))) continue;
      c->reader.Take(samples);
      for (std::size_t i = 0; i < samples.size(); ++i) {
        if (!samples.valid(i)) continue;
        EXPECT_STREQ(samples[i].header.client_id, c->id.c_str());
        ASSERT_EQ(samples[i].items._length, 2u);
        EXPECT_EQ(samples[i].items._buffer[0].reward,
                  static_cast<float>(samples[i].header.correlation_id));
        got.insert(samples[i].header.correlation_id);
      }
    }
    const uint64_t base = c == &b ? 100 : 0;
    EXPECT_EQ(got, (std::set<uint64_t>{base + 1, base + 2, base + 3})) << c->id;
    EXPECT_FALSE(c->reader.WaitForData(milliseconds(100))) << c->id << " got a stray reply";
  }
}

TEST(DdsStepCodec, EncodeThenDecodeKeepsEveryFieldInColumns) {
  std::mt19937 rng(2);
  std::vector<common::StepRecord> in;
  for (uint32_t i = 0; i < 5; ++i) in.push_back(RandomRecord(rng, 3, 17 + i, 360));
  BatchEncoder encoder;
  const wire::TransitionBatch& batch = encoder.Encode(3, 8, in);
  EXPECT_EQ(StepCount(batch), 5u);
  EXPECT_EQ(batch.beams, 360u);
  EXPECT_EQ(batch.pose._length, 15u);
  EXPECT_EQ(batch.action._length, 10u);
  ASSERT_EQ(batch.scan_mm._length, 5u * 360);
  EXPECT_EQ(batch.scan_mm._buffer[360 + 7], in[1].scan_mm[7]);  // step 1's scan follows step 0's
  EXPECT_FALSE(batch.scan_mm._release);

  std::vector<common::StepRecord> out(9);  // longer than needed: resized to the batch
  out[0].scan_mm.assign(720, 1);
  DecodeBatch(batch, &out);
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) ExpectSameRecord(out[i], in[i]);

  // The encoder reuses its columns: a smaller batch replaces the larger one.
  const wire::TransitionBatch& again = encoder.Encode(3, 9, {in[4]});
  EXPECT_EQ(StepCount(again), 1u);
  EXPECT_EQ(again.scan_mm._length, 360u);
  DecodeBatch(again, &out);
  ASSERT_EQ(out.size(), 1u);
  ExpectSameRecord(out[0], in[4]);
}

TEST(DdsStepCodec, ValidationNamesEachKindOfMalformedBatch) {
  std::mt19937 rng(3);
  const std::vector<common::StepRecord> good = {RandomRecord(rng, 1, 5, 360),
                                                RandomRecord(rng, 1, 6, 360)};
  StepLimits limits;
  limits.beams = 360;
  limits.known_policy_version = PolicyVersionAtMost(1000);
  BatchEncoder encoder;
  EXPECT_EQ(ValidateBatch(encoder.Encode(1, 9, good), limits), std::nullopt);
  EXPECT_EQ(ReasonKind(ValidateBatch(encoder.Encode(1, 0, good), limits).value()), "sequence");
  EXPECT_EQ(ReasonKind(ValidateBatch(encoder.Encode(1, 9, {}), limits).value()), "empty");

  // Corrupted step 1, one field per case.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  struct Case {
    const char* kind;
    std::function<void(std::vector<common::StepRecord>*)> corrupt;
  };
  const std::vector<Case> cases = {
      {"scan_length",
       [](auto* s) {
         for (auto& r : *s) r.scan_mm.resize(359);
       }},
      {"scan_total", [](auto* s) { (*s)[1].scan_mm.resize(359); }},
      {"non_finite", [nan](auto* s) { (*s)[1].reward = nan; }},
      {"non_finite", [inf](auto* s) { (*s)[1].pose[2] = inf; }},
      {"non_finite", [nan](auto* s) { (*s)[1].velocity[0] = nan; }},
      {"non_finite", [inf](auto* s) { (*s)[1].goal_local[1] = -inf; }},
      {"non_finite", [nan](auto* s) { (*s)[1].action[1] = nan; }},
      {"action_range", [](auto* s) { (*s)[1].action[0] = 1.5f; }},
      {"action_range", [](auto* s) { (*s)[1].action[1] = -1.01f; }},
      {"policy_version", [](auto* s) { (*s)[1].policy_version = 1001; }},
  };
  for (const Case& c : cases) {
    std::vector<common::StepRecord> bad = good;
    c.corrupt(&bad);
    const std::optional<std::string> reason = ValidateBatch(encoder.Encode(1, 9, bad), limits);
    ASSERT_TRUE(reason.has_value()) << c.kind;
    EXPECT_EQ(ReasonKind(*reason), c.kind) << *reason;
    if (ReasonKind(*reason) != "scan_length" && ReasonKind(*reason) != "scan_total") {
      EXPECT_NE(reason->find("(step 1)"), std::string::npos) << *reason;
    }
  }

  // A column one element short is named, and DecodeBatch refuses it.
  wire::TransitionBatch short_pose = encoder.Encode(1, 9, good);
  short_pose.pose._length -= 1;
  const std::string reason = ValidateBatch(short_pose, limits).value();
  EXPECT_EQ(ReasonKind(reason), "column_length");
  EXPECT_NE(reason.find("pose"), std::string::npos) << reason;
  std::vector<common::StepRecord> out;
  EXPECT_THROW(DecodeBatch(short_pose, &out), std::invalid_argument);

  // Without a version policy any version is accepted.
  std::vector<common::StepRecord> future = good;
  future[0].policy_version = 1u << 30;
  EXPECT_EQ(ValidateBatch(encoder.Encode(1, 9, future), StepLimits{360, {}}), std::nullopt);
}

TEST(DdsConfigTest, ReceiveBufferCheckNamesTheSysctlToRun) {
  constexpr uint64_t kWanted = 64ull << 20;
  try {
    CheckReceiveBuffer(kWanted, 4194304);
    FAIL() << "a 4 MB rmem_max cannot hold a 64 MB buffer";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("sysctl -w net.core.rmem_max=67108864"), std::string::npos) << what;
    EXPECT_NE(what.find("net.core.rmem_max is 4194304"), std::string::npos) << what;
  }
  // Linux doubles the requested size: rmem_max 4 MB grants an 8 MB buffer.
  EXPECT_NO_THROW(CheckReceiveBuffer(8ull << 20, 4194304));
  EXPECT_THROW(CheckReceiveBuffer((8ull << 20) + 1, 4194304), std::runtime_error);
  EXPECT_GT(ReadRmemMax(), 0u);
}

TEST(DdsConfigTest, CheckPredictsWhetherCycloneGetsItsBuffer) {
  const uint64_t grantable = GrantableReceiveBuffer(ReadRmemMax());
  if (grantable > (1ull << 30)) GTEST_SKIP() << "rmem_max too large to exceed here";
  CycloneOptions options = TestOptions(183);
  options.receive_buffer_bytes = grantable;
  EXPECT_NO_THROW(CheckReceiveBuffer(options.receive_buffer_bytes));
  { EXPECT_NO_THROW(Participant(Domain(options))); }
  options.receive_buffer_bytes = grantable + (1u << 20);
  EXPECT_THROW(CheckReceiveBuffer(options.receive_buffer_bytes), std::runtime_error);
  EXPECT_THROW(Participant(Domain(options)), DdsError);
}

TEST(DdsConfigTest, GeneratedXmlCreatesADomain) {
  const CycloneOptions loopback = TestOptions(184);
  const std::string xml = CycloneXml(loopback);
  for (const char* part :
       {R"(<NetworkInterface address="127.0.0.1"/>)", "<AllowMulticast>false</AllowMulticast>",
        "<ParticipantIndex>auto</ParticipantIndex>", R"(<Peer Address="127.0.0.1"/>)",
        "<MaxMessageSize>65500B", "<FragmentSize>62000B", "<SocketReceiveBufferSize min="}) {
    EXPECT_NE(xml.find(part), std::string::npos) << part << " not in " << xml;
  }
  {
    Domain domain(loopback);
    Participant participant(domain);
    EXPECT_GT(participant.handle(), 0);
  }

  CycloneOptions multi = TestOptions(185);
  multi.interface = "lo";
  multi.peers = {"127.0.0.1", "localhost"};
  const std::string multi_xml = CycloneXml(multi);
  EXPECT_NE(multi_xml.find(R"(<NetworkInterface name="lo"/>)"), std::string::npos) << multi_xml;
  EXPECT_NE(multi_xml.find(R"(<Peer Address="localhost"/>)"), std::string::npos) << multi_xml;
  {
    Domain domain(multi);
    Participant participant(domain);
  }

  try {
    Domain broken(186, xml.substr(0, xml.size() - 21) + "<Bogus/></CycloneDDS>");
    FAIL() << "an unknown element must fail";
  } catch (const DdsError& e) {
    EXPECT_NE(std::string(e.what()).find("dds_create_domain(186)"), std::string::npos);
  }

  CycloneOptions bad = loopback;
  bad.domain_id = 233;
  EXPECT_THROW(CycloneXml(bad), std::invalid_argument);
  bad = loopback;
  bad.peers = {"10.0.0.2"};
  EXPECT_THROW(CycloneXml(bad), std::invalid_argument);
}

TEST(DdsConfigTest, WriterWindowFitsTheReceiveBuffer) {
  CycloneOptions options = TestOptions(188);
  options.receive_buffer_bytes = 4ull << 20;
  options.writer_window_bytes = 2ull << 20;
  const std::string xml = CycloneXml(options);
  for (const char* part : {"<WhcHigh>2097152B</WhcHigh>", "<WhcHighInit>2097152B</WhcHighInit>",
                           "<WhcLow>524288B</WhcLow>"}) {
    EXPECT_NE(xml.find(part), std::string::npos) << part << " not in " << xml;
  }
  options.receive_buffer_bytes = 1ull << 20;
  EXPECT_NE(CycloneXml(options).find("<WhcHigh>1048576B</WhcHigh>"), std::string::npos);
  options.writer_window_bytes = 1;
  EXPECT_NE(CycloneXml(options).find("<WhcHigh>65500B</WhcHigh>"), std::string::npos);
  options.receive_buffer_bytes =
      std::min<uint64_t>(4ull << 20, GrantableReceiveBuffer(ReadRmemMax()));
  options.writer_window_bytes = 2ull << 20;
  Domain domain(options);
  Participant participant(domain);
  EXPECT_GT(participant.handle(), 0);
}

TEST(StatsPublisherTest, RestartsComeFromTheEnvironmentAndABadValueIsNamed) {
  EXPECT_EQ(ParseRestarts(nullptr), 0u);
  EXPECT_EQ(ParseRestarts("0"), 0u);
  EXPECT_EQ(ParseRestarts("12"), 12u);
  for (const char* bad : {"", "-1", "3x", "two"}) {
    try {
      ParseRestarts(bad);
      ADD_FAILURE() << "'" << bad << "' was taken";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("SOCNAV_RESTARTS='" + std::string(bad) + "'"),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(DdsConfigTest, OptionsFromConfigUsesEveryField) {
  config::DdsConfig cfg;
  cfg.set_domain_id(12);
  cfg.add_peers("10.0.0.1");
  cfg.add_peers("10.0.0.2");
  cfg.set_interface("eth0");
  cfg.set_receive_buffer_mb(16);
  cfg.set_processes_per_host(70);
  const CycloneOptions options = OptionsFromConfig(cfg);
  EXPECT_EQ(options.domain_id, 12u);
  EXPECT_EQ(options.peers, (std::vector<std::string>{"10.0.0.1", "10.0.0.2"}));
  EXPECT_EQ(options.interface, "eth0");
  EXPECT_EQ(options.receive_buffer_bytes, 16ull << 20);
  EXPECT_EQ(options.max_auto_participant_index, 70u);
  EXPECT_NE(CycloneXml(options).find("<MaxAutoParticipantIndex>70</MaxAutoParticipantIndex>"),
            std::string::npos);
  EXPECT_EQ(OptionsFromConfig(config::DdsConfig()).receive_buffer_bytes, 8ull << 20);
  EXPECT_EQ(OptionsFromConfig(config::DdsConfig()).max_auto_participant_index, 32u);
}

}  // namespace
}  // namespace socnav::common::dds
