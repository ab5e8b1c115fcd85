#pragma once
// End-to-end authentication of policy weights: the learner signs a small manifest of each
// weights blob and of each checkpoint file with Ed25519 (OpenSSL 3), and every receiver or
// reader accepts only those signed by the key it trusts, whatever path they took (DDS, files,
// other hosts).
// The manifest binds the weights' version and architecture hash to the SHA-512 of the bundle, so
// neither can be changed or replayed under another version. On the wire a signed blob is an
// envelope: kSignedMagic, the 64-byte signature, then the serialized bundle.
//
// With dds.security.directory set the keys are files of deploy/security/make-identities.sh:
// <dir>/learner/weights-key.pem (the learner's private key) and <dir>/weights-pub.pem (what every
// receiver trusts).

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "idl/config.pb.h"
#include "idl/tensor_bundle.pb.h"

namespace socnav::common::weights {

// The first bytes of a signed weights blob.
inline constexpr std::string_view kSignedMagic = "SNSIGED1";
inline constexpr std::size_t kSignatureBytes = 64;

// Signs weights blobs with an Ed25519 private key.
class WeightsSigner {
 public:
  // Loads a PEM private key (PKCS#8, Ed25519); throws BundleError naming the file.
  explicit WeightsSigner(const std::string& pem_path);
  ~WeightsSigner();
  WeightsSigner(const WeightsSigner&) = delete;
  WeightsSigner& operator=(const WeightsSigner&) = delete;

  // The signed envelope of `bundle` (serialized TensorBundle) for `version` and
  // `architecture_hash`.
  std::string Sign(uint64_t version, uint64_t architecture_hash, std::string_view bundle) const;
  // The signed envelope of a file's bytes (checkpoints), under a context of its own so that a
  // signed file cannot pass as signed weights or the other way round.
  std::string SignFile(std::string_view bytes) const;

 private:
  // The envelope of `bundle` with the signature of `manifest`.
  std::string Seal(const std::string& manifest, std::string_view bundle) const;

  struct Key;
  std::unique_ptr<Key> key_;
};

// Checks signed weights blobs against one trusted Ed25519 public key.
class WeightsVerifier {
 public:
  // Loads a PEM public key (Ed25519); throws BundleError naming the file.
  explicit WeightsVerifier(const std::string& pem_path);
  ~WeightsVerifier();
  WeightsVerifier(const WeightsVerifier&) = delete;
  WeightsVerifier& operator=(const WeightsVerifier&) = delete;

  // The bundle inside `blob` when it is an envelope signed by the trusted key for `version` and
  // `architecture_hash`; throws BundleError saying what is wrong (unsigned, bad signature).
  std::string_view Open(std::string_view blob, uint64_t version, uint64_t architecture_hash) const;
  // The bytes inside a SignFile envelope read from `path`; throws BundleError naming the path.
  std::string_view OpenFile(std::string_view blob, const std::string& path) const;

  const std::string& path() const { return path_; }

 private:
  // The bytes after an envelope's header; throws BundleError starting with `what` when `blob`
  // is no envelope.
  std::string_view Payload(std::string_view blob, const std::string& what) const;
  // Whether the envelope's signature is the trusted key's over `manifest`.
  bool Verifies(std::string_view blob, const std::string& manifest) const;

  struct Key;
  std::unique_ptr<Key> key_;
  std::string path_;
};

// The directory of the run's keys: dds.security.directory when set, else
// signing.key_directory; empty when the config names neither.
std::string WeightsKeyDirectory(const config::Config& cfg);
// What the learner, actors, model server and robot check at start: throws
// std::runtime_error saying how to name a key when WeightsKeyDirectory
// is empty and signing.allow_unsigned is false (weights are signed on every run).
void RequireWeightsKeys(const config::Config& cfg);

// The learner's signer (<key dir>/learner/weights-key.pem) when WeightsKeyDirectory is not
// empty, else null; throws BundleError when the key file is missing or unusable.
std::unique_ptr<WeightsSigner> SignerFromConfig(const config::Config& cfg);
// A receiver's verifier (<key dir>/weights-pub.pem) when WeightsKeyDirectory is not empty, else
// null; throws BundleError when the key file is missing or unusable.
std::unique_ptr<WeightsVerifier> VerifierFromConfig(const config::Config& cfg);
// The model server's checkpoint signer and verifier (its own key pair,
// <key dir>/modelserver/checkpoint-{key,pub}.pem) when WeightsKeyDirectory is not empty, else
// null; throw BundleError when a key file is missing or unusable.
std::unique_ptr<WeightsSigner> CheckpointSignerFromConfig(const config::Config& cfg);
std::unique_ptr<WeightsVerifier> CheckpointVerifierFromConfig(const config::Config& cfg);

// The bundle in the file at `path`: with `verifier`, only from inside an envelope its key signed;
// without, as ReadBundleFile reads it. Throws BundleError naming the path.
bundle::TensorBundle ReadSignedBundleFile(const std::string& path, const WeightsVerifier* verifier);

}  // namespace socnav::common::weights
