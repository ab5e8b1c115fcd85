#pragma once
// PolicyWeights on the wire (DESIGN.md §3): the learner publishes the actor's tensor bundle with
// its version, architecture and CRC-32; actors, robots and the modelserver receive it, verify
// it, restore it into a standby network off their own thread and take it between steps. A bad
// blob is rejected with a log line naming what is wrong; the running policy is never touched.
// With a key directory (signing.key_directory, or dds.security.directory's keys; every process
// main requires one, RequireWeightsKeys) the learner signs each blob and receivers accept only
// blobs signed by the trusted key (common/weights/weights_signature.h).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "common/dds/participant.h"
#include "common/dds/reader.h"
#include "common/dds/topic.h"
#include "common/dds/wire_types.h"
#include "common/dds/writer.h"
#include "common/nn/policy_net.h"
#include "common/weights/tensor_bundle.h"
#include "common/weights/weights_signature.h"
#include "idl/config.pb.h"

namespace socnav::common::weights {

// The bundle entry that holds the actor network.
inline constexpr char kActorEntry[] = "actor";

// Checks a received sample against this process's architecture and parses its bundle: wire
// CRC-32, the signature when `verifier` is given (then only signed blobs pass), architecture id
// and hash, then the bundle's own checksum. Throws BundleError naming the first mismatch.
bundle::TensorBundle VerifyPolicyWeights(const wire::PolicyWeights& weights,
                                         const std::string& architecture_id,
                                         uint64_t architecture_hash,
                                         const WeightsVerifier* verifier = nullptr);

// A fresh actor network for `cfg` on cfg.compute().device() holding the weights of `bundle`
// (already verified) ; throws BundleError when the bundle does not fit it (nothing partial).
std::shared_ptr<nn::PolicyActor> RestorePolicyActor(const config::Config& cfg,
                                                    const bundle::TensorBundle& bundle);

// The learner's side: publishes one actor network's weights as PolicyWeights.
class WeightsPublisher {
 public:
  // A writer on `participant` (which must outlive this) for networks of cfg's architecture,
  // signing with the learner's key when the config names a key directory (SignerFromConfig;
  // throws BundleError when that key is missing).
  WeightsPublisher(const config::Config& cfg, const dds::Participant& participant);

  // Publishes `actor`'s weights as `version` (increasing); returns the blob's size in bytes.
  std::size_t Publish(const nn::PolicyActor& actor, uint64_t version);

  // Publishes a ready bundle as it is (tests and benchmarks send bad blobs this way).
  void PublishRaw(const wire::PolicyWeights& weights);

  // Waits until at least `count` weights readers are matched; false after `timeout`.
  bool WaitForReaders(uint32_t count, std::chrono::nanoseconds timeout) const;

 private:
  dds::Topic<wire::PolicyWeights> topic_;
  dds::Writer<wire::PolicyWeights> writer_;
  std::string architecture_id_;
  uint64_t architecture_hash_;
  std::unique_ptr<WeightsSigner> signer_;  // null without a key directory
};

// A weights update that passed every check.
struct ReceivedPolicy {
  std::shared_ptr<nn::PolicyActor> actor;  // on cfg.compute().device(), ready to run
  uint64_t version = 0;
  int64_t received_ns = 0;  // steady clock when the sample was taken from DDS
};

struct WeightsReceiverCounters {
  uint64_t accepted = 0;
  uint64_t rejected = 0;  // bad checksum, signature, architecture or bundle
  uint64_t stale = 0;     // versions not newer than the newest accepted
  uint64_t newest_version = 0;
};

// The receiving side: a loader thread takes PolicyWeights, verifies and restores each newer
// version into a standby network and hands it to `on_policy` (called on the loader thread; it
// should only swap a pointer). Late joiners get the newest version at once (transient-local).
class WeightsReceiver {
 public:
  using Callback = std::function<void(ReceivedPolicy)>;
  // Reads on `participant` (which must outlive this) for cfg's architecture, accepting only
  // signed blobs when the config names a key directory (VerifierFromConfig; throws BundleError
  // when the trusted key is missing); `process` names the log lines. Starts the loader thread.
  WeightsReceiver(const config::Config& cfg, const dds::Participant& participant,
                  std::string process, Callback on_policy);
  // Stops and joins the loader thread.
  ~WeightsReceiver();
  WeightsReceiver(const WeightsReceiver&) = delete;
  WeightsReceiver& operator=(const WeightsReceiver&) = delete;

  // A snapshot of the counters (thread-safe).
  WeightsReceiverCounters counters() const;

 private:
  void Loop();
  void Load(const wire::PolicyWeights& weights);

  config::Config cfg_;
  std::string process_;
  Callback on_policy_;
  std::string architecture_id_;
  uint64_t architecture_hash_;
  std::unique_ptr<WeightsVerifier> verifier_;  // null without a key directory
  dds::Topic<wire::PolicyWeights> topic_;
  dds::Reader<wire::PolicyWeights> reader_;
  std::atomic<uint64_t> accepted_{0}, rejected_{0}, stale_{0}, newest_{0};
  std::atomic<bool> stop_{false};
  std::thread loader_;
};

}  // namespace socnav::common::weights
