#include "learner/checkpoint.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "common/names.h"
#include "common/text_file.h"

namespace socnav::learner {
namespace {

namespace fs = std::filesystem;

constexpr char kCountersEntry[] = "counters";
constexpr char kPrefix[] = "ckpt-";
constexpr char kSuffix[] = ".bundle";
constexpr char kBestScoreFile[] = "best.csv";
constexpr char kBestScoreHeader[] =
    "updates,env_steps,success_rate,collision_rate,timeout_rate,mean_return,success_se";

std::string ArchitectureIdOf(const config::Config& cfg) {
  return "learner-checkpoint/" + common::nn::ArchitectureId(cfg);
}

uint64_t ArchitectureHashOf(const Td3& td3) {
  return common::weights::ArchitectureHash(*td3.actor()) * 1099511628211ULL ^
         common::weights::ArchitectureHash(*td3.critic(0));
}

// The counters as named int64 scalars, little-endian.
bundle::Entry CountersEntry(const CheckpointCounters& c) {
  bundle::Entry entry;
  entry.set_name(kCountersEntry);
  entry.set_kind(bundle::Entry::KIND_MODULE);
  const std::pair<const char*, uint64_t> values[] = {{"updates", c.updates},
                                                     {"td3_updates", c.td3_updates},
                                                     {"td3_skipped", c.td3_skipped},
                                                     {"policy_version", c.policy_version},
                                                     {"env_inserts", c.env_inserts}};
  for (const auto& [name, value] : values) {
    bundle::Tensor* t = entry.add_tensors();
    t->set_name(name);
    t->set_dtype(bundle::DTYPE_INT64);
    std::string bytes(8, '\0');
    for (int i = 0; i < 8; ++i) bytes[i] = static_cast<char>((value >> (8 * i)) & 0xff);
    t->set_data(bytes);
  }
  return entry;
}

uint64_t CounterValue(const bundle::Entry& entry, const std::string& name) {
  const bundle::Tensor* found = nullptr;
  for (const bundle::Tensor& t : entry.tensors()) {
    if (t.name() != name) continue;
    if (found != nullptr) {
      throw common::weights::BundleError(
          fmt::format("entry \"counters\": tensor \"{}\" twice", name));
    }
    found = &t;
  }
  if (found == nullptr) {
    throw common::weights::BundleError(
        fmt::format("entry \"counters\": tensor \"{}\" missing", name));
  }
  if (found->dtype() != bundle::DTYPE_INT64 || found->shape_size() != 0 ||
      found->data().size() != 8) {
    throw common::weights::BundleError(
        fmt::format("entry \"counters\": tensor \"{}\" is not an int64 scalar", name));
  }
  uint64_t value = 0;
  for (int i = 0; i < 8; ++i) {
    value |= static_cast<uint64_t>(static_cast<uint8_t>(found->data()[i])) << (8 * i);
  }
  return value;
}

CheckpointCounters ReadCounters(const bundle::TensorBundle& checkpoint) {
  const bundle::Entry* entry = nullptr;
  for (const bundle::Entry& e : checkpoint.entries()) {
    if (e.name() != kCountersEntry) continue;
    if (entry != nullptr) throw common::weights::BundleError("entry \"counters\" twice");
    entry = &e;
  }
  if (entry == nullptr) throw common::weights::BundleError("entry \"counters\" missing");
  CheckpointCounters c;
  c.updates = CounterValue(*entry, "updates");
  c.td3_updates = CounterValue(*entry, "td3_updates");
  c.td3_skipped = CounterValue(*entry, "td3_skipped");
  c.policy_version = CounterValue(*entry, "policy_version");
  c.env_inserts = CounterValue(*entry, "env_inserts");
  return c;
}

// The update count in a checkpoint file name, or nullopt for any other name.
std::optional<uint64_t> UpdatesOf(const std::string& name) {
  const std::string prefix = kPrefix, suffix = kSuffix;
  if (name.size() <= prefix.size() + suffix.size() || name.rfind(prefix, 0) != 0 ||
      name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
    return std::nullopt;
  }
  const std::string digits =
      name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  if (digits.size() > 19 || !std::all_of(digits.begin(), digits.end(), ::isdigit)) {
    return std::nullopt;
  }
  return std::stoull(digits);
}

// Writes `checkpoint` to `path` atomically, inside an envelope signed by the learner's key when
// cfg names one.
void WriteCheckpointFile(const config::Config& cfg, const bundle::TensorBundle& checkpoint,
                         const std::string& path) {
  const std::unique_ptr<common::weights::WeightsSigner> signer =
      common::weights::SignerFromConfig(cfg);
  if (signer) {
    common::weights::WriteFileAtomically(
        signer->SignFile(common::weights::SerializeBundle(checkpoint)), path);
  } else {
    common::weights::WriteBundleFile(checkpoint, path);
  }
}

std::string FormatScore(const EvalScore& s) {
  return fmt::format("{}\n{},{},{:.4f},{:.4f},{:.4f},{:.6g},{}\n", kBestScoreHeader, s.updates,
                     s.env_steps ? std::to_string(*s.env_steps) : "", s.success_rate,
                     s.collision_rate, s.timeout_rate, s.mean_return,
                     s.success_se ? fmt::format("{:.4f}", *s.success_se) : "");
}

// The score in best.csv's text; throws std::invalid_argument when it is not one.
EvalScore ParseScore(const std::string& text) {
  std::istringstream in(text);
  std::string header, row;
  if (!std::getline(in, header) || header != kBestScoreHeader || !std::getline(in, row)) {
    throw std::invalid_argument(fmt::format("not \"{}\" and one row", kBestScoreHeader));
  }
  std::vector<std::string> f;
  std::istringstream fields(row);
  for (std::string field; std::getline(fields, field, ',');) f.push_back(field);
  if (!row.empty() && row.back() == ',') f.emplace_back();
  if (f.size() != 7) throw std::invalid_argument("row \"" + row + "\": not 7 fields");
  EvalScore s;
  s.updates = std::stoull(f[0]);
  if (!f[1].empty()) s.env_steps = std::stoull(f[1]);
  s.success_rate = std::stod(f[2]);
  s.collision_rate = std::stod(f[3]);
  s.timeout_rate = std::stod(f[4]);
  s.mean_return = std::stod(f[5]);
  if (!f[6].empty()) s.success_se = std::stod(f[6]);
  return s;
}

}  // namespace

bundle::TensorBundle MakeCheckpoint(const config::Config& cfg, const Td3& td3,
                                    const CheckpointCounters& counters) {
  std::vector<bundle::Entry> entries;
  entries.push_back(common::weights::ModuleEntry("actor", *td3.actor()));
  entries.push_back(common::weights::ModuleEntry("critic1", *td3.critic(0)));
  entries.push_back(common::weights::ModuleEntry("critic2", *td3.critic(1)));
  entries.push_back(common::weights::ModuleEntry("target_actor", *td3.target_actor()));
  entries.push_back(common::weights::ModuleEntry("target_critic1", *td3.target_critic(0)));
  entries.push_back(common::weights::ModuleEntry("target_critic2", *td3.target_critic(1)));
  entries.push_back(common::weights::AdamEntry("actor_adam", td3.actor_optimizer()));
  entries.push_back(common::weights::AdamEntry("critic_adam", td3.critic_optimizer()));
  entries.push_back(CountersEntry(counters));
  return common::weights::MakeBundle(ArchitectureIdOf(cfg), ArchitectureHashOf(td3),
                                     counters.policy_version, std::move(entries));
}

CheckpointCounters RestoreCheckpoint(const config::Config& cfg,
                                     const bundle::TensorBundle& checkpoint, Td3* td3) {
  common::weights::VerifyChecksum(checkpoint);
  const CheckpointCounters counters = ReadCounters(checkpoint);
  common::weights::BundleTargets targets;
  targets.architecture_id = ArchitectureIdOf(cfg);
  targets.architecture_hash = ArchitectureHashOf(*td3);
  targets.modules = {{"actor", td3->actor().get()},
                     {"critic1", td3->critic(0).get()},
                     {"critic2", td3->critic(1).get()},
                     {"target_actor", td3->target_actor().get()},
                     {"target_critic1", td3->target_critic(0).get()},
                     {"target_critic2", td3->target_critic(1).get()}};
  targets.optimizers = {{"actor_adam", &td3->actor_optimizer()},
                        {"critic_adam", &td3->critic_optimizer()}};
  common::weights::RestoreBundle(checkpoint, targets);
  td3->RestoreCounters(counters.td3_updates, counters.td3_skipped);
  return counters;
}

bundle::TensorBundle ReadCheckpointFile(const config::Config& cfg, const std::string& path) {
  const std::unique_ptr<common::weights::WeightsVerifier> verifier =
      common::weights::VerifierFromConfig(cfg);
  return common::weights::ReadSignedBundleFile(path, verifier.get());
}

std::shared_ptr<common::nn::PolicyActor> LoadCheckpointActor(const config::Config& cfg,
                                                             const std::string& path,
                                                             CheckpointCounters* counters) {
  Td3 td3(
      cfg.td3(), [&cfg] { return std::make_shared<common::nn::PolicyActor>(cfg); },
      [&cfg] { return std::make_shared<common::nn::PolicyCritic>(cfg); }, torch::kCPU);
  const bundle::TensorBundle checkpoint = ReadCheckpointFile(cfg, path);  // errors name the path
  try {
    const CheckpointCounters c = RestoreCheckpoint(cfg, checkpoint, &td3);
    if (counters != nullptr) *counters = c;
  } catch (const common::weights::BundleError& e) {
    throw common::weights::BundleError(fmt::format("\"{}\": {}", path, e.what()));
  }
  return std::dynamic_pointer_cast<common::nn::PolicyActor>(td3.actor());
}

CheckpointStore::CheckpointStore(std::string dir, std::size_t keep)
    : dir_(std::move(dir)), keep_(std::max<std::size_t>(keep, 1)) {}

std::string CheckpointStore::Save(const config::Config& cfg, const Td3& td3,
                                  const CheckpointCounters& counters) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec)
    throw common::weights::BundleError(fmt::format("{}: cannot create: {}", dir_, ec.message()));
  const std::string path =
      (fs::path(dir_) / fmt::format("{}{:012d}{}", kPrefix, counters.updates, kSuffix)).string();
  WriteCheckpointFile(cfg, MakeCheckpoint(cfg, td3, counters), path);
  const std::vector<std::string> files = List();
  for (std::size_t i = keep_; i < files.size(); ++i) fs::remove(files[i], ec);
  return path;
}

std::string CheckpointStore::SaveBest(const config::Config& cfg,
                                      const bundle::TensorBundle& checkpoint,
                                      const EvalScore& score) const {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec)
    throw common::weights::BundleError(fmt::format("{}: cannot create: {}", dir_, ec.message()));
  const std::string path = best_path();
  WriteCheckpointFile(cfg, checkpoint, path);
  common::weights::WriteFileAtomically(FormatScore(score),
                                       (fs::path(dir_) / kBestScoreFile).string());
  return path;
}

std::optional<EvalScore> CheckpointStore::LoadBest(const config::Config& cfg,
                                                   std::vector<std::string>* warnings) const {
  const std::string score_path = (fs::path(dir_) / kBestScoreFile).string();
  const bool has_bundle = fs::exists(best_path()), has_score = fs::exists(score_path);
  if (!has_bundle && !has_score) return std::nullopt;
  const auto warn = [&](const std::string& why) {
    if (warnings != nullptr) {
      warnings->push_back(
          fmt::format("best checkpoint {} not taken up ({}): the next evaluation replaces it",
                      best_path(), why));
    }
    return std::nullopt;
  };
  if (!has_bundle) return warn(score_path + " without the bundle");
  if (!has_score) return warn("no " + score_path);
  EvalScore score;
  try {
    score = ParseScore(common::ReadTextFile(score_path));
  } catch (const std::exception& e) {
    return warn(fmt::format("{}: {}", score_path, e.what()));
  }
  uint64_t updates = 0;
  try {
    updates = ReadCounters(ReadCheckpointFile(cfg, best_path())).updates;
  } catch (const common::weights::BundleError& e) {
    return warn(e.what());
  }
  if (updates != score.updates) {
    return warn(fmt::format("{} scores {} updates, the bundle holds {}", score_path, score.updates,
                            updates));
  }
  return score;
}

std::string CheckpointStore::best_path() const {
  return (fs::path(dir_) / common::kBestCheckpointFile).string();
}

std::vector<std::string> CheckpointStore::List() const {
  std::vector<std::pair<uint64_t, std::string>> found;
  std::error_code ec;
  for (fs::directory_iterator it(dir_, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file()) continue;
    const std::optional<uint64_t> updates = UpdatesOf(it->path().filename().string());
    if (updates) found.emplace_back(*updates, it->path().string());
  }
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a > b; });
  std::vector<std::string> out;
  for (auto& [updates, path] : found) out.push_back(std::move(path));
  return out;
}

std::optional<CheckpointCounters> CheckpointStore::LoadNewest(
    const config::Config& cfg, Td3* td3, std::vector<std::string>* warnings) const {
  const std::vector<std::string> files = List();
  if (files.empty()) return std::nullopt;
  std::string errors;
  for (const std::string& path : files) {
    try {
      return RestoreCheckpoint(cfg, ReadCheckpointFile(cfg, path), td3);
    } catch (const common::weights::BundleError& e) {
      const std::string line = fmt::format("checkpoint {} not loaded: {}", path, e.what());
      if (warnings != nullptr) warnings->push_back(line);
      errors += (errors.empty() ? "" : "; ") + line;
    }
  }
  throw common::weights::BundleError("no checkpoint in " + dir_ + " loads: " + errors);
}

}  // namespace socnav::learner
