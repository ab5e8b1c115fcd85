// The socnav-replay binary (SOCNAV_REPLAY_BIN), started by fork/exec on domains 205-207 and 131:
// batches watermarked before a kill -9 are there after a restart, a truncated newest segment is
// recovered, SIGTERM stops it cleanly, steps of a policy newer than the published one are
// dropped, a bad config exits 2, so does a log written with other laser settings (with every
// segment kept), and an impossible receive buffer exits 3.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/dds/cyclone_config.h"
#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/reader.h"
#include "common/dds/topic.h"
#include "common/dds/wire_codec.h"
#include "common/dds/writer.h"
#include "replay/dds_replay_server.h"
#include "tests/replay/test_records.h"
#include "tests/support/child_process.h"
#include "tests/support/run_command.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/wait_until.h"

namespace socnav::replay {
namespace {

namespace dds = common::dds;
using std::chrono::milliseconds;
using std::chrono::seconds;
using test_support::ChildProcess;
using test_support::WaitUntil;
using testing_records::MakeEpisode;

constexpr uint32_t kBeams = 90;
// The policy version every Peer publishes (the steps of MakeEpisode are at 100 + step).
constexpr uint64_t kNewestPolicy = 1000;

std::string WriteConfig(const std::string& dir, const std::string& text) {
  const std::string path = dir + "/config.textproto";
  std::ofstream(path) << text;
  return path;
}

std::string GoodConfig() {
  return "laser { beams: 90 }\n"
         "dds { receive_buffer_mb: 2 }\n"
         "replay { min_size_to_sample: 1 segment_bytes: 16384 }\n";
}

// socnav-replay serving run directory `dir` on `domain`; its output is appended to dir/replay.log.
std::unique_ptr<ChildProcess> StartReplay(const std::string& config, const std::string& dir,
                                          uint32_t domain) {
  return std::make_unique<ChildProcess>(
      std::vector<std::string>{SOCNAV_REPLAY_BIN, "--config", config, "--run-dir", dir, "--domain",
                               std::to_string(domain)},
      dir + "/replay.log");
}

// The test's side: an actor's batch writer and the watermark and stats readers.
class Peer {
 public:
  explicit Peer(uint32_t domain)
      : domain_(Options(domain)),
        participant_(domain_),
        batches_topic_(participant_),
        watermarks_topic_(participant_),
        stats_topic_(participant_),
        weights_topic_(participant_),
        batches_(participant_, batches_topic_, dds::qos::Transitions()),
        stats_(participant_, stats_topic_, dds::qos::Stats()),
        weights_(participant_, weights_topic_, dds::qos::Weights()) {
    PublishPolicy(kNewestPolicy);
  }

  // Publishes PolicyWeights of `version` (transient-local: a replay started later gets it).
  void PublishPolicy(uint64_t version) {
    wire::PolicyWeights w{};
    w.version = version;
    w.architecture_id = const_cast<char*>("test");
    weights_.Write(w);
  }

  void Send(uint32_t actor, uint64_t sequence, const std::vector<common::StepRecord>& steps) {
    batches_.Write(encoder_.Encode(actor, sequence, steps));
  }

  bool AwaitReplay() { return batches_.WaitForMatch(1, seconds(20)); }

  // The watermark of `actor` a fresh (transient-local) reader gets once it equals `expected`;
  // the last one seen otherwise, after 20 s.
  uint64_t AwaitWatermark(uint32_t actor, uint64_t expected) {
    dds::Reader<wire::Watermark> reader(participant_, watermarks_topic_, dds::qos::Watermarks());
    uint64_t mark = 0;
    WaitUntil([&] {
      const auto loan = reader.TakeLoan();
      for (std::size_t i = 0; i < loan.size(); ++i) {
        if (loan.valid(i) && loan[i].actor == actor) mark = loan[i].sequence_number;
      }
      return mark == expected;
    });
    return mark;
  }

  // The values of the next Stats line for which `done` holds; the last seen after 20 s.
  std::map<std::string, double> AwaitStats(
      const std::function<bool(std::map<std::string, double>&)>& done) {
    std::map<std::string, double> values;
    WaitUntil([&] {
      const auto loan = stats_.TakeLoan();
      for (std::size_t i = 0; i < loan.size(); ++i) {
        if (!loan.valid(i) || std::string(loan[i].role) != "replay") continue;
        values.clear();
        for (uint32_t k = 0; k < loan[i].values._length; ++k) {
          values[loan[i].values._buffer[k].name] = loan[i].values._buffer[k].value;
        }
      }
      return !values.empty() && done(values);
    });
    return values;
  }

 private:
  static dds::CycloneOptions Options(uint32_t domain) {
    dds::CycloneOptions options;
    options.domain_id = domain;
    options.receive_buffer_bytes =
        std::min<uint64_t>(2ull << 20, dds::GrantableReceiveBuffer(dds::ReadRmemMax()));
    return options;
  }

  dds::Domain domain_;
  dds::Participant participant_;
  dds::Topic<wire::TransitionBatch> batches_topic_;
  dds::Topic<wire::Watermark> watermarks_topic_;
  dds::Topic<wire::Stats> stats_topic_;
  dds::Topic<wire::PolicyWeights> weights_topic_;
  dds::Writer<wire::TransitionBatch> batches_;
  dds::Reader<wire::Stats> stats_;
  dds::Writer<wire::PolicyWeights> weights_;
  dds::BatchEncoder encoder_;
};

// The newest segment file of the log in `dir`.
std::filesystem::path NewestSegment(const std::string& dir) {
  std::filesystem::path newest;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (newest.empty() || entry.path().filename() > newest.filename()) newest = entry.path();
  }
  return newest;
}

TEST(SocnavReplayProcess, WatermarkedBatchesSurviveKill9AndATruncatedSegmentIsRecovered) {
  constexpr uint32_t kDomain = 205;
  constexpr uint32_t kActor = 4;
  constexpr uint64_t kBatches = 10;
  constexpr double kItemsPerBatch = 5;  // 6-step episodes
  const std::string dir = test_support::FreshDir("replay_process", "kill9");
  const std::string config = WriteConfig(dir, GoodConfig());
  Peer peer(kDomain);
  {
    const auto replay = StartReplay(config, dir, kDomain);
    ASSERT_GT(replay->pid(), 0);
    ASSERT_TRUE(peer.AwaitReplay());
    for (uint64_t s = 1; s <= kBatches; ++s)
      peer.Send(kActor, s, MakeEpisode(kActor, s, 6, kBeams));
    ASSERT_EQ(peer.AwaitWatermark(kActor, kBatches), kBatches);
    const int status = replay->Stop(SIGKILL);
    ASSERT_TRUE(WIFSIGNALED(status));
  }
  {
    const auto replay = StartReplay(config, dir, kDomain);
    EXPECT_EQ(peer.AwaitWatermark(kActor, kBatches), kBatches);
    const auto values = peer.AwaitStats([](auto& v) { return v[replay_stats::kEnvItems] > 0; });
    EXPECT_EQ(values.at(replay_stats::kEnvItems), kBatches * kItemsPerBatch);
    EXPECT_GE(values.at(replay_stats::kRecoveredRecords), static_cast<double>(kBatches));
    EXPECT_EQ(values.at(replay_stats::kTornTailBytes), 0.0);
    const int status = replay->Stop(SIGTERM, seconds(60));
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0);
  }

  // A crash in the middle of the last write: the newest segment ends in a torn record.
  const std::filesystem::path segment = NewestSegment(dir + "/replay");
  ASSERT_FALSE(segment.empty());
  std::filesystem::resize_file(segment, std::filesystem::file_size(segment) - 5);
  {
    const auto replay = StartReplay(config, dir, kDomain);
    EXPECT_EQ(peer.AwaitWatermark(kActor, kBatches - 1), kBatches - 1);
    auto values = peer.AwaitStats([](auto& v) { return v[replay_stats::kEnvItems] > 0; });
    EXPECT_EQ(values.at(replay_stats::kEnvItems), (kBatches - 1) * kItemsPerBatch);
    EXPECT_GT(values.at(replay_stats::kTornTailBytes), 0.0);
    // The actor sends again what is above its watermark.
    ASSERT_TRUE(peer.AwaitReplay());
    peer.Send(kActor, kBatches, MakeEpisode(kActor, kBatches, 6, kBeams));
    EXPECT_EQ(peer.AwaitWatermark(kActor, kBatches), kBatches);
    values = peer.AwaitStats(
        [&](auto& v) { return v[replay_stats::kEnvItems] == kBatches * kItemsPerBatch; });
    EXPECT_EQ(values.at(replay_stats::kEnvItems), kBatches * kItemsPerBatch);
    const int status = replay->Stop(SIGTERM, seconds(60));
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 0);
  }
}

TEST(SocnavReplayProcess, StepsOfAPolicyNewerThanThePublishedOneAreDropped) {
  constexpr uint32_t kDomain = 131;
  const std::string dir = test_support::FreshDir("replay_process", "versions");
  const std::string config = WriteConfig(dir, GoodConfig());
  Peer peer(kDomain);  // has published version kNewestPolicy
  const auto replay = StartReplay(config, dir, kDomain);
  ASSERT_TRUE(peer.AwaitReplay());
  std::vector<common::StepRecord> too_new = MakeEpisode(2, 1, 4, kBeams);
  too_new[3].policy_version = kNewestPolicy + 1;
  std::vector<common::StepRecord> newest = MakeEpisode(2, 2, 4, kBeams);
  newest[3].policy_version = kNewestPolicy;
  peer.Send(2, 1, too_new);
  peer.Send(2, 2, newest);
  EXPECT_EQ(peer.AwaitWatermark(2, 2), 2u);
  const auto values = peer.AwaitStats([](auto& v) { return v[replay_stats::kEnvItems] > 0; });
  EXPECT_EQ(values.at(replay_stats::kEnvItems), 3.0);
  EXPECT_EQ(values.at("dropped_policy_version"), 1.0);
  const int status = replay->Stop(SIGTERM, seconds(60));
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

TEST(SocnavReplayProcess, BadConfigExits2WithOneLine) {
  const std::string dir = test_support::FreshDir("replay_process", "bad_config");
  const std::string config = WriteConfig(dir, "laser { beams: 0 }\n");
  const auto [out, status] = test_support::RunCommand(std::string(SOCNAV_REPLAY_BIN) +
                                                      " --config " + config + " --run-dir " + dir);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_EQ(out.rfind("socnav-replay: bad config: " + config + ":1:", 0), 0u) << out;
  EXPECT_EQ(out.find('\n'), out.size() - 1) << out;
}

TEST(SocnavReplayProcess, ADurationThatNeverEndsOrADirectoryAsConfigExits2) {
  const std::string dir = test_support::FreshDir("replay_process", "bad_options");
  const std::string config = WriteConfig(dir, GoodConfig());
  for (const char* duration : {"nan", "inf", "-1"}) {
    const auto [out, status] =
        test_support::RunCommand(std::string(SOCNAV_REPLAY_BIN) + " --config " + config +
                                 " --run-dir " + dir + " --duration-s " + duration);
    ASSERT_TRUE(WIFEXITED(status)) << duration;
    EXPECT_EQ(WEXITSTATUS(status), 2) << duration << ": " << out;
    EXPECT_NE(out.find("--duration-s"), std::string::npos) << out;
  }
  const auto [out, status] = test_support::RunCommand(std::string(SOCNAV_REPLAY_BIN) +
                                                      " --config " + dir + " --run-dir " + dir);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2) << out;
  EXPECT_NE(out.find("is a directory"), std::string::npos) << out;
}

TEST(SocnavReplayProcess, ALogOfOtherLaserSettingsExits2AndKeepsEverySegment) {
  constexpr uint32_t kDomain = 206;
  constexpr uint32_t kActor = 3;
  constexpr uint64_t kBatches = 40;
  const std::string dir = test_support::FreshDir("replay_process", "laser_mismatch");
  const std::string config = WriteConfig(dir, GoodConfig());
  Peer peer(kDomain);
  {
    const auto replay = StartReplay(config, dir, kDomain);
    ASSERT_TRUE(peer.AwaitReplay());
    for (uint64_t s = 1; s <= kBatches; ++s)
      peer.Send(kActor, s, MakeEpisode(kActor, s, 6, kBeams));
    ASSERT_EQ(peer.AwaitWatermark(kActor, kBatches), kBatches);
    const int status = replay->Stop(SIGTERM, seconds(60));
    ASSERT_TRUE(WIFEXITED(status));
  }
  std::map<std::string, uintmax_t> segments;
  for (const auto& e : std::filesystem::directory_iterator(dir + "/replay")) {
    segments[e.path().filename().string()] = e.file_size();
  }
  ASSERT_GE(segments.size(), 2u) << "16 KiB segments: the batches fill several";

  std::string wider = GoodConfig();
  wider.replace(wider.find("beams: 90"), 9, "beams: 180");
  const std::string wider_config = dir + "/wider.textproto";
  std::ofstream(wider_config) << wider;
  const auto [out, status] =
      test_support::RunCommand(std::string(SOCNAV_REPLAY_BIN) + " --config " + wider_config +
                               " --run-dir " + dir + " --domain " + std::to_string(kDomain));
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2) << out;
  EXPECT_NE(out.find("scans of 90 beams, the config's laser.beams is 180"), std::string::npos)
      << out;
  std::map<std::string, uintmax_t> after;
  for (const auto& e : std::filesystem::directory_iterator(dir + "/replay")) {
    after[e.path().filename().string()] = e.file_size();
  }
  EXPECT_EQ(after, segments) << "no segment deleted or changed";

  // The right config gets everything back.
  const auto replay = StartReplay(config, dir, kDomain);
  EXPECT_EQ(peer.AwaitWatermark(kActor, kBatches), kBatches);
  const auto values = peer.AwaitStats([](auto& v) { return v[replay_stats::kEnvItems] > 0; });
  EXPECT_EQ(values.at(replay_stats::kEnvItems), kBatches * 5.0);
  const int stopped = replay->Stop(SIGTERM, seconds(60));
  ASSERT_TRUE(WIFEXITED(stopped));
}

TEST(SocnavReplayProcess, ReceiveBufferTheKernelRefusesExits3) {
  if (dds::GrantableReceiveBuffer(dds::ReadRmemMax()) >= (1024ull << 20)) {
    GTEST_SKIP() << "net.core.rmem_max allows a 1 GiB receive buffer here";
  }
  const std::string dir = test_support::FreshDir("replay_process", "no_domain");
  const std::string config = WriteConfig(dir, "dds { receive_buffer_mb: 1024 }\n");
  const auto [out, status] =
      test_support::RunCommand(std::string(SOCNAV_REPLAY_BIN) + " --config " + config +
                               " --run-dir " + dir + " --domain 207");
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 3);
  EXPECT_EQ(out.rfind("socnav-replay: cannot create DDS domain 207: ", 0), 0u) << out;
  EXPECT_NE(out.find("sysctl"), std::string::npos) << out;
}

}  // namespace
}  // namespace socnav::replay
