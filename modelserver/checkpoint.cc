#include "modelserver/checkpoint.h"

#include <exception>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>

#include "common/weights/tensor_bundle.h"

namespace socnav::modelserver {
namespace {

// The non-weight part of a checkpoint as buffers, so that it travels through bundles checked
// like any module: a wrong elite count or ensemble size is a shape mismatch.
class StateModule : public torch::nn::Module {
 public:
  StateModule(std::size_t members, std::size_t elites)
      : elites(
            register_buffer("elites", torch::zeros({static_cast<int64_t>(elites)}, torch::kLong))),
        holdout_loss(register_buffer(
            "holdout_loss", torch::zeros({static_cast<int64_t>(members)}, torch::kDouble))),
        trained_at(register_buffer("trained_at_env_inserts", torch::zeros({1}, torch::kLong))),
        last_training_s(register_buffer("last_training_s", torch::zeros({1}, torch::kDouble))) {}

  torch::Tensor elites;
  torch::Tensor holdout_loss;
  torch::Tensor trained_at;
  torch::Tensor last_training_s;
};

std::string MemberEntry(std::size_t m) { return "model." + std::to_string(m); }

// The architecture of the ensemble with its state: every member and the state module.
uint64_t EnsembleHash(const Ensemble& ensemble, const std::shared_ptr<StateModule>& state) {
  torch::nn::Module holder;
  for (std::size_t m = 0; m < ensemble.size(); ++m) {
    holder.register_module("model" + std::to_string(m), ensemble.member(m).ptr());
  }
  holder.register_module("state", state);
  return common::weights::ArchitectureHash(holder);
}

}  // namespace

std::string CheckpointPath(const std::string& run_dir, const std::string& checkpoint_dir) {
  return (std::filesystem::path(run_dir) / checkpoint_dir / "modelserver.bundle").string();
}

bundle::TensorBundle CheckpointBundle(Ensemble& ensemble, const EnsembleState& state) {
  if (state.holdout_loss.size() != ensemble.size()) {
    throw common::weights::BundleError(
        "CheckpointBundle: " + std::to_string(state.holdout_loss.size()) + " held-out losses for " +
        std::to_string(ensemble.size()) + " members");
  }
  auto module = std::make_shared<StateModule>(ensemble.size(), ensemble.elites().size());
  module->elites.copy_(torch::tensor(ensemble.elites(), torch::kLong));
  module->holdout_loss.copy_(torch::tensor(state.holdout_loss, torch::kDouble));
  module->trained_at.fill_(static_cast<int64_t>(state.trained_at_env_inserts));
  module->last_training_s.fill_(state.last_training_s);
  std::vector<bundle::Entry> entries;
  for (std::size_t m = 0; m < ensemble.size(); ++m) {
    entries.push_back(common::weights::ModuleEntry(MemberEntry(m), *ensemble.member(m)));
    entries.push_back(common::weights::AdamEntry(MemberEntry(m) + ".adam", ensemble.optimizer(m)));
  }
  entries.push_back(common::weights::ModuleEntry("state", *module));
  return common::weights::MakeBundle(kCheckpointArchitecture, EnsembleHash(ensemble, module),
                                     state.model_version, std::move(entries));
}

void SaveCheckpoint(Ensemble& ensemble, const EnsembleState& state, const std::string& path,
                    const common::weights::WeightsSigner* signer) {
  const bundle::TensorBundle bundle = CheckpointBundle(ensemble, state);
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  std::error_code ec;
  if (!folder.empty()) std::filesystem::create_directories(folder, ec);
  if (ec) {
    throw common::weights::BundleError("SaveCheckpoint: cannot create " + folder.string() + ": " +
                                       ec.message());
  }
  if (signer != nullptr) {
    common::weights::WriteFileAtomically(signer->SignFile(common::weights::SerializeBundle(bundle)),
                                         path);
  } else {
    common::weights::WriteBundleFile(bundle, path);
  }
}

EnsembleState RestoreCheckpoint(Ensemble* ensemble, const bundle::TensorBundle& bundle,
                                const std::string& source) {
  auto module = std::make_shared<StateModule>(ensemble->size(), ensemble->elites().size());
  common::weights::BundleTargets targets;
  targets.architecture_id = kCheckpointArchitecture;
  targets.architecture_hash = EnsembleHash(*ensemble, module);
  for (std::size_t m = 0; m < ensemble->size(); ++m) {
    targets.modules.emplace_back(MemberEntry(m), ensemble->member(m).ptr().get());
    targets.optimizers.emplace_back(MemberEntry(m) + ".adam", &ensemble->optimizer(m));
  }
  targets.modules.emplace_back("state", module.get());
  try {
    // The state first: elites that do not fit the ensemble must leave the weights untouched.
    common::weights::BundleTargets state_only = targets;
    state_only.modules.clear();
    state_only.optimizers.clear();
    state_only.modules.emplace_back("state", module.get());
    common::weights::RestoreBundle(bundle, state_only);
    const torch::Tensor e = module->elites.contiguous();
    const std::vector<int64_t> elites(e.data_ptr<int64_t>(), e.data_ptr<int64_t>() + e.numel());
    for (const int64_t m : elites) {
      if (m < 0 || m >= static_cast<int64_t>(ensemble->size())) {
        throw common::weights::BundleError("elite " + std::to_string(m) + " is not one of the " +
                                           std::to_string(ensemble->size()) + " members");
      }
    }
    common::weights::RestoreBundle(bundle, targets);
    ensemble->set_elites(elites);
  } catch (const std::exception& e) {
    throw common::weights::BundleError(source + ": " + e.what());
  }
  EnsembleState state;
  state.model_version = bundle.version();
  state.trained_at_env_inserts = static_cast<uint64_t>(module->trained_at.item<int64_t>());
  state.last_training_s = module->last_training_s.item<double>();
  const torch::Tensor h = module->holdout_loss.contiguous();
  state.holdout_loss.assign(h.data_ptr<double>(), h.data_ptr<double>() + h.numel());
  return state;
}

EnsembleState LoadCheckpoint(Ensemble* ensemble, const std::string& path,
                             const common::weights::WeightsVerifier* verifier) {
  return RestoreCheckpoint(ensemble, common::weights::ReadSignedBundleFile(path, verifier), path);
}

}  // namespace socnav::modelserver
