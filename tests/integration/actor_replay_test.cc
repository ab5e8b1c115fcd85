// Two socnav-actor processes and a socnav-replay (SOCNAV_ACTOR_BIN, SOCNAV_REPLAY_BIN) on domain
// 64 with the smoke config. After they stop, the replay's segment log is read offline: every
// record each actor says it published is stored once, episodes and steps per (actor, world,
// agent) are contiguous, and stacks rebuilt from sampled transitions (ReplayService::Recover,
// RebuildStacks) match the digests of the stacks the actors' encoders produced (--stack-digests).

#include <gtest/gtest.h>
#include <signal.h>
#include <zlib.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <tuple>
#include <variant>
#include <vector>

#include "common/config_loader.h"
#include "replay/log_codec.h"
#include "replay/replay_service.h"
#include "replay/sample.h"
#include "replay/segment_log.h"
#include "sim/encoders.h"
#include "tests/integration/process_util.h"
#include "tests/support/identities.h"
#include "tests/support/stored_batches.h"

namespace socnav::integration {
namespace {

constexpr uint32_t kDomain = 64;
constexpr uint32_t kActors = 2;
constexpr const char* kMaxSteps = "60";  // a 5 s time limit is 50 steps: every world resets

// actor, world, agent, episode, step.
using StepId = std::tuple<uint32_t, uint32_t, uint32_t, uint64_t, uint32_t>;

// What an actor's final log line says it published.
struct Published {
  uint64_t records = 0;
  uint64_t transitions = 0;
  uint64_t batches = 0;
  uint64_t unacknowledged = 0;
};

// The counts in actor `actor`'s final log line ("actor-N: ... R records (T transitions) in B
// batches sent, U unacknowledged"), if it has one.
std::optional<Published> ParseFinalLine(const std::string& log, uint32_t actor) {
  const std::string prefix = "actor-" + std::to_string(actor) + ": ";
  const std::size_t counts = log.find(" records (", log.rfind(prefix));
  if (log.rfind(prefix) == std::string::npos || counts == std::string::npos) return std::nullopt;
  const std::size_t start = log.rfind(' ', counts - 1) + 1;
  unsigned long long records, transitions, batches, unacked;
  if (std::sscanf(log.c_str() + start,
                  "%llu records (%llu transitions) in %llu batches sent, %llu unacknowledged",
                  &records, &transitions, &batches, &unacked) != 4) {
    return std::nullopt;
  }
  return Published{records, transitions, batches, unacked};
}

// The lines of a --stack-digests file: step id -> CRC-32.
std::map<StepId, uint32_t> ReadDigests(const std::string& path) {
  std::map<StepId, uint32_t> digests;
  std::ifstream in(path);
  uint32_t actor, world, agent, step, crc;
  uint64_t episode;
  while (in >> actor >> world >> agent >> episode >> step >> crc) {
    digests[{actor, world, agent, episode, step}] = crc;
  }
  return digests;
}

uint32_t Crc32(const std::vector<uint8_t>& bytes) {
  return static_cast<uint32_t>(crc32_z(crc32_z(0L, Z_NULL, 0), bytes.data(), bytes.size()));
}

class ActorReplayTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = FreshDir("integration", "actor_replay");
    // Warm-up ends after 20 env steps (10 loop steps of 2 worlds): the policy acts after that.
    config_ = WriteSmokeConfig(
        dir_, "mbpo { warmup_steps: 20 }\n" + test_support::WeightsKeysOverlay(dir_));
    const std::string domain = std::to_string(kDomain);
    ChildProcess replay(
        {SOCNAV_REPLAY_BIN, "--config", config_, "--run-dir", dir_, "--domain", domain},
        dir_ + "/replay.log");
    ASSERT_TRUE(WaitUntil([&] {
      return ReadFile(dir_ + "/replay.log").find("serving on DDS domain") != std::string::npos;
    })) << ReadFile(dir_ + "/replay.log");
    std::vector<std::unique_ptr<ChildProcess>> actors;
    for (uint32_t a = 0; a < kActors; ++a) {
      const std::string id = std::to_string(a);
      actors.push_back(std::make_unique<ChildProcess>(
          std::vector<std::string>{SOCNAV_ACTOR_BIN, "--config", config_, "--actor-id", id,
                                   "--domain", domain, "--all-agents", "--max-steps", kMaxSteps,
                                   "--batch-steps", "4", "--stack-digests", DigestPath(a)},
          ActorLog(a)));
    }
    for (uint32_t a = 0; a < kActors; ++a) {
      ASSERT_EQ(ExitCode(actors[a]->Wait(std::chrono::seconds(120))), 0) << ReadFile(ActorLog(a));
    }
    replay.Signal(SIGTERM);
    ASSERT_EQ(ExitCode(replay.Wait()), 0) << ReadFile(dir_ + "/replay.log");

    // The log as stored, batch by batch.
    replay::RecoveryReport report;
    batches_ = test_support::ReadStoredBatches(dir_ + "/replay", &report);
    EXPECT_EQ(report.corrupt_records, 0u);
    EXPECT_EQ(report.torn_tail_bytes, 0u);
  }

  std::string DigestPath(uint32_t actor) const {
    return dir_ + "/digests-" + std::to_string(actor) + ".txt";
  }
  std::string ActorLog(uint32_t actor) const {
    return dir_ + "/actor-" + std::to_string(actor) + ".log";
  }

  std::string dir_;
  std::string config_;
  std::vector<replay::StepBatch> batches_;
};

TEST_F(ActorReplayTest, EveryPublishedStepIsStoredContiguouslyAndRebuildsTheActorsStacks) {
  // (a) What each actor published is stored, each batch once, in sequence order.
  std::map<uint32_t, Published> stored;
  std::map<uint32_t, uint64_t> last_sequence;
  for (const replay::StepBatch& b : batches_) {
    EXPECT_EQ(b.sequence, ++last_sequence[b.actor]) << "actor " << b.actor;
    Published& s = stored[b.actor];
    ++s.batches;
    for (const common::StepRecord& r : b.records) {
      EXPECT_EQ(r.actor, b.actor);
      ++s.records;
      s.transitions += r.step >= 1;
    }
  }
  uint64_t transitions = 0;
  for (uint32_t a = 0; a < kActors; ++a) {
    const std::optional<Published> published = ParseFinalLine(ReadFile(ActorLog(a)), a);
    ASSERT_TRUE(published.has_value()) << ReadFile(ActorLog(a));
    EXPECT_EQ(published->unacknowledged, 0u);
    EXPECT_GT(published->transitions, 0u);
    EXPECT_EQ(stored[a].batches, published->batches) << "actor " << a;
    EXPECT_EQ(stored[a].records, published->records) << "actor " << a;
    EXPECT_EQ(stored[a].transitions, published->transitions) << "actor " << a;
    transitions += published->transitions;
  }

  // (b) Per (actor, world, agent): episodes numbered one after another, each with steps 0, 1, ...
  // in order, every one but the newest ended by a terminal or truncated record.
  struct Stream {
    uint64_t episode = 0;
    uint32_t next_step = 0;
    bool ended = false;
    std::size_t episodes = 0;
  };
  std::map<std::tuple<uint32_t, uint32_t, uint32_t>, Stream> streams;
  for (const replay::StepBatch& b : batches_) {
    for (const common::StepRecord& r : b.records) {
      Stream& s = streams[{r.actor, r.world, r.agent}];
      if (s.episodes == 0 || r.episode != s.episode) {
        if (s.episodes > 0) {
          EXPECT_TRUE(s.ended) << "episode " << s.episode << " of actor " << r.actor << " world "
                               << r.world << " agent " << r.agent << " stopped at step "
                               << s.next_step;
          EXPECT_EQ(r.episode, s.episode + 1);
        }
        s = {r.episode, 0, false, s.episodes + 1};
      }
      EXPECT_EQ(r.step, s.next_step) << "episode " << r.episode << " of actor " << r.actor;
      EXPECT_FALSE(s.ended) << "a record after the end of episode " << r.episode;
      s.next_step = r.step + 1;
      s.ended = r.terminal || r.truncated;
    }
  }
  EXPECT_EQ(streams.size(), kActors * 2u * 4u);  // 2 worlds of 4 agents each, all recorded
  std::size_t reset_streams = 0;
  for (const auto& [key, s] : streams) reset_streams += s.episodes >= 2;
  EXPECT_GT(reset_streams, 0u);

  // (c) Sampled transitions rebuild the stacks the actors' encoders produced.
  std::map<StepId, uint32_t> digests;
  for (uint32_t a = 0; a < kActors; ++a) digests.merge(ReadDigests(DigestPath(a)));
  ASSERT_FALSE(digests.empty());
  config::Config cfg = common::LoadConfig(config_);
  cfg.mutable_replay()->set_min_size_to_sample(1);
  replay::ReplayService service(cfg);
  service.Recover(dir_ + "/replay");
  ASSERT_EQ(service.Counters().env.items, transitions);
  const sim::ObstacleMapEncoder encoder(cfg.map(), cfg.laser());
  std::size_t stack_size = 1;
  for (int64_t d : encoder.shape()) stack_size *= static_cast<std::size_t>(d);
  std::vector<uint8_t> obs(stack_size), next(stack_size);
  std::mt19937_64 rng(1);
  const replay::SampleResult sampled =
      service.Sample(replay::kEnvTable, 200, rng, std::chrono::seconds(5));
  ASSERT_EQ(sampled.wait, replay::WaitStatus::kOk);
  ASSERT_EQ(sampled.items.size(), 200u);
  std::size_t next_compared = 0;
  for (const replay::SampledItem& item : sampled.items) {
    const auto& t = std::get<replay::TransitionSample>(item);
    replay::RebuildStacks(t, encoder, cfg.laser(), obs.data(), next.data());
    // The obs of transition k is record k - 1, which the actor encoded to act on it.
    const auto before = digests.find({t.actor, t.world, t.agent, t.episode, t.step - 1});
    ASSERT_NE(before, digests.end()) << "no digest for the obs of transition " << t.step;
    EXPECT_EQ(Crc32(obs), before->second)
        << "obs stack of actor " << t.actor << " world " << t.world << " agent " << t.agent
        << " episode " << t.episode << " step " << t.step - 1;
    // Record k was encoded too unless it ended the episode or came after the last step.
    const auto after = digests.find({t.actor, t.world, t.agent, t.episode, t.step});
    if (after == digests.end()) continue;
    ++next_compared;
    EXPECT_EQ(Crc32(next), after->second)
        << "next stack of actor " << t.actor << " world " << t.world << " agent " << t.agent
        << " episode " << t.episode << " step " << t.step;
  }
  EXPECT_GT(next_compared, 100u);
}

}  // namespace
}  // namespace socnav::integration
