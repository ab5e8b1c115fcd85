#pragma once
// Learner checkpoints: actor, both critics, their targets, both Adam states and the counters in
// one TensorBundle file (its version the policy version of its actor), written atomically as
// <dir>/ckpt-<updates>.bundle; the newest `keep` files are kept. The best evaluated one is
// <dir>/best.bundle with its score in best.csv, outside the rotation. Loading validates
// everything before it changes anything. With a weights key (signing.key_directory or
// dds.security.directory) the files are signed with the learner's weights key and only files
// signed by the trusted key load (common/weights/weights_signature.h).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/nn/policy_net.h"
#include "common/weights/tensor_bundle.h"
#include "common/weights/weights_signature.h"
#include "idl/config.pb.h"
#include "learner/eval_report.h"
#include "learner/td3.h"

namespace socnav::learner {

// What a checkpoint records besides the networks and optimizers.
struct CheckpointCounters {
  uint64_t updates = 0;         // learner updates (Td3::Update calls)
  uint64_t td3_updates = 0;     // Td3::updates(): applied critic updates
  uint64_t td3_skipped = 0;     // Td3::skipped()
  uint64_t policy_version = 0;  // the newest version published
  uint64_t env_inserts = 0;     // the replay's env insert count last seen
};

// The bundle of `td3` (networks built from `cfg`) and `counters`.
bundle::TensorBundle MakeCheckpoint(const config::Config& cfg, const Td3& td3,
                                    const CheckpointCounters& counters);

// Loads `checkpoint` into `td3` (its counters included) and returns its counters; throws
// common::weights::BundleError naming the first problem and then has changed nothing.
CheckpointCounters RestoreCheckpoint(const config::Config& cfg,
                                     const bundle::TensorBundle& checkpoint, Td3* td3);

// The checkpoint file at `path`, its signature checked under cfg's dds.security; throws
// common::weights::BundleError naming the path when it cannot be read, is unsigned or badly signed
// there, or is no bundle.
bundle::TensorBundle ReadCheckpointFile(const config::Config& cfg, const std::string& path);

// The actor of the learner checkpoint file at `path`, built for cfg's networks on the CPU (the
// whole checkpoint is validated as RestoreCheckpoint does); throws common::weights::BundleError
// naming the quoted path and what is wrong (as ReadBundleFile words it) when the file cannot be
// read, is not a checkpoint, or was written for other networks. Sets *counters (when given) to the
// checkpoint's counters.
std::shared_ptr<common::nn::PolicyActor> LoadCheckpointActor(
    const config::Config& cfg, const std::string& path, CheckpointCounters* counters = nullptr);

// The checkpoint files of one folder.
class CheckpointStore {
 public:
  // Checkpoints under `dir` (created on the first Save), keeping the newest `keep` (>= 1).
  explicit CheckpointStore(std::string dir, std::size_t keep = 2);

  // Writes ckpt-<counters.updates>.bundle atomically, then removes older checkpoint files beyond
  // the newest `keep`; returns its path. Throws common::weights::BundleError when it cannot be
  // written.
  std::string Save(const config::Config& cfg, const Td3& td3, const CheckpointCounters& counters);

  // Writes `checkpoint` (a MakeCheckpoint bundle) as best.bundle, signed as Save signs, then
  // `score` as best.csv beside it, each atomically; Save's rotation never removes them. Returns
  // the bundle's path; throws common::weights::BundleError when a file cannot be written.
  std::string SaveBest(const config::Config& cfg, const bundle::TensorBundle& checkpoint,
                       const EvalScore& score) const;

  // The score in best.csv when it parses and names the update count of best.bundle's counters
  // (a checkpoint that reads under cfg's keys); otherwise nullopt and one line in `warnings`
  // saying why, none when neither file is there.
  std::optional<EvalScore> LoadBest(const config::Config& cfg,
                                    std::vector<std::string>* warnings) const;

  // <dir>/best.bundle.
  std::string best_path() const;

  // The checkpoint files there, newest (most updates) first.
  std::vector<std::string> List() const;

  // Loads the newest checkpoint that loads, adding one line per file that did not to
  // `warnings`; nullopt when there is none. Throws common::weights::BundleError naming every file
  // when there are checkpoints but none loads.
  std::optional<CheckpointCounters> LoadNewest(const config::Config& cfg, Td3* td3,
                                               std::vector<std::string>* warnings) const;

  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
  std::size_t keep_;
};

}  // namespace socnav::learner
