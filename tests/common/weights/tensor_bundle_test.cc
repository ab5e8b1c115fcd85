#include "common/weights/tensor_bundle.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tests/support/scratch_dir.h"

namespace socnav::common::weights {
namespace {

using ::testing::HasSubstr;

// Conv3d → BatchNorm (running stats as buffers) → Linear → bias-free Linear, plus an empty buffer.
struct NetImpl : torch::nn::Module {
  explicit NetImpl(int64_t channels = 4)
      : conv(register_module("conv", torch::nn::Conv3d(torch::nn::Conv3dOptions(1, channels, 3)))),
        bn(register_module("bn", torch::nn::BatchNorm1d(channels))),
        fc(register_module("fc", torch::nn::Linear(channels, 2))),
        head(register_module("head",
                             torch::nn::Linear(torch::nn::LinearOptions(2, 3).bias(false)))) {
    register_buffer("empty", torch::zeros({0, 3}));
  }
  torch::Tensor forward(const torch::Tensor& x) {
    return head(torch::tanh(fc(bn(conv(x).flatten(1)))));
  }
  torch::nn::Conv3d conv;
  torch::nn::BatchNorm1d bn;
  torch::nn::Linear fc;
  torch::nn::Linear head;
};
TORCH_MODULE(Net);

Net MakeNet(uint64_t seed, int64_t channels = 4) {
  torch::manual_seed(seed);
  return Net(channels);
}

torch::Tensor Input(uint64_t seed) {
  torch::manual_seed(seed);
  return torch::rand({5, 1, 3, 3, 3});
}

// One Adam step on a fixed batch (training mode, so BatchNorm's running stats move too).
void TrainStep(Net& net, torch::optim::Adam& optimizer, uint64_t seed) {
  optimizer.zero_grad();
  net->forward(Input(seed).to(net->conv->weight.device())).pow(2).sum().backward();
  optimizer.step();
}

std::string Bytes(const torch::Tensor& t) {
  const torch::Tensor cpu = t.detach().to(torch::kCPU).contiguous();
  return std::string(static_cast<const char*>(cpu.data_ptr()), cpu.nbytes());
}

// Every parameter and buffer as raw bytes, by name.
std::vector<std::pair<std::string, std::string>> Snapshot(const torch::nn::Module& m) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& p : m.named_parameters()) {
    if (p.value().defined()) out.emplace_back(p.key(), Bytes(p.value()));
  }
  for (const auto& b : m.named_buffers()) {
    if (b.value().defined()) out.emplace_back(b.key(), Bytes(b.value()));
  }
  return out;
}

constexpr const char* kArch = "td3-3dcnn";

BundleTargets ActorTargets(Net& net) {
  BundleTargets targets;
  targets.architecture_id = kArch;
  targets.architecture_hash = ArchitectureHash(*net);
  targets.modules = {{"actor", net.get()}};
  return targets;
}

bundle::TensorBundle ActorBundle(const Net& net) {
  return MakeBundle(kArch, ArchitectureHash(*net), 3, {ModuleEntry("actor", *net)});
}

// The BundleError message RestoreBundle(ParseBundle(bytes)) throws into `target`, which must be
// left exactly as it was.
std::string RestoreError(const std::string& bytes, const BundleTargets& targets,
                         const torch::nn::Module& target) {
  const auto before = Snapshot(target);
  std::string message;
  try {
    RestoreBundle(ParseBundle(bytes), targets);
  } catch (const BundleError& e) {
    message = e.what();
  }
  EXPECT_EQ(Snapshot(target), before) << "partial load: " << message;
  return message;
}

TEST(Bundle, ModuleRoundTripIsBitExact) {
  Net source = MakeNet(1);
  torch::optim::Adam optimizer(source->parameters());
  for (int i = 0; i < 3; ++i) TrainStep(source, optimizer, 10 + i);
  Net target = MakeNet(2);
  ASSERT_NE(Snapshot(*target), Snapshot(*source));

  const bundle::TensorBundle parsed = ParseBundle(SerializeBundle(ActorBundle(source)));
  EXPECT_EQ(parsed.architecture_id(), kArch);
  EXPECT_EQ(parsed.version(), 3u);
  RestoreBundle(parsed, ActorTargets(target));

  EXPECT_EQ(Snapshot(*target), Snapshot(*source));
  EXPECT_EQ(target->bn->num_batches_tracked.item<int64_t>(), 3);
  EXPECT_EQ(target->bn->running_var.scalar_type(), torch::kFloat32);
}

TEST(Bundle, EntryHoldsEveryParameterAndBuffer) {
  const Net net = MakeNet(1);
  std::vector<std::string> names;
  const bundle::Entry entry = ModuleEntry("actor", *net);
  for (const auto& t : entry.tensors()) names.push_back(t.name());
  EXPECT_THAT(
      names, ::testing::ElementsAre("conv.weight", "conv.bias", "bn.weight", "bn.bias", "fc.weight",
                                    "fc.bias", "head.weight", "empty", "bn.running_mean",
                                    "bn.running_var", "bn.num_batches_tracked"));
}

TEST(Bundle, AdamStateContinuesIdentically) {
  Net a = MakeNet(1);
  torch::optim::Adam adam_a(a->parameters(),
                            torch::optim::AdamOptions(3e-3).betas({0.8, 0.99}).weight_decay(1e-4));
  for (int i = 0; i < 3; ++i) TrainStep(a, adam_a, 10 + i);
  const bundle::TensorBundle bundle = MakeBundle(
      kArch, ArchitectureHash(*a), 3, {ModuleEntry("actor", *a), AdamEntry("actor_adam", adam_a)});

  Net b = MakeNet(2);
  torch::optim::Adam adam_b(b->parameters(), torch::optim::AdamOptions(1.0));
  BundleTargets targets = ActorTargets(b);
  targets.optimizers = {{"actor_adam", &adam_b}};
  RestoreBundle(ParseBundle(SerializeBundle(bundle)), targets);

  const auto& options = static_cast<torch::optim::AdamOptions&>(adam_b.param_groups()[0].options());
  EXPECT_EQ(options.lr(), 3e-3);
  EXPECT_EQ(std::get<0>(options.betas()), 0.8);
  EXPECT_EQ(options.weight_decay(), 1e-4);
  for (int i = 0; i < 2; ++i) {
    TrainStep(a, adam_a, 20 + i);
    TrainStep(b, adam_b, 20 + i);
    EXPECT_EQ(Snapshot(*b), Snapshot(*a)) << "after step " << i;
  }
}

TEST(Bundle, FreshAdamIsTheZeroState) {
  Net a = MakeNet(1);
  Net b = MakeNet(1);
  torch::optim::Adam adam_a(a->parameters());
  torch::optim::Adam adam_b(b->parameters());
  BundleTargets targets = ActorTargets(b);
  targets.modules.clear();
  targets.optimizers = {{"adam", &adam_b}};
  RestoreBundle(MakeBundle(kArch, ArchitectureHash(*a), 0, {AdamEntry("adam", adam_a)}), targets);
  TrainStep(a, adam_a, 5);
  TrainStep(b, adam_b, 5);
  EXPECT_EQ(Snapshot(*b), Snapshot(*a));
}

TEST(Bundle, TruncatedBytesAreRejected) {
  Net target = MakeNet(2);
  const std::string bytes = SerializeBundle(ActorBundle(MakeNet(1)));
  for (size_t cut = 0; cut < bytes.size(); ++cut) {
    EXPECT_THAT(RestoreError(bytes.substr(0, cut), ActorTargets(target), *target),
                HasSubstr("truncated or not a TensorBundle"))
        << "cut at " << cut << " of " << bytes.size();
  }
}

TEST(Bundle, FlippedByteFailsTheChecksum) {
  Net source = MakeNet(1);
  Net target = MakeNet(2);
  std::string bytes = SerializeBundle(ActorBundle(source));
  const std::string weights = Bytes(source->conv->weight);
  const size_t at = bytes.find(weights);
  ASSERT_NE(at, std::string::npos);
  bytes[at + weights.size() / 2] ^= 0x10;
  EXPECT_THAT(RestoreError(bytes, ActorTargets(target), *target), HasSubstr("checksum mismatch"));
}

TEST(Bundle, WrongArchitectureIsRejected) {
  Net target = MakeNet(2);
  const Net source = MakeNet(1);
  BundleTargets targets = ActorTargets(target);

  const std::string other_hash =
      SerializeBundle(MakeBundle(kArch, 0x1234, 3, {ModuleEntry("actor", *source)}));
  EXPECT_THAT(RestoreError(other_hash, targets, *target),
              HasSubstr("architecture \"td3-3dcnn\": hash 0x0000000000001234 expected 0x"));

  targets.architecture_id = "td3-fdmca";
  EXPECT_EQ(RestoreError(SerializeBundle(ActorBundle(source)), targets, *target),
            "architecture \"td3-3dcnn\" expected \"td3-fdmca\"");
}

TEST(Bundle, ArchitectureHashIsStableAndShapeSensitive) {
  EXPECT_EQ(ArchitectureHash(*MakeNet(1)), ArchitectureHash(*MakeNet(2)));
  EXPECT_NE(ArchitectureHash(*MakeNet(1)), ArchitectureHash(*MakeNet(1, 8)));
  Net doubled = MakeNet(1);
  doubled->to(torch::kFloat64);
  EXPECT_NE(ArchitectureHash(*MakeNet(1)), ArchitectureHash(*doubled));
  // A golden value (recomputed by hand as FNV-1a 64 over the documented stream): changing the
  // hash breaks every stored checkpoint and every running robot's check.
  EXPECT_EQ(ArchitectureHash(*torch::nn::Linear(2, 3)), 0x4db7c80f9163315dull);
}

TEST(Bundle, WrongShapeIsRejected) {
  Net target = MakeNet(2);
  const bundle::TensorBundle wide =
      MakeBundle(kArch, ArchitectureHash(*target), 3, {ModuleEntry("actor", *MakeNet(1, 8))});
  EXPECT_EQ(RestoreError(SerializeBundle(wide), ActorTargets(target), *target),
            "entry \"actor\": tensor \"conv.weight\": shape [8,1,3,3,3] expected [4,1,3,3,3]");
}

TEST(Bundle, WrongDtypeIsRejected) {
  Net target = MakeNet(2);
  Net doubled = MakeNet(1);
  doubled->to(torch::kFloat64);
  const bundle::TensorBundle bundle =
      MakeBundle(kArch, ArchitectureHash(*target), 3, {ModuleEntry("actor", *doubled)});
  EXPECT_EQ(RestoreError(SerializeBundle(bundle), ActorTargets(target), *target),
            "entry \"actor\": tensor \"conv.weight\": dtype float64 expected float32");
}

TEST(Bundle, MissingAndExtraTensorsAreRejected) {
  Net target = MakeNet(2);
  bundle::TensorBundle missing = ActorBundle(MakeNet(1));
  auto* tensors = missing.mutable_entries(0)->mutable_tensors();
  tensors->erase(tensors->begin() + 5);  // fc.bias
  SealBundle(&missing);
  EXPECT_EQ(RestoreError(SerializeBundle(missing), ActorTargets(target), *target),
            "entry \"actor\": tensor \"fc.bias\" missing");

  bundle::TensorBundle extra = ActorBundle(MakeNet(1));
  bundle::Tensor* added = extra.mutable_entries(0)->add_tensors();
  *added = extra.entries(0).tensors(5);
  added->set_name("fc.extra");
  SealBundle(&extra);
  EXPECT_EQ(RestoreError(SerializeBundle(extra), ActorTargets(target), *target),
            "entry \"actor\": unknown tensor \"fc.extra\"");

  bundle::TensorBundle short_data = ActorBundle(MakeNet(1));
  short_data.mutable_entries(0)->mutable_tensors(5)->mutable_data()->pop_back();
  SealBundle(&short_data);
  EXPECT_EQ(RestoreError(SerializeBundle(short_data), ActorTargets(target), *target),
            "entry \"actor\": tensor \"fc.bias\": 7 bytes of data, float32 [2] needs 8");
}

TEST(Bundle, NothingLoadsWhenALaterEntryIsBad) {
  Net actor = MakeNet(2);
  Net critic = MakeNet(3);
  const bundle::TensorBundle bundle =
      MakeBundle(kArch, ArchitectureHash(*actor), 3,
                 {ModuleEntry("actor", *MakeNet(1)), ModuleEntry("critic", *MakeNet(1, 8))});
  BundleTargets targets = ActorTargets(actor);
  targets.modules.emplace_back("critic", critic.get());
  EXPECT_THAT(RestoreError(SerializeBundle(bundle), targets, *actor),
              HasSubstr("entry \"critic\": tensor \"conv.weight\": shape"));

  targets.modules = {{"actor", actor.get()}, {"critic2", critic.get()}};
  EXPECT_EQ(RestoreError(SerializeBundle(bundle), targets, *actor),
            "entry \"critic2\" missing (the bundle has \"actor\", \"critic\")");

  torch::optim::Adam adam(actor->parameters());
  targets.modules = {{"actor", actor.get()}};
  targets.optimizers = {{"critic", &adam}};
  EXPECT_EQ(RestoreError(SerializeBundle(bundle), targets, *actor),
            "entry \"critic\": holds a module, expected an Adam optimizer");
}

TEST(Bundle, EmptyData) {
  EXPECT_THROW(
      {
        try {
          ParseBundle("");
        } catch (const BundleError& e) {
          EXPECT_THAT(e.what(), HasSubstr("truncated or not a TensorBundle"));
          throw;
        }
      },
      BundleError);
  const bundle::TensorBundle empty = ParseBundle(SerializeBundle(MakeBundle("none", 0, 7, {})));
  EXPECT_EQ(empty.entries_size(), 0);
  EXPECT_EQ(empty.version(), 7u);
  // A module with no tensors at all.
  torch::nn::Module bare;
  BundleTargets targets{"none", ArchitectureHash(bare), {{"bare", &bare}}, {}};
  EXPECT_NO_THROW(RestoreBundle(
      MakeBundle("none", ArchitectureHash(bare), 1, {ModuleEntry("bare", bare)}), targets));
}

class BundleFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test_support::FreshDir("bundle",
                                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::vector<std::string> Files() const {
    std::vector<std::string> out;
    for (const auto& e : std::filesystem::directory_iterator(dir_)) {
      out.push_back(e.path().filename().string());
    }
    return out;
  }
  std::filesystem::path dir_;
};

TEST_F(BundleFile, AtomicSaveLeavesOnlyTheFile) {
  const std::string path = (dir_ / "ckpt.bundle").string();
  Net source = MakeNet(1);
  WriteBundleFile(ActorBundle(source), path);
  WriteBundleFile(ActorBundle(source), path);  // replacing works too
  EXPECT_THAT(Files(), ::testing::ElementsAre("ckpt.bundle"));
  Net target = MakeNet(2);
  RestoreBundle(ReadBundleFile(path), ActorTargets(target));
  EXPECT_EQ(Snapshot(*target), Snapshot(*source));
}

TEST_F(BundleFile, CorruptFileIsRejected) {
  const std::string path = (dir_ / "ckpt.bundle").string();
  Net source = MakeNet(1);
  WriteBundleFile(ActorBundle(source), path);
  std::string bytes = SerializeBundle(ActorBundle(source));
  const std::string weights = Bytes(source->fc->weight);
  bytes[bytes.find(weights) + 1] ^= 0x01;
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  try {
    ReadBundleFile(path);
    ADD_FAILURE() << "corrupt file accepted";
  } catch (const BundleError& e) {
    EXPECT_THAT(e.what(), HasSubstr("\"" + path + "\": checksum mismatch"));
  }
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes.substr(0, bytes.size() / 3);
  EXPECT_THROW(ReadBundleFile(path), BundleError);
  try {
    ReadBundleFile((dir_ / "absent.bundle").string());
    ADD_FAILURE() << "missing file accepted";
  } catch (const BundleError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot open"));
  }
}

TEST_F(BundleFile, UnwritableFolderIsAnError) {
  EXPECT_THROW(WriteBundleFile(ActorBundle(MakeNet(1)), (dir_ / "no" / "such.bundle").string()),
               BundleError);
  EXPECT_TRUE(Files().empty());
}

}  // namespace
}  // namespace socnav::common::weights
