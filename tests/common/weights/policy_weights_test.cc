// PolicyWeights verification (no DDS) and WeightsPublisher -> WeightsReceiver on loopback, one
// domain per test (140-143): restored networks match their source exactly; corrupted,
// truncated and wrong-architecture blobs are rejected with a log line naming why while the
// receiver keeps working; stale versions are ignored; a late joiner gets the newest at once.

#include "common/weights/policy_weights.h"

#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>
#include <spdlog/spdlog.h>
#include <torch/torch.h>
#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "common/config_loader.h"
#include "common/dds/cyclone_config.h"
#include "common/dds/participant.h"
#include "common/nn/policy_net.h"
#include "common/weights/tensor_bundle.h"
#include "tests/support/identities.h"
#include "tests/support/wait_until.h"

namespace socnav::common::weights {
namespace {

using test_support::WaitUntil;

using std::chrono::seconds;

// The smoke preset with small maps and a small network.
config::Config SmallConfig() {
  config::Config cfg =
      LoadConfig(std::string(SOCNAV_SOURCE_DIR) + "/deploy/configs/smoke.textproto");
  cfg.mutable_map()->set_rows(32);
  cfg.mutable_map()->set_cols(64);
  cfg.mutable_map()->set_frames(4);
  cfg.mutable_policy()->set_trunk_hidden(32);
  cfg.mutable_policy()->set_head_hidden(16);
  return cfg;
}

dds::CycloneOptions TestOptions(uint32_t domain) {
  dds::CycloneOptions options;
  options.domain_id = domain;
  options.receive_buffer_bytes =
      std::min<uint64_t>(4ull << 20, dds::GrantableReceiveBuffer(dds::ReadRmemMax()));
  return options;
}

uint32_t Crc(const std::string& bytes) {
  return static_cast<uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
}

std::shared_ptr<nn::PolicyActor> SeededActor(const config::Config& cfg, uint64_t seed) {
  torch::manual_seed(seed);
  return std::make_shared<nn::PolicyActor>(cfg);
}

// A wire sample over `bytes` (which must outlive it) that claims cfg's architecture.
struct Blob {
  Blob(const config::Config& cfg, uint64_t version, std::string payload, uint32_t crc)
      : bytes(std::move(payload)), arch(nn::ArchitectureId(cfg)) {
    sample.policy_id = 0;
    sample.version = version;
    sample.architecture_id = arch.data();
    sample.architecture_hash = ArchitectureHash(*SeededActor(cfg, 0));
    sample.bundle._buffer = reinterpret_cast<uint8_t*>(bytes.data());
    sample.bundle._length = sample.bundle._maximum = static_cast<uint32_t>(bytes.size());
    sample.bundle._release = false;
    sample.checksum = crc;
  }
  std::string bytes;
  std::string arch;
  wire::PolicyWeights sample{};
};

// The serialized bundle the learner would publish for `net` as `version`.
std::string BundleBytes(const config::Config& cfg, const nn::PolicyActor& net, uint64_t version) {
  return SerializeBundle(MakeBundle(nn::ArchitectureId(cfg), ArchitectureHash(net), version,
                                    {ModuleEntry(kActorEntry, net)}));
}

std::string CorruptedBytes(const config::Config& cfg, uint32_t* original_crc) {
  std::string bytes = BundleBytes(cfg, *SeededActor(cfg, 1), 2);
  *original_crc = Crc(bytes);
  bytes[bytes.size() / 2] ^= 0x5a;
  return bytes;
}

std::string TruncatedBytes(const config::Config& cfg) {
  std::string bytes = BundleBytes(cfg, *SeededActor(cfg, 1), 2);
  bytes.resize(bytes.size() * 2 / 3);
  return bytes;
}

// A policy input batch of `n` random states for `cfg`.
nn::PolicyInput RandomInput(const config::Config& cfg, int64_t n) {
  torch::manual_seed(99);
  std::vector<int64_t> shape{n};
  for (int64_t d : nn::LaserShape(cfg)) shape.push_back(d);
  return {(torch::rand(shape) > 0.9).to(torch::kFloat), torch::rand({n, 2}), torch::rand({n, 2})};
}

std::string MakeIdentities(const std::string& name) {
  return test_support::MakeIdentities("weights_signature", name);
}

TEST(VerifyPolicyWeights, UnderSecurityOnlyBlobsSignedByTheTrustedKeyPass) {
  const config::Config cfg = SmallConfig();
  const std::string arch = nn::ArchitectureId(cfg);
  const uint64_t hash = ArchitectureHash(*SeededActor(cfg, 0));
  const std::string ids = MakeIdentities("trusted");
  const std::string other = MakeIdentities("other");
  const WeightsSigner signer(ids + "/learner/weights-key.pem");
  const WeightsSigner stranger(other + "/learner/weights-key.pem");
  const WeightsVerifier verifier(ids + "/weights-pub.pem");
  const std::string bundle = BundleBytes(cfg, *SeededActor(cfg, 1), 2);
  const std::string signed_blob = signer.Sign(2, hash, bundle);
  EXPECT_EQ(
      VerifyPolicyWeights(Blob(cfg, 2, signed_blob, Crc(signed_blob)).sample, arch, hash, &verifier)
          .version(),
      2u);

  auto message = [&](const Blob& blob) {
    try {
      VerifyPolicyWeights(blob.sample, arch, hash, &verifier);
    } catch (const BundleError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  // Unsigned, though its CRC and architecture are right.
  EXPECT_NE(message(Blob(cfg, 2, bundle, Crc(bundle))).find("unsigned weights"), std::string::npos);
  // Signed for version 2, published as a version far ahead (the CRC recomputed to match).
  EXPECT_NE(
      message(Blob(cfg, uint64_t{1} << 63, signed_blob, Crc(signed_blob))).find("bad signature"),
      std::string::npos);
  // A byte of the weights changed after signing.
  std::string tampered = signed_blob;
  tampered[tampered.size() - 10] ^= 0x01;
  EXPECT_NE(message(Blob(cfg, 2, tampered, Crc(tampered))).find("bad signature"),
            std::string::npos);
  // Signed by a key nobody trusts.
  const std::string foreign = stranger.Sign(2, hash, bundle);
  EXPECT_NE(message(Blob(cfg, 2, foreign, Crc(foreign))).find("bad signature"), std::string::npos);
  // Without a verifier (no dds.security) a signed blob is no bundle.
  EXPECT_THROW(VerifyPolicyWeights(Blob(cfg, 2, signed_blob, Crc(signed_blob)).sample, arch, hash),
               BundleError);

  config::Config secured = cfg;
  secured.mutable_dds()->mutable_security()->set_directory(ids);
  EXPECT_TRUE(SignerFromConfig(secured));
  EXPECT_TRUE(VerifierFromConfig(secured));
  EXPECT_FALSE(SignerFromConfig(cfg)) << "no signing without dds.security";
  std::filesystem::remove(ids + "/learner/weights-key.pem");
  try {
    SignerFromConfig(secured);
    FAIL() << "a missing signing key was accepted";
  } catch (const BundleError& e) {
    EXPECT_NE(std::string(e.what()).find("learner/weights-key.pem"), std::string::npos) << e.what();
  }
  EXPECT_THROW(WeightsVerifier(ids + "/learner/cert.pem"), BundleError) << "not an Ed25519 key";
}

TEST(VerifyPolicyWeights, AcceptsAGoodBlobAndNamesWhatIsWrongWithBadOnes) {
  const config::Config cfg = SmallConfig();
  const std::string arch = nn::ArchitectureId(cfg);
  const uint64_t hash = ArchitectureHash(*SeededActor(cfg, 0));
  const std::string good = BundleBytes(cfg, *SeededActor(cfg, 1), 2);
  EXPECT_EQ(VerifyPolicyWeights(Blob(cfg, 2, good, Crc(good)).sample, arch, hash).version(), 2u);

  auto message = [&](const Blob& blob, uint64_t expected_hash) {
    try {
      VerifyPolicyWeights(blob.sample, arch, expected_hash);
    } catch (const BundleError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  uint32_t crc = 0;
  const std::string corrupted = CorruptedBytes(cfg, &crc);
  EXPECT_NE(message(Blob(cfg, 2, corrupted, crc), hash).find("wire checksum mismatch"),
            std::string::npos);
  const std::string truncated = TruncatedBytes(cfg);
  EXPECT_NE(message(Blob(cfg, 2, truncated, Crc(truncated)), hash)
                .find("truncated or not a TensorBundle"),
            std::string::npos);
  EXPECT_NE(message(Blob(cfg, 2, good, Crc(good)), hash ^ 1).find("architecture hash"),
            std::string::npos);
  Blob other_arch(cfg, 2, good, Crc(good));
  std::string other = "td3-other";
  other_arch.sample.architecture_id = other.data();
  EXPECT_NE(message(other_arch, hash).find("architecture \"td3-other\" is not this process's"),
            std::string::npos);
}

TEST(RestorePolicyActor, RejectsABundleWithoutTheActorEntry) {
  const config::Config cfg = SmallConfig();
  const auto net = SeededActor(cfg, 1);
  const bundle::TensorBundle bundle = MakeBundle(nn::ArchitectureId(cfg), ArchitectureHash(*net), 1,
                                                 {ModuleEntry("critic1", *net)});
  EXPECT_THROW(RestorePolicyActor(cfg, bundle), BundleError);
}

// What a receiver handed over, for a test to wait on.
class Inbox {
 public:
  WeightsReceiver::Callback callback() {
    return [this](ReceivedPolicy p) {
      std::lock_guard<std::mutex> lock(mu_);
      got_.push_back(std::move(p));
      cv_.notify_all();
    };
  }
  // Waits until `count` policies arrived; false after 20 s.
  bool WaitFor(std::size_t count) {
    std::unique_lock<std::mutex> lock(mu_);
    return cv_.wait_for(lock, seconds(20), [&] { return got_.size() >= count; });
  }
  // Waits until a policy of `version` arrived; false after 20 s.
  bool WaitForVersion(uint64_t version) {
    std::unique_lock<std::mutex> lock(mu_);
    return cv_.wait_for(lock, seconds(20), [&] {
      return std::any_of(got_.begin(), got_.end(),
                         [&](const ReceivedPolicy& p) { return p.version == version; });
    });
  }
  std::vector<ReceivedPolicy> got() {
    std::lock_guard<std::mutex> lock(mu_);
    return got_;
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<ReceivedPolicy> got_;
};

TEST(WeightsReceiver, RestoredActorGivesTheSourceOutputsExactly) {
  const config::Config cfg = SmallConfig();
  dds::Domain domain(TestOptions(140));
  dds::Participant learner(domain);
  dds::Participant robot(domain);
  WeightsPublisher publisher(cfg, learner);
  Inbox inbox;
  WeightsReceiver receiver(cfg, robot, "test", inbox.callback());

  const auto source = SeededActor(cfg, 1234);
  const std::size_t bytes = publisher.Publish(*source, 3);
  EXPECT_GT(bytes, static_cast<std::size_t>(nn::ParameterCount(*source)) * 4);
  ASSERT_TRUE(inbox.WaitFor(1));
  const ReceivedPolicy got = inbox.got()[0];
  EXPECT_EQ(got.version, 3u);
  EXPECT_GT(got.received_ns, 0);
  ASSERT_NE(got.actor, nullptr);
  EXPECT_NE(got.actor.get(), source.get());

  torch::NoGradGuard no_grad;
  const nn::PolicyInput input = RandomInput(cfg, 5);
  const torch::Tensor want = source->forward(input);
  EXPECT_TRUE(torch::equal(got.actor->forward(input), want));
  // A differently seeded network does not (the comparison can fail).
  EXPECT_FALSE(torch::equal(SeededActor(cfg, 1)->forward(input), want));
  const WeightsReceiverCounters c = receiver.counters();
  EXPECT_EQ(c.accepted, 1u);
  EXPECT_EQ(c.rejected, 0u);
  EXPECT_EQ(c.newest_version, 3u);
}

TEST(WeightsReceiver, RejectsBadBlobsWithAReasonAndKeepsWorking) {
  const config::Config cfg = SmallConfig();
  auto ring = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(64);
  spdlog::default_logger()->sinks().push_back(ring);
  {
    dds::Domain domain(TestOptions(141));
    dds::Participant learner(domain);
    dds::Participant robot(domain);
    WeightsPublisher publisher(cfg, learner);
    Inbox inbox;
    WeightsReceiver receiver(cfg, robot, "test", inbox.callback());

    // Each bad blob claims a newer version, so only the checks can stop it.
    uint32_t crc = 0;
    const std::string corrupted = CorruptedBytes(cfg, &crc);
    publisher.PublishRaw(Blob(cfg, 5, corrupted, crc).sample);
    ASSERT_TRUE(WaitUntil([&] { return receiver.counters().rejected == 1; }));
    const std::string truncated = TruncatedBytes(cfg);
    publisher.PublishRaw(Blob(cfg, 6, truncated, Crc(truncated)).sample);
    ASSERT_TRUE(WaitUntil([&] { return receiver.counters().rejected == 2; }));
    config::Config wide = cfg;
    wide.mutable_policy()->set_trunk_hidden(48);
    dds::Participant other_learner(domain);
    WeightsPublisher wrong(wide, other_learner);
    wrong.Publish(*SeededActor(wide, 3), 7);
    ASSERT_TRUE(WaitUntil([&] { return receiver.counters().rejected == 3; }));

    const auto source = SeededActor(cfg, 8);
    publisher.Publish(*source, 8);
    ASSERT_TRUE(inbox.WaitFor(1));
    EXPECT_EQ(inbox.got().size(), 1u);
    EXPECT_EQ(inbox.got()[0].version, 8u);
    const WeightsReceiverCounters c = receiver.counters();
    EXPECT_EQ(c.rejected, 3u);
    EXPECT_EQ(c.accepted, 1u);
    EXPECT_EQ(c.newest_version, 8u);
  }
  spdlog::default_logger()->sinks().pop_back();

  std::vector<std::string> rejections;
  for (const std::string& line : ring->last_formatted()) {
    if (line.find("rejected policy version") != std::string::npos) rejections.push_back(line);
  }
  ASSERT_EQ(rejections.size(), 3u);
  EXPECT_NE(rejections[0].find("version 5"), std::string::npos);
  EXPECT_NE(rejections[0].find("wire checksum mismatch"), std::string::npos);
  EXPECT_NE(rejections[1].find("truncated or not a TensorBundle"), std::string::npos);
  EXPECT_NE(rejections[2].find("is not this process's"), std::string::npos);
}

TEST(WeightsReceiver, IgnoresVersionsNotNewerThanTheNewestAccepted) {
  const config::Config cfg = SmallConfig();
  dds::Domain domain(TestOptions(142));
  dds::Participant learner(domain);
  dds::Participant robot(domain);
  WeightsPublisher publisher(cfg, learner);
  Inbox inbox;
  WeightsReceiver receiver(cfg, robot, "test", inbox.callback());
  const auto net = SeededActor(cfg, 1);

  publisher.Publish(*net, 5);
  ASSERT_TRUE(inbox.WaitFor(1));
  publisher.Publish(*net, 3);
  ASSERT_TRUE(WaitUntil([&] { return receiver.counters().stale == 1; }));
  publisher.Publish(*net, 5);
  ASSERT_TRUE(WaitUntil([&] { return receiver.counters().stale == 2; }));
  publisher.Publish(*net, 6);
  ASSERT_TRUE(inbox.WaitFor(2));
  const std::vector<ReceivedPolicy> got = inbox.got();
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].version, 5u);
  EXPECT_EQ(got[1].version, 6u);
  EXPECT_EQ(receiver.counters().newest_version, 6u);
  EXPECT_EQ(receiver.counters().rejected, 0u);
}

TEST(WeightsReceiver, ALateJoinerGetsTheNewestVersionAtOnce) {
  const config::Config cfg = SmallConfig();
  dds::Domain domain(TestOptions(143));
  dds::Participant learner(domain);
  WeightsPublisher publisher(cfg, learner);
  publisher.Publish(*SeededActor(cfg, 1), 1);
  const auto newest = SeededActor(cfg, 2);
  publisher.Publish(*newest, 2);

  dds::Participant robot(domain);
  Inbox inbox;
  WeightsReceiver receiver(cfg, robot, "late", inbox.callback());
  ASSERT_TRUE(inbox.WaitFor(1));
  EXPECT_EQ(inbox.got()[0].version, 2u);
  // No older one comes after it: the writer sends in order, so whatever it still had for the
  // late joiner arrives before a version published now, and was accepted or counted stale.
  publisher.Publish(*SeededActor(cfg, 3), 3);
  ASSERT_TRUE(inbox.WaitForVersion(3));
  const std::vector<ReceivedPolicy> got = inbox.got();
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].version, 2u);
  EXPECT_EQ(got[1].version, 3u);
  const WeightsReceiverCounters c = receiver.counters();
  EXPECT_EQ(c.accepted, 2u);
  EXPECT_EQ(c.stale, 0u) << "version 1 reached the late joiner";
  EXPECT_EQ(c.rejected, 0u);
  torch::NoGradGuard no_grad;
  const nn::PolicyInput input = RandomInput(cfg, 2);
  EXPECT_TRUE(torch::equal(got[0].actor->forward(input), newest->forward(input)));
}

}  // namespace
}  // namespace socnav::common::weights
