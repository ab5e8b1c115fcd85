// Checkpoints: a bit-exact round trip that continues training identically, the newest two kept,
// a corrupted newest file falls back to the older one with a warning, signed files under DDS
// Security (only trusted ones load), the best checkpoint outside the rotation with its score, a
// resumed learner continues its updates and publishes versions above every earlier one, and a
// learner keeps the checkpoint of its best evaluation (an earlier one scoring above the last)
// across a resume.
#include "learner/checkpoint.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "learner/batch_assembly.h"
#include "learner/learner.h"
#include "tests/learner/learner_test_util.h"
#include "tests/support/identities.h"
#include "tests/support/scratch_dir.h"

namespace socnav::learner {
namespace {

namespace fs = std::filesystem;
using test_support::FreshDir;
using testing::MakeImagined;
using testing::MakeSample;
using testing::TinyConfig;

std::unique_ptr<Td3> MakeTd3(const config::Config& cfg, uint64_t seed) {
  torch::manual_seed(seed);
  return std::make_unique<Td3>(
      cfg.td3(), [&cfg] { return std::make_shared<common::nn::PolicyActor>(cfg); },
      [&cfg] { return std::make_shared<common::nn::PolicyCritic>(cfg); }, torch::kCPU);
}

Td3Batch Batch(const config::Config& cfg) {
  return BatchAssembler(cfg).Assemble(
      {MakeSample(cfg, 1, false, false), MakeSample(cfg, 3, true, false)},
      {MakeImagined(cfg, 3, false), MakeImagined(cfg, 11, true)});
}

TEST(Checkpoint, RoundTripIsBitExactAndTrainsOnIdentically) {
  const config::Config cfg = TinyConfig();
  const std::unique_ptr<Td3> a = MakeTd3(cfg, 1);
  const Td3Batch batch = Batch(cfg);
  for (int i = 0; i < 3; ++i) a->Update(batch);  // Adam state of both optimizers is non-zero
  const CheckpointCounters counters{3, a->updates(), a->skipped(), 7, 1234};

  CheckpointStore store(FreshDir("learner", "roundtrip").string());
  const std::string path = store.Save(cfg, *a, counters);
  EXPECT_EQ(fs::path(path).filename(), "ckpt-000000000003.bundle");

  const std::unique_ptr<Td3> b = MakeTd3(cfg, 2);
  std::vector<std::string> warnings;
  const std::optional<CheckpointCounters> loaded = store.LoadNewest(cfg, b.get(), &warnings);
  ASSERT_TRUE(loaded);
  EXPECT_TRUE(warnings.empty());
  EXPECT_EQ(loaded->updates, 3u);
  EXPECT_EQ(loaded->td3_updates, a->updates());
  EXPECT_EQ(loaded->policy_version, 7u);
  EXPECT_EQ(loaded->env_inserts, 1234u);
  EXPECT_EQ(b->updates(), a->updates());
  EXPECT_EQ(common::weights::SerializeBundle(MakeCheckpoint(cfg, *b, counters)),
            common::weights::SerializeBundle(MakeCheckpoint(cfg, *a, counters)));

  // The same next update (actor step included: policy delay 2 stays in phase).
  torch::manual_seed(5);
  const Td3UpdateStats sa = a->Update(batch);
  torch::manual_seed(5);
  const Td3UpdateStats sb = b->Update(batch);
  EXPECT_EQ(sa.critic_loss, sb.critic_loss);
  EXPECT_EQ(sa.actor_loss.has_value(), sb.actor_loss.has_value());
  EXPECT_EQ(common::weights::SerializeBundle(MakeCheckpoint(cfg, *b, counters)),
            common::weights::SerializeBundle(MakeCheckpoint(cfg, *a, counters)));
}

TEST(Checkpoint, KeepsTheNewestTwo) {
  const config::Config cfg = TinyConfig();
  const std::unique_ptr<Td3> td3 = MakeTd3(cfg, 1);
  const fs::path dir = FreshDir("learner", "keep");
  CheckpointStore store(dir.string());
  for (uint64_t u : {5, 10, 15}) store.Save(cfg, *td3, {u, 0, 0, u, 0});
  std::ofstream(dir / "notes.txt") << "not a checkpoint";
  const std::vector<std::string> files = store.List();
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(fs::path(files[0]).filename(), "ckpt-000000000015.bundle");
  EXPECT_EQ(fs::path(files[1]).filename(), "ckpt-000000000010.bundle");
  EXPECT_TRUE(fs::exists(dir / "notes.txt"));
}

TEST(Checkpoint, CorruptNewestFallsBackToTheOlderOneWithAWarning) {
  const config::Config cfg = TinyConfig();
  const std::unique_ptr<Td3> td3 = MakeTd3(cfg, 1);
  const fs::path dir = FreshDir("learner", "corrupt");
  CheckpointStore store(dir.string());
  store.Save(cfg, *td3, {10, 0, 0, 4, 0});
  const std::string newest = store.Save(cfg, *td3, {20, 0, 0, 8, 0});
  {
    std::string bytes;
    {
      std::ifstream in(newest, std::ios::binary);
      bytes.assign(std::istreambuf_iterator<char>(in), {});
    }
    bytes[bytes.size() / 2] ^= 0x5a;
    std::ofstream(newest, std::ios::binary | std::ios::trunc) << bytes;
  }
  const std::unique_ptr<Td3> restored = MakeTd3(cfg, 3);
  std::vector<std::string> warnings;
  const std::optional<CheckpointCounters> loaded = store.LoadNewest(cfg, restored.get(), &warnings);
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->updates, 10u);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find(newest), std::string::npos) << warnings[0];

  // Both bad: an error naming each file, and the networks untouched.
  std::ofstream(store.List()[1], std::ios::binary | std::ios::trunc) << "garbage";
  const std::unique_ptr<Td3> fresh = MakeTd3(cfg, 4);
  const std::string before = common::weights::SerializeBundle(MakeCheckpoint(cfg, *fresh, {}));
  try {
    store.LoadNewest(cfg, fresh.get(), nullptr);
    FAIL() << "no error";
  } catch (const common::weights::BundleError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("ckpt-000000000020.bundle"), std::string::npos) << what;
    EXPECT_NE(what.find("ckpt-000000000010.bundle"), std::string::npos) << what;
  }
  EXPECT_EQ(common::weights::SerializeBundle(MakeCheckpoint(cfg, *fresh, {})), before);
}

TEST(Checkpoint, UnderSecurityFilesAreSignedAndOnlyTrustedOnesLoad) {
  config::Config cfg = TinyConfig();
  const fs::path dir = FreshDir("learner", "signed");
  const std::string ids = test_support::MakeIdentities("learner", "signed_ids");
  const config::Config plain = cfg;
  cfg.mutable_dds()->mutable_security()->set_directory(ids);
  const std::unique_ptr<Td3> td3 = MakeTd3(cfg, 1);

  CheckpointStore store((dir / "ckpt").string());
  store.Save(cfg, *td3, {10, 0, 0, 4, 0});
  const std::string newest = store.Save(cfg, *td3, {20, 0, 0, 8, 0});
  EXPECT_EQ(
      common::weights::ReadFileBytes(newest).rfind(std::string(common::weights::kSignedMagic), 0),
      0u);
  const std::unique_ptr<Td3> restored = MakeTd3(cfg, 3);
  std::vector<std::string> warnings;
  ASSERT_EQ(store.LoadNewest(cfg, restored.get(), &warnings)->updates, 20u);
  EXPECT_TRUE(warnings.empty());
  EXPECT_TRUE(LoadCheckpointActor(cfg, newest));

  // A byte changed in the newest: refused by name, the older (signed) one loads.
  std::string bytes = common::weights::ReadFileBytes(newest);
  bytes[bytes.size() / 2] ^= 0x01;
  common::weights::WriteFileAtomically(bytes, newest);
  ASSERT_EQ(store.LoadNewest(cfg, restored.get(), &warnings)->updates, 10u);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("bad signature"), std::string::npos) << warnings[0];

  // An unsigned checkpoint (written without security) does not load under it.
  CheckpointStore unsigned_store((dir / "plain").string());
  const std::string plain_file = unsigned_store.Save(plain, *td3, {5, 0, 0, 2, 0});
  try {
    LoadCheckpointActor(cfg, plain_file);
    FAIL() << "an unsigned checkpoint loaded under dds.security";
  } catch (const common::weights::BundleError& e) {
    EXPECT_NE(std::string(e.what()).find("is not signed"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(LoadCheckpointActor(plain, plain_file)) << "and it still loads without security";
}

TEST(Checkpoint, AFileTooLargeToBeABundleFallsBackToTheOlderOne) {
  const config::Config cfg = TinyConfig();
  const std::unique_ptr<Td3> td3 = MakeTd3(cfg, 1);
  const fs::path dir = FreshDir("learner", "huge");
  CheckpointStore store(dir.string());
  store.Save(cfg, *td3, {10, 0, 0, 4, 0});
  const std::string newest = store.Save(cfg, *td3, {20, 0, 0, 8, 0});
  fs::resize_file(newest, common::weights::kMaxBundleFileBytes + 1);  // sparse: no disk is used
  const std::unique_ptr<Td3> restored = MakeTd3(cfg, 3);
  std::vector<std::string> warnings;
  ASSERT_EQ(store.LoadNewest(cfg, restored.get(), &warnings)->updates, 10u);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("more than any bundle"), std::string::npos) << warnings[0];
  fs::remove(newest);
}

TEST(Checkpoint, AnotherArchitectureIsRejectedByName) {
  const config::Config cfg = TinyConfig();
  const std::unique_ptr<Td3> td3 = MakeTd3(cfg, 1);
  config::Config wider = cfg;
  wider.mutable_policy()->set_head_hidden(12);
  const std::unique_ptr<Td3> other = MakeTd3(wider, 1);
  try {
    RestoreCheckpoint(wider, MakeCheckpoint(cfg, *td3, {}), other.get());
    FAIL() << "no error";
  } catch (const common::weights::BundleError& e) {
    EXPECT_NE(std::string(e.what()).find("architecture"), std::string::npos) << e.what();
  }
}

// A learner's run directory, training data and the versions it publishes, for resume tests.
struct ResumeRun {
  ResumeRun(const std::string& name, uint64_t checkpoint_every)
      : cfg(TinyConfig()),
        run(FreshDir("learner", name)),
        real{MakeSample(cfg, 1, false, false), MakeSample(cfg, 2, false, false)},
        imagined{MakeImagined(cfg, 3, false), MakeImagined(cfg, 4, true)} {
    cfg.mutable_learner()->set_publish_every(2);
    cfg.mutable_learner()->set_checkpoint_every(checkpoint_every);
    cfg.mutable_learner()->set_eval_every(0);
  }
  // A learner on this run that records what it publishes; `resume` as LearnerOptions::resume.
  std::unique_ptr<Learner> Make(bool resume) {
    return std::make_unique<Learner>(
        cfg, LearnerOptions{run.string(), resume, false}, torch::kCPU,
        [this](const common::nn::PolicyActor&, uint64_t v) { versions.push_back(v); });
  }

  config::Config cfg;
  fs::path run;
  std::vector<replay::TransitionSample> real;
  std::vector<replay::ImaginedTransitionData> imagined;
  std::vector<uint64_t> versions;
};

TEST(LearnerResume, ACrashBeforeTheFirstPeriodicCheckpointStillResumesWithNewerVersions) {
  ResumeRun r("resume_early", 100);
  {
    const std::unique_ptr<Learner> first = r.Make(false);
    EXPECT_FALSE(first->Start());
    EXPECT_EQ(first->counters().checkpoints, 1u);  // the fresh start's
    for (int i = 0; i < 6; ++i) first->Train(r.real, r.imagined, 10 + i);
  }  // gone without a checkpoint since: as a crash leaves it
  ASSERT_EQ(r.versions, (std::vector<uint64_t>{1, 2, 3, 4}));
  const std::unique_ptr<Learner> second = r.Make(true);
  EXPECT_TRUE(second->Start());
  EXPECT_EQ(second->counters().updates, 0u);  // from the start's checkpoint
  ASSERT_EQ(r.versions.size(), 5u);
  EXPECT_GT(r.versions[4], r.versions[3]);
}

TEST(LearnerResume, ContinuesUpdatesAndPublishesNewerVersions) {
  ResumeRun r("resume", 3);
  {
    const std::unique_ptr<Learner> first = r.Make(true);
    EXPECT_FALSE(first->Start());  // nothing to resume yet
    for (int i = 0; i < 4; ++i) first->Train(r.real, r.imagined, 50 + i);
    // Published at start (1) and after updates 2 and 4; checkpoints at the start and after
    // update 3.
    EXPECT_EQ(r.versions, (std::vector<uint64_t>{1, 2, 3}));
    EXPECT_EQ(first->counters().checkpoints, 2u);
  }
  const std::unique_ptr<Learner> second = r.Make(true);
  EXPECT_TRUE(second->Start());
  EXPECT_EQ(second->counters().updates, 3u);
  EXPECT_EQ(second->counters().env_inserts, 52u);
  ASSERT_EQ(r.versions.size(), 4u);
  EXPECT_GT(r.versions[3], 3u);  // above what the first run published after its checkpoint
  second->Train(r.real, r.imagined, 60);
  ASSERT_EQ(r.versions.size(), 5u);  // update 4: publish_every 2
  EXPECT_EQ(r.versions[4], r.versions[3] + 1);
  EXPECT_EQ(second->td3().updates(), 4u);
  second->Finish();
  EXPECT_EQ(fs::path(CheckpointStore(CheckpointDir(r.cfg, r.run.string())).List()[0]).filename(),
            "ckpt-000000000004.bundle");
}

TEST(BestCheckpoint, StaysOutsideTheRotationAndItsScoreReadsBackOnlyWithItsBundle) {
  const config::Config cfg = TinyConfig();
  const std::unique_ptr<Td3> td3 = MakeTd3(cfg, 1);
  const fs::path dir = FreshDir("learner", "best_store");
  CheckpointStore store(dir.string());
  std::vector<std::string> warnings;
  EXPECT_FALSE(store.LoadBest(cfg, &warnings).has_value());
  EXPECT_TRUE(warnings.empty()) << "nothing to warn about without the files";

  EvalScore score;
  score.updates = 10;
  score.env_steps = 400;
  score.success_rate = 62.5;
  score.collision_rate = 12.5;
  score.timeout_rate = 25.0;
  score.mean_return = -3.25;
  score.success_se = 4.5;
  const std::string best =
      store.SaveBest(cfg, MakeCheckpoint(cfg, *td3, {10, 0, 0, 4, 400}), score);
  EXPECT_EQ(fs::path(best).filename(), "best.bundle");
  for (uint64_t u : {20, 30, 40}) store.Save(cfg, *td3, {u, 0, 0, u / 5, 0});
  EXPECT_EQ(store.List().size(), 2u);
  ASSERT_TRUE(fs::exists(best)) << "the keep-newest rotation removed best.bundle";
  CheckpointCounters counters;
  EXPECT_TRUE(LoadCheckpointActor(cfg, best, &counters));
  EXPECT_EQ(counters.updates, 10u);
  EXPECT_EQ(counters.policy_version, 4u);

  const std::optional<EvalScore> read = store.LoadBest(cfg, &warnings);
  ASSERT_TRUE(read.has_value()) << (warnings.empty() ? "" : warnings[0]);
  EXPECT_EQ(read->updates, 10u);
  EXPECT_EQ(read->env_steps, 400u);
  EXPECT_DOUBLE_EQ(read->success_rate, 62.5);
  EXPECT_DOUBLE_EQ(read->collision_rate, 12.5);
  EXPECT_DOUBLE_EQ(read->mean_return, -3.25);
  EXPECT_DOUBLE_EQ(*read->success_se, 4.5);

  // A bundle the score does not describe (a crash between the two writes) is not taken up.
  common::weights::WriteBundleFile(MakeCheckpoint(cfg, *td3, {30, 0, 0, 6, 0}), best);
  EXPECT_FALSE(store.LoadBest(cfg, &warnings).has_value());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("scores 10 updates, the bundle holds 30"), std::string::npos)
      << warnings[0];
  fs::remove(best);
  warnings.clear();
  EXPECT_FALSE(store.LoadBest(cfg, &warnings).has_value());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("without the bundle"), std::string::npos) << warnings[0];
}

// An evaluation whose four scenarios each have `successes_of_four` successful agent-episodes of
// four (two rounds of two agents), the others collisions.
EvalResult ScriptedEvaluation(int successes_of_four) {
  EvalResult result;
  for (const char* scenario : {"crossing", "passing", "random", "towards"}) {
    for (int k = 0; k < 4; ++k) {
      sim::EpisodeMetrics m;
      m.scenario = scenario;
      m.success = k < successes_of_four;
      m.collision = !m.success;
      result.episodes.push_back(m);
      result.returns.push_back(m.success ? 1.0 : -1.0);
      result.rounds.push_back(k % 2);
    }
  }
  return result;
}

// A learner evaluated every 2 updates by a scripted evaluation: successes (of 4) per update count.
struct ScriptedRun {
  explicit ScriptedRun(const std::string& name)
      : cfg(TinyConfig()), run(FreshDir("learner", name)) {
    cfg.mutable_learner()->set_publish_every(1);
    cfg.mutable_learner()->set_checkpoint_every(2);
    cfg.mutable_learner()->set_eval_every(2);
  }
  std::unique_ptr<Learner> Make(bool resume) {
    LearnerOptions options;
    options.run_dir = run.string();
    options.resume = resume;
    options.background_eval = false;
    return std::make_unique<Learner>(
        cfg, options, torch::kCPU, [](const common::nn::PolicyActor&, uint64_t) {},
        [this](common::nn::PolicyActor& actor, uint64_t updates) {
          actor_at[updates] = common::weights::ModuleEntry("actor", actor).SerializeAsString();
          return ScriptedEvaluation(successes.at(updates));
        });
  }
  void Train(Learner* learner, int updates) {
    const std::vector<replay::TransitionSample> real{MakeSample(cfg, 1, false, false),
                                                     MakeSample(cfg, 2, false, false)};
    for (int i = 0; i < updates; ++i) learner->Train(real, {}, 100);
  }
  std::string best_path() const { return (run / "checkpoints" / "best.bundle").string(); }

  config::Config cfg;
  fs::path run;
  std::map<uint64_t, int> successes;
  std::map<uint64_t, std::string> actor_at;  // the evaluated actor's bytes per update count
};

TEST(LearnerBest, KeepsTheEarlierBetterEvaluationAndTakesItUpAgainOnResume) {
  ScriptedRun r("learner_best");
  r.successes = {{2, 1}, {4, 3}, {6, 2}, {8, 2}, {10, 3}, {12, 4}};
  {
    const std::unique_ptr<Learner> first = r.Make(false);
    first->Start();
    r.Train(first.get(), 6);  // 25 %, 75 %, 50 %: the last evaluation scores below the second
    ASSERT_EQ(first->counters().evaluations, 3u);
    ASSERT_TRUE(first->counters().best.has_value());
    EXPECT_EQ(first->counters().best->updates, 4u);
    EXPECT_DOUBLE_EQ(first->counters().best->success_rate, 75.0);
  }
  CheckpointCounters counters;
  const std::shared_ptr<common::nn::PolicyActor> best =
      LoadCheckpointActor(r.cfg, r.best_path(), &counters);
  EXPECT_EQ(counters.updates, 4u);
  EXPECT_EQ(common::weights::ModuleEntry("actor", *best).SerializeAsString(), r.actor_at.at(4))
      << "best.bundle does not hold the actor evaluated at 4 updates";
  EXPECT_NE(r.actor_at.at(4), r.actor_at.at(6));
  const std::vector<CurvePoint> curve = ReadCurve((r.run / "eval" / "curve.csv").string());
  EXPECT_EQ(curve.size(), 12u);

  // Resumed from the checkpoint at 6 updates: 50 % at 8 does not beat the 75 % taken up again.
  const std::unique_ptr<Learner> second = r.Make(true);
  ASSERT_TRUE(second->Start());
  ASSERT_TRUE(second->counters().best.has_value());
  EXPECT_EQ(second->counters().best->updates, 4u);
  r.Train(second.get(), 2);
  EXPECT_EQ(second->counters().best->updates, 4u);
  LoadCheckpointActor(r.cfg, r.best_path(), &counters);
  EXPECT_EQ(counters.updates, 4u);
  // 75 % again at 10: a tie on success, collisions and return keeps the earlier one.
  r.Train(second.get(), 2);
  EXPECT_EQ(second->counters().best->updates, 4u);
  r.Train(second.get(), 2);  // 100 %
  EXPECT_EQ(second->counters().best->updates, 12u);
  LoadCheckpointActor(r.cfg, r.best_path(), &counters);
  EXPECT_EQ(counters.updates, 12u);
}

}  // namespace
}  // namespace socnav::learner
