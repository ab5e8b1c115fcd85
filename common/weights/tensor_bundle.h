#pragma once
// Named-tensor bundles: LibTorch modules and Adam optimizers to and from socnav.bundle protobufs
// (PolicyWeights payloads and checkpoints). Loading validates everything before it copies
// anything, so a bad bundle never leaves a network half-overwritten.
//
// Torch is part of this interface; sim and DDS code must not include this header.

#include <torch/nn/module.h>
#include <torch/optim/adam.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "idl/tensor_bundle.pb.h"

namespace socnav::common::weights {

// A bundle that cannot be read or does not fit its target; what() names the problem, e.g.
// `entry "actor": tensor "trunk.conv1.weight": shape [4,1,3,3,3] expected [8,1,3,3,3]`.
class BundleError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Stable 64-bit hash (FNV-1a) of the names, kinds, dtypes and shapes of every defined parameter
// and buffer of `module`, recursively; equal in any process that builds the same network.
uint64_t ArchitectureHash(const torch::nn::Module& module);

// Copies every defined parameter and buffer of `module` (recursively, to CPU) into an entry.
bundle::Entry ModuleEntry(const std::string& name, const torch::nn::Module& module);

// Copies `optimizer`'s options per group ("group.G.lr", ".beta1", ".beta2", ".eps",
// ".weight_decay") and its state per parameter in parameter order ("group.G.param.I.step",
// ".exp_avg", ".exp_avg_sq", and ".max_exp_avg_sq" with amsgrad) into an entry; a parameter
// that has no state yet is written as the zero state Adam would create for it.
bundle::Entry AdamEntry(const std::string& name, const torch::optim::Adam& optimizer);

// Assembles a bundle from `entries` and seals it (SealBundle).
bundle::TensorBundle MakeBundle(const std::string& architecture_id, uint64_t architecture_hash,
                                uint64_t version, std::vector<bundle::Entry> entries);

// CRC-32 of everything in `bundle` except its checksum field.
uint32_t BundleChecksum(const bundle::TensorBundle& bundle);

// Sets `bundle`'s checksum to BundleChecksum of its current content.
void SealBundle(bundle::TensorBundle* bundle);

// Throws BundleError("checksum mismatch ...") unless `bundle` carries its correct checksum.
void VerifyChecksum(const bundle::TensorBundle& bundle);

// Protobuf bytes of `bundle` (throws BundleError if it is over protobuf's 2 GiB limit).
std::string SerializeBundle(const bundle::TensorBundle& bundle);

// Parses and checksum-verifies `bytes`; throws BundleError("truncated or not a TensorBundle")
// or BundleError("checksum mismatch ...").
bundle::TensorBundle ParseBundle(const std::string& bytes);

// Writes `bytes` to `path` atomically: a temp file beside it, fsync, rename, fsync of the
// folder; on failure the temp file is removed, `path` is untouched, and BundleError is thrown.
void WriteFileAtomically(const std::string& bytes, const std::string& path);

// WriteFileAtomically of SerializeBundle(bundle).
void WriteBundleFile(const bundle::TensorBundle& bundle, const std::string& path);

// The largest file ReadFileBytes reads: far above any bundle this project writes (weights are
// a few MB, a checkpoint holds several networks and their optimizer states), so a larger one is
// not a bundle.
inline constexpr uint64_t kMaxBundleFileBytes = uint64_t{8} << 30;

// The whole file at `path`; throws BundleError naming it when it cannot be read, is larger than
// kMaxBundleFileBytes or does not fit in memory.
std::string ReadFileBytes(const std::string& path);

// Reads and parses the file at `path` as ParseBundle does; errors are prefixed with the path.
bundle::TensorBundle ReadBundleFile(const std::string& path);

// What RestoreBundle fills: the architecture the bundle must declare and, per entry name, the
// module or Adam optimizer that entry is loaded into (one entry may fill several targets).
struct BundleTargets {
  std::string architecture_id;
  uint64_t architecture_hash = 0;
  std::vector<std::pair<std::string, torch::nn::Module*>> modules;
  std::vector<std::pair<std::string, torch::optim::Adam*>> optimizers;
};

// Loads `bundle` into `targets` after checking the checksum, the architecture id, that each
// targeted entry exists once with the right kind and exactly the expected tensor names, dtypes,
// shapes and data sizes, and the architecture hash; entries no target names are ignored. Copies
// to each tensor's own device without autograd and restores Adam options and state. Throws
// BundleError naming the first problem and then has changed nothing.
void RestoreBundle(const bundle::TensorBundle& bundle, const BundleTargets& targets);

}  // namespace socnav::common::weights
