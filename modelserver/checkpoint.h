#pragma once
// The modelserver's checkpoint: one tensor bundle (common/weights/tensor_bundle.h) holding every
// ensemble member ("model.<m>") and its Adam state ("model.<m>.adam") as their own entries, and
// a "state" entry with the elites, the members' held-out losses, the training counters and the
// last training's wall time; the bundle's version is the model version. Written atomically;
// restored all or nothing.

#include <cstdint>
#include <string>
#include <vector>

#include "common/weights/weights_signature.h"
#include "idl/tensor_bundle.pb.h"
#include "modelserver/ensemble.h"

namespace socnav::modelserver {

// The architecture id every modelserver checkpoint carries.
inline constexpr char kCheckpointArchitecture[] = "socnav-world-model-ensemble";

// What a checkpoint holds besides the weights.
struct EnsembleState {
  uint64_t model_version = 0;           // trainings that produced these weights
  uint64_t trained_at_env_inserts = 0;  // the replay's env inserts at the last training
  std::vector<double> holdout_loss;     // per member, from the last training
  double last_training_s = 0.0;         // wall time the last training took (time-share pacing)
};

// <run_dir>/<checkpoint_dir>/modelserver.bundle (checkpoint_dir used as is when absolute).
std::string CheckpointPath(const std::string& run_dir, const std::string& checkpoint_dir);

// `ensemble` (members, optimizers, elites) and `state` as one bundle; holdout_loss must have one
// value per member. Throws common::weights::BundleError.
bundle::TensorBundle CheckpointBundle(Ensemble& ensemble, const EnsembleState& state);

// Restores what CheckpointBundle made into `ensemble` (same config) and returns the state.
// Throws common::weights::BundleError naming `source` and the first mismatch; then nothing changed.
EnsembleState RestoreCheckpoint(Ensemble* ensemble, const bundle::TensorBundle& bundle,
                                const std::string& source);

// Writes CheckpointBundle(ensemble, state) to `path` atomically, creating its folder, inside a
// signed envelope when `signer` is given (dds.security). Throws common::weights::BundleError.
void SaveCheckpoint(Ensemble& ensemble, const EnsembleState& state, const std::string& path,
                    const common::weights::WeightsSigner* signer = nullptr);

// Restores what SaveCheckpoint wrote into `ensemble` (same config) and returns the state; with
// `verifier`, only a file signed by its key loads. Throws common::weights::BundleError naming the
// path and the first problem (a bad or missing signature among them); then nothing changed.
EnsembleState LoadCheckpoint(Ensemble* ensemble, const std::string& path,
                             const common::weights::WeightsVerifier* verifier = nullptr);

}  // namespace socnav::modelserver
