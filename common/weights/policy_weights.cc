#include "common/weights/policy_weights.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <torch/torch.h>
#include <zlib.h>

#include <chrono>
#include <exception>
#include <utility>

#include "common/dds/qos.h"
#include "common/dds/sequence.h"

namespace socnav::common::weights {
namespace {

uint32_t Crc32(const uint8_t* data, std::size_t size) {
  uLong crc = crc32_z(0L, Z_NULL, 0);
  if (size > 0) crc = crc32_z(crc, data, size);
  return static_cast<uint32_t>(crc);
}

int64_t SteadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// The architecture hash of cfg's actor network (built on the CPU; the hash ignores devices).
uint64_t ActorArchitectureHash(const config::Config& cfg) {
  const nn::PolicyActor net(cfg);
  return ArchitectureHash(net);
}

}  // namespace

bundle::TensorBundle VerifyPolicyWeights(const wire::PolicyWeights& weights,
                                         const std::string& architecture_id,
                                         uint64_t architecture_hash,
                                         const WeightsVerifier* verifier) {
  const uint8_t* data = weights.bundle._buffer;
  const std::size_t size = weights.bundle._length;
  const uint32_t crc = Crc32(data, size);
  if (crc != weights.checksum) {
    throw BundleError(
        fmt::format("wire checksum mismatch: CRC-32 of the {} bytes is {:08x}, the "
                    "sample says {:08x}",
                    size, crc, weights.checksum));
  }
  const std::string arch = weights.architecture_id ? weights.architecture_id : "";
  if (arch != architecture_id) {
    throw BundleError(
        fmt::format("architecture \"{}\" is not this process's \"{}\"", arch, architecture_id));
  }
  if (weights.architecture_hash != architecture_hash) {
    throw BundleError(fmt::format("architecture hash {:016x} is not this process's {:016x}",
                                  weights.architecture_hash, architecture_hash));
  }
  std::string_view blob(reinterpret_cast<const char*>(data), size);
  if (verifier != nullptr) blob = verifier->Open(blob, weights.version, weights.architecture_hash);
  bundle::TensorBundle parsed = ParseBundle(std::string(blob));
  if (parsed.architecture_id() != architecture_id ||
      parsed.architecture_hash() != architecture_hash) {
    throw BundleError(fmt::format(
        "the bundle inside declares architecture \"{}\" (hash {:016x}), the sample \"{}\"",
        parsed.architecture_id(), parsed.architecture_hash(), arch));
  }
  return parsed;
}

std::shared_ptr<nn::PolicyActor> RestorePolicyActor(const config::Config& cfg,
                                                    const bundle::TensorBundle& bundle) {
  auto net = std::make_shared<nn::PolicyActor>(cfg);
  net->to(torch::Device(cfg.compute().device()));
  BundleTargets targets;
  targets.architecture_id = nn::ArchitectureId(cfg);
  targets.architecture_hash = ArchitectureHash(*net);
  targets.modules.emplace_back(kActorEntry, net.get());
  RestoreBundle(bundle, targets);
  return net;
}

WeightsPublisher::WeightsPublisher(const config::Config& cfg, const dds::Participant& participant)
    : topic_(participant),
      writer_(participant, topic_, dds::qos::Weights()),
      architecture_id_(nn::ArchitectureId(cfg)),
      architecture_hash_(ActorArchitectureHash(cfg)),
      signer_(SignerFromConfig(cfg)) {}

std::size_t WeightsPublisher::Publish(const nn::PolicyActor& actor, uint64_t version) {
  const uint64_t hash = ArchitectureHash(actor);
  if (hash != architecture_hash_) {
    throw BundleError(fmt::format(
        "WeightsPublisher: the network's architecture hash {:016x} is not the config's {:016x}",
        hash, architecture_hash_));
  }
  std::string bytes = SerializeBundle(
      MakeBundle(architecture_id_, architecture_hash_, version, {ModuleEntry(kActorEntry, actor)}));
  if (signer_) bytes = signer_->Sign(version, architecture_hash_, bytes);
  wire::PolicyWeights sample{};
  sample.policy_id = 0;
  sample.version = version;
  sample.architecture_id = architecture_id_.data();
  sample.architecture_hash = architecture_hash_;
  common::dds::BorrowSequence(&sample.bundle, reinterpret_cast<uint8_t*>(bytes.data()),
                              bytes.size());
  sample.checksum = Crc32(sample.bundle._buffer, bytes.size());
  PublishRaw(sample);
  return bytes.size();
}

void WeightsPublisher::PublishRaw(const wire::PolicyWeights& weights) { writer_.Write(weights); }

bool WeightsPublisher::WaitForReaders(uint32_t count, std::chrono::nanoseconds timeout) const {
  return writer_.WaitForMatch(count, timeout);
}

WeightsReceiver::WeightsReceiver(const config::Config& cfg, const dds::Participant& participant,
                                 std::string process, Callback on_policy)
    : cfg_(cfg),
      process_(std::move(process)),
      on_policy_(std::move(on_policy)),
      architecture_id_(nn::ArchitectureId(cfg)),
      architecture_hash_(ActorArchitectureHash(cfg)),
      verifier_(VerifierFromConfig(cfg)),
      topic_(participant),
      reader_(participant, topic_, dds::qos::Weights()) {
  loader_ = std::thread([this] { Loop(); });
}

WeightsReceiver::~WeightsReceiver() {
  stop_ = true;
  loader_.join();
}

WeightsReceiverCounters WeightsReceiver::counters() const {
  WeightsReceiverCounters c;
  c.accepted = accepted_.load();
  c.rejected = rejected_.load();
  c.stale = stale_.load();
  c.newest_version = newest_.load();
  return c;
}

void WeightsReceiver::Loop() {
  while (!stop_.load()) {
    if (!reader_.WaitForData(std::chrono::milliseconds(50))) continue;
    dds::Loan<wire::PolicyWeights> loan = reader_.TakeLoan(4);
    for (std::size_t i = 0; i < loan.size(); ++i) {
      if (loan.valid(i)) Load(loan[i]);
    }
  }
}

void WeightsReceiver::Load(const wire::PolicyWeights& weights) {
  const int64_t received_ns = SteadyNowNs();
  if (weights.version <= newest_.load()) {
    ++stale_;
    spdlog::info("{}: ignoring policy version {} (running {})", process_, weights.version,
                 newest_.load());
    return;
  }
  ReceivedPolicy policy;
  try {
    const bundle::TensorBundle parsed =
        VerifyPolicyWeights(weights, architecture_id_, architecture_hash_, verifier_.get());
    policy.actor = RestorePolicyActor(cfg_, parsed);
  } catch (const std::exception& e) {
    ++rejected_;
    spdlog::warn("{}: rejected policy version {} ({} bytes): {}; keeping version {}", process_,
                 weights.version, weights.bundle._length, e.what(), newest_.load());
    return;
  }
  policy.version = weights.version;
  policy.received_ns = received_ns;
  newest_ = weights.version;
  ++accepted_;
  spdlog::info("{}: policy version {} verified and restored", process_, weights.version);
  on_policy_(std::move(policy));
}

}  // namespace socnav::common::weights
