#include "common/weights/tensor_bundle.h"

#include <c10/util/string_utils.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <torch/torch.h>
#include <unistd.h>
#include <zlib.h>

#include <array>
#include <cerrno>
#include <climits>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <new>
#include <tuple>

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "tensor bundles store raw little-endian bytes; add byte swapping for this host");

namespace socnav::common::weights {
namespace {

using bundle::DType;
using bundle::Entry;
using bundle::TensorBundle;

// The dtypes a bundle can hold, with their LibTorch types and names for messages.
struct DTypeInfo {
  DType dtype;
  c10::ScalarType scalar_type;
  const char* name;
};
constexpr DTypeInfo kDTypes[] = {
    {bundle::DTYPE_FLOAT32, c10::ScalarType::Float, "float32"},
    {bundle::DTYPE_FLOAT64, c10::ScalarType::Double, "float64"},
    {bundle::DTYPE_INT64, c10::ScalarType::Long, "int64"},
    {bundle::DTYPE_INT32, c10::ScalarType::Int, "int32"},
    {bundle::DTYPE_UINT8, c10::ScalarType::Byte, "uint8"},
    {bundle::DTYPE_BOOL, c10::ScalarType::Bool, "bool"},
    {bundle::DTYPE_INT8, c10::ScalarType::Char, "int8"},
    {bundle::DTYPE_INT16, c10::ScalarType::Short, "int16"},
    {bundle::DTYPE_FLOAT16, c10::ScalarType::Half, "float16"},
    {bundle::DTYPE_BFLOAT16, c10::ScalarType::BFloat16, "bfloat16"},
};

DType ToDType(c10::ScalarType scalar_type, const std::string& tensor_name) {
  for (const DTypeInfo& info : kDTypes) {
    if (info.scalar_type == scalar_type) return info.dtype;
  }
  throw BundleError(fmt::format("tensor \"{}\": dtype {} cannot be stored in a bundle", tensor_name,
                                c10::toString(scalar_type)));
}

std::string DTypeName(DType dtype) {
  for (const DTypeInfo& info : kDTypes) {
    if (info.dtype == dtype) return info.name;
  }
  return fmt::format("unknown({})", static_cast<int>(dtype));
}

std::string KindName(Entry::Kind kind) {
  switch (kind) {
    case Entry::KIND_MODULE:
      return "a module";
    case Entry::KIND_ADAM:
      return "an Adam optimizer";
    default:
      return fmt::format("unknown kind {}", static_cast<int>(kind));
  }
}

template <typename Dims>
std::string ShapeString(const Dims& dims) {
  std::string out = "[";
  for (auto it = dims.begin(); it != dims.end(); ++it) {
    if (it != dims.begin()) out += ",";
    out += std::to_string(*it);
  }
  return out + "]";
}

// One defined parameter or buffer of a module, by its dotted name.
struct NamedTensor {
  std::string name;
  torch::Tensor tensor;
  bool is_buffer;
};

// A module's defined parameters, then its defined buffers, recursively.
std::vector<NamedTensor> ModuleTensors(const torch::nn::Module& module) {
  std::vector<NamedTensor> out;
  for (const auto& item : module.named_parameters(/*recurse=*/true)) {
    if (item.value().defined()) out.push_back({item.key(), item.value(), false});
  }
  for (const auto& item : module.named_buffers(/*recurse=*/true)) {
    if (item.value().defined()) out.push_back({item.key(), item.value(), true});
  }
  return out;
}

bundle::Tensor ToProto(const std::string& name, const torch::Tensor& tensor) {
  bundle::Tensor out;
  out.set_name(name);
  out.set_dtype(ToDType(tensor.scalar_type(), name));
  for (int64_t d : tensor.sizes()) out.add_shape(d);
  const torch::Tensor cpu = tensor.detach().to(torch::kCPU).contiguous();
  if (cpu.nbytes() > 0) out.set_data(static_cast<const char*>(cpu.data_ptr()), cpu.nbytes());
  return out;
}

// What one tensor of an entry must be.
struct Expected {
  std::string name;
  c10::ScalarType scalar_type;
  std::vector<int64_t> shape;
};

// Checks that `entry` holds exactly the `expected` tensors and returns them as CPU tensors in
// the same order.
std::vector<torch::Tensor> StageEntry(const Entry& entry, const std::vector<Expected>& expected) {
  const std::string where = fmt::format("entry \"{}\"", entry.name());
  std::map<std::string, const bundle::Tensor*> by_name;
  for (const bundle::Tensor& t : entry.tensors()) {
    if (!by_name.emplace(t.name(), &t).second) {
      throw BundleError(fmt::format("{}: tensor \"{}\" appears twice", where, t.name()));
    }
  }
  std::vector<torch::Tensor> staged;
  staged.reserve(expected.size());
  for (const Expected& e : expected) {
    const auto found = by_name.find(e.name);
    if (found == by_name.end()) {
      throw BundleError(fmt::format("{}: tensor \"{}\" missing", where, e.name));
    }
    const bundle::Tensor& t = *found->second;
    const DType want_dtype = ToDType(e.scalar_type, e.name);
    if (t.dtype() != want_dtype) {
      throw BundleError(fmt::format("{}: tensor \"{}\": dtype {} expected {}", where, e.name,
                                    DTypeName(t.dtype()), DTypeName(want_dtype)));
    }
    if (!std::equal(t.shape().begin(), t.shape().end(), e.shape.begin(), e.shape.end())) {
      throw BundleError(fmt::format("{}: tensor \"{}\": shape {} expected {}", where, e.name,
                                    ShapeString(t.shape()), ShapeString(e.shape)));
    }
    torch::Tensor cpu = torch::empty(e.shape, torch::dtype(e.scalar_type));
    if (t.data().size() != cpu.nbytes()) {
      throw BundleError(fmt::format("{}: tensor \"{}\": {} bytes of data, {} {} needs {}", where,
                                    e.name, t.data().size(), DTypeName(want_dtype),
                                    ShapeString(e.shape), cpu.nbytes()));
    }
    if (cpu.nbytes() > 0) std::memcpy(cpu.data_ptr(), t.data().data(), cpu.nbytes());
    staged.push_back(std::move(cpu));
    by_name.erase(found);
  }
  if (!by_name.empty()) {
    throw BundleError(fmt::format("{}: unknown tensor \"{}\"", where, by_name.begin()->first));
  }
  return staged;
}

// The only entry of `bundle` named `name`, which must be of `kind`.
const Entry& FindEntry(const TensorBundle& bundle, const std::string& name, Entry::Kind kind) {
  const Entry* found = nullptr;
  std::string names;
  for (const Entry& entry : bundle.entries()) {
    names += fmt::format("{}\"{}\"", names.empty() ? "" : ", ", entry.name());
    if (entry.name() != name) continue;
    if (found != nullptr) throw BundleError(fmt::format("entry \"{}\" appears twice", name));
    found = &entry;
  }
  if (found == nullptr) {
    throw BundleError(fmt::format("entry \"{}\" missing (the bundle has {})", name,
                                  names.empty() ? "no entries" : names));
  }
  if (found->kind() != kind) {
    throw BundleError(fmt::format("entry \"{}\": holds {}, expected {}", name,
                                  KindName(found->kind()), KindName(kind)));
  }
  return *found;
}

// Names of the Adam options stored per parameter group, in order.
constexpr const char* kAdamOptions[] = {"lr", "beta1", "beta2", "eps", "weight_decay"};

std::string GroupPrefix(size_t group) { return fmt::format("group.{}.", group); }
std::string ParamPrefix(size_t group, size_t param) {
  return fmt::format("group.{}.param.{}.", group, param);
}

std::vector<double> AdamOptionValues(const torch::optim::AdamOptions& options) {
  return {options.lr(), std::get<0>(options.betas()), std::get<1>(options.betas()), options.eps(),
          options.weight_decay()};
}

// The tensors an Adam entry holds for `optimizer`, in the order AdamEntry writes them.
std::vector<Expected> AdamExpected(const torch::optim::Adam& optimizer) {
  std::vector<Expected> out;
  const auto& groups = optimizer.param_groups();
  for (size_t g = 0; g < groups.size(); ++g) {
    for (const char* option : kAdamOptions) {
      out.push_back({GroupPrefix(g) + option, c10::ScalarType::Double, {}});
    }
    const bool amsgrad =
        static_cast<const torch::optim::AdamOptions&>(groups[g].options()).amsgrad();
    const auto& params = groups[g].params();
    for (size_t i = 0; i < params.size(); ++i) {
      const std::string prefix = ParamPrefix(g, i);
      const std::vector<int64_t> shape = params[i].sizes().vec();
      out.push_back({prefix + "step", c10::ScalarType::Long, {}});
      out.push_back({prefix + "exp_avg", params[i].scalar_type(), shape});
      out.push_back({prefix + "exp_avg_sq", params[i].scalar_type(), shape});
      if (amsgrad) out.push_back({prefix + "max_exp_avg_sq", params[i].scalar_type(), shape});
    }
  }
  return out;
}

std::string StateKey(const torch::Tensor& param) {
  return c10::guts::to_string(param.unsafeGetTensorImpl());
}

std::array<unsigned char, 8> LittleEndian(uint64_t value) {
  std::array<unsigned char, 8> le;
  for (size_t i = 0; i < le.size(); ++i) le[i] = static_cast<unsigned char>(value >> (8 * i));
  return le;
}

// Feeds a canonical, length-prefixed byte stream into zlib's CRC-32.
class Crc32 {
 public:
  void Bytes(const void* data, size_t size) {
    if (size > 0) crc_ = crc32_z(crc_, static_cast<const Bytef*>(data), size);
  }
  void U64(uint64_t value) {
    const std::array<unsigned char, 8> le = LittleEndian(value);
    Bytes(le.data(), le.size());
  }
  void String(const std::string& s) {
    U64(s.size());
    Bytes(s.data(), s.size());
  }
  uint32_t value() const { return static_cast<uint32_t>(crc_); }

 private:
  uLong crc_ = crc32_z(0L, Z_NULL, 0);
};

std::string ErrnoMessage(const std::string& what, const std::string& path) {
  return fmt::format("{} \"{}\": {}", what, path, std::strerror(errno));
}

}  // namespace

// The stream, every integer as 8 little-endian bytes: per tensor (parameters, then buffers)
// kind (1 parameter, 2 buffer), name length, name, bundle DType number, rank, each dimension;
// then the tensor count. The test pins one value so that the stream cannot drift unnoticed.
uint64_t ArchitectureHash(const torch::nn::Module& module) {
  uint64_t hash = 14695981039346656037ull;  // FNV-1a 64 offset basis
  const auto mix = [&hash](const void* data, size_t size) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < size; ++i) {
      hash ^= bytes[i];
      hash *= 1099511628211ull;  // FNV-1a 64 prime
    }
  };
  const auto mix_u64 = [&mix](uint64_t value) {
    const std::array<unsigned char, 8> le = LittleEndian(value);
    mix(le.data(), le.size());
  };
  const std::vector<NamedTensor> tensors = ModuleTensors(module);
  for (const NamedTensor& t : tensors) {
    mix_u64(t.is_buffer ? 2 : 1);
    mix_u64(t.name.size());
    mix(t.name.data(), t.name.size());
    mix_u64(static_cast<uint64_t>(ToDType(t.tensor.scalar_type(), t.name)));
    mix_u64(static_cast<uint64_t>(t.tensor.dim()));
    for (int64_t d : t.tensor.sizes()) mix_u64(static_cast<uint64_t>(d));
  }
  mix_u64(tensors.size());
  return hash;
}

bundle::Entry ModuleEntry(const std::string& name, const torch::nn::Module& module) {
  Entry entry;
  entry.set_name(name);
  entry.set_kind(Entry::KIND_MODULE);
  for (const NamedTensor& t : ModuleTensors(module))
    *entry.add_tensors() = ToProto(t.name, t.tensor);
  return entry;
}

bundle::Entry AdamEntry(const std::string& name, const torch::optim::Adam& optimizer) {
  Entry entry;
  entry.set_name(name);
  entry.set_kind(Entry::KIND_ADAM);
  const torch::optim::AdamParamState fresh;  // what Adam creates for a parameter on first step
  const auto& groups = optimizer.param_groups();
  for (size_t g = 0; g < groups.size(); ++g) {
    const auto& options = static_cast<const torch::optim::AdamOptions&>(groups[g].options());
    const std::vector<double> values = AdamOptionValues(options);
    for (size_t k = 0; k < values.size(); ++k) {
      *entry.add_tensors() = ToProto(GroupPrefix(g) + kAdamOptions[k],
                                     torch::tensor(values[k], torch::dtype(torch::kFloat64)));
    }
    const auto& params = groups[g].params();
    for (size_t i = 0; i < params.size(); ++i) {
      const std::string prefix = ParamPrefix(g, i);
      const auto found = optimizer.state().find(StateKey(params[i]));
      const torch::optim::AdamParamState& state =
          found == optimizer.state().end()
              ? fresh
              : static_cast<const torch::optim::AdamParamState&>(*found->second);
      const auto or_zeros = [&](const torch::Tensor& t) {
        return t.defined() ? t : torch::zeros_like(params[i]);
      };
      *entry.add_tensors() =
          ToProto(prefix + "step", torch::tensor(state.step(), torch::dtype(torch::kInt64)));
      *entry.add_tensors() = ToProto(prefix + "exp_avg", or_zeros(state.exp_avg()));
      *entry.add_tensors() = ToProto(prefix + "exp_avg_sq", or_zeros(state.exp_avg_sq()));
      if (options.amsgrad()) {
        *entry.add_tensors() = ToProto(prefix + "max_exp_avg_sq", or_zeros(state.max_exp_avg_sq()));
      }
    }
  }
  return entry;
}

bundle::TensorBundle MakeBundle(const std::string& architecture_id, uint64_t architecture_hash,
                                uint64_t version, std::vector<bundle::Entry> entries) {
  TensorBundle bundle;
  bundle.set_architecture_id(architecture_id);
  bundle.set_architecture_hash(architecture_hash);
  bundle.set_version(version);
  for (Entry& entry : entries) *bundle.add_entries() = std::move(entry);
  SealBundle(&bundle);
  return bundle;
}

// The stream, every integer as 8 little-endian bytes and every string/bytes field length first:
// architecture id, hash, version, entry count; per entry name, kind, tensor count; per tensor
// name, DType number, rank, each dimension, data.
uint32_t BundleChecksum(const bundle::TensorBundle& bundle) {
  Crc32 crc;
  crc.String(bundle.architecture_id());
  crc.U64(bundle.architecture_hash());
  crc.U64(bundle.version());
  crc.U64(static_cast<uint64_t>(bundle.entries_size()));
  for (const Entry& entry : bundle.entries()) {
    crc.String(entry.name());
    crc.U64(static_cast<uint64_t>(entry.kind()));
    crc.U64(static_cast<uint64_t>(entry.tensors_size()));
    for (const bundle::Tensor& t : entry.tensors()) {
      crc.String(t.name());
      crc.U64(static_cast<uint64_t>(t.dtype()));
      crc.U64(static_cast<uint64_t>(t.shape_size()));
      for (int64_t d : t.shape()) crc.U64(static_cast<uint64_t>(d));
      crc.String(t.data());
    }
  }
  return crc.value();
}

void SealBundle(bundle::TensorBundle* bundle) { bundle->set_checksum(BundleChecksum(*bundle)); }

void VerifyChecksum(const bundle::TensorBundle& bundle) {
  const uint32_t computed = BundleChecksum(bundle);
  if (!bundle.has_checksum() || bundle.checksum() != computed) {
    throw BundleError(fmt::format(
        "checksum mismatch (stored {}, computed {:#010x})",
        bundle.has_checksum() ? fmt::format("{:#010x}", bundle.checksum()) : std::string("none"),
        computed));
  }
}

std::string SerializeBundle(const bundle::TensorBundle& bundle) {
  if (bundle.ByteSizeLong() > static_cast<size_t>(INT_MAX)) {
    throw BundleError(
        fmt::format("bundle of {} bytes is over protobuf's 2 GiB limit", bundle.ByteSizeLong()));
  }
  return bundle.SerializeAsString();
}

bundle::TensorBundle ParseBundle(const std::string& bytes) {
  TensorBundle bundle;
  if (!bundle.ParseFromString(bytes) || !bundle.has_checksum()) {
    throw BundleError(fmt::format("truncated or not a TensorBundle ({} bytes)", bytes.size()));
  }
  VerifyChecksum(bundle);
  return bundle;
}

void WriteBundleFile(const bundle::TensorBundle& bundle, const std::string& path) {
  WriteFileAtomically(SerializeBundle(bundle), path);
}

void WriteFileAtomically(const std::string& bytes, const std::string& path) {
  std::string temp = path + ".tmp.XXXXXX";
  const int fd = mkstemp(temp.data());
  if (fd < 0) throw BundleError(ErrnoMessage("cannot create a temp file for", path));
  const auto fail = [&](const std::string& what) {
    const std::string message = ErrnoMessage(what, temp);
    if (fd >= 0) close(fd);
    unlink(temp.c_str());
    throw BundleError(message);
  };
  size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) fail("cannot write");
    written += static_cast<size_t>(n);
  }
  if (fsync(fd) != 0) fail("cannot fsync");
  if (close(fd) != 0) {
    const std::string message = ErrnoMessage("cannot close", temp);
    unlink(temp.c_str());
    throw BundleError(message);
  }
  if (rename(temp.c_str(), path.c_str()) != 0) {
    const std::string message = ErrnoMessage("cannot rename " + temp + " to", path);
    unlink(temp.c_str());
    throw BundleError(message);
  }
  std::string folder = std::filesystem::path(path).parent_path().string();
  if (folder.empty()) folder = ".";
  const int dir_fd = open(folder.c_str(), O_RDONLY | O_DIRECTORY);
  if (dir_fd < 0) throw BundleError(ErrnoMessage("cannot open folder", folder));
  const int synced = fsync(dir_fd);
  close(dir_fd);
  if (synced != 0) throw BundleError(ErrnoMessage("cannot fsync folder", folder));
}

std::string ReadFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw BundleError(ErrnoMessage("cannot open", path));
  in.seekg(0, std::ios::end);
  const auto size = static_cast<uint64_t>(in.tellg());
  if (size > kMaxBundleFileBytes) {
    throw BundleError(fmt::format("\"{}\": {} bytes is more than any bundle ({} at most)", path,
                                  size, kMaxBundleFileBytes));
  }
  std::string bytes;
  try {
    bytes.resize(static_cast<size_t>(size));
  } catch (const std::bad_alloc&) {
    throw BundleError(fmt::format("\"{}\": {} bytes do not fit in memory", path, size));
  }
  in.seekg(0, std::ios::beg);
  if (!in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()))) {
    throw BundleError(ErrnoMessage("cannot read", path));
  }
  return bytes;
}

bundle::TensorBundle ReadBundleFile(const std::string& path) {
  const std::string bytes = ReadFileBytes(path);
  try {
    return ParseBundle(bytes);
  } catch (const BundleError& e) {
    throw BundleError(fmt::format("\"{}\": {}", path, e.what()));
  }
}

void RestoreBundle(const bundle::TensorBundle& bundle, const BundleTargets& targets) {
  VerifyChecksum(bundle);
  if (bundle.architecture_id() != targets.architecture_id) {
    throw BundleError(fmt::format("architecture \"{}\" expected \"{}\"", bundle.architecture_id(),
                                  targets.architecture_id));
  }

  // Validate and stage everything on CPU first; nothing is touched until all of it fits.
  struct ModuleCopy {
    std::vector<torch::Tensor> destinations;
    std::vector<torch::Tensor> sources;
  };
  std::vector<ModuleCopy> module_copies;
  for (const auto& [entry_name, module] : targets.modules) {
    const Entry& entry = FindEntry(bundle, entry_name, Entry::KIND_MODULE);
    std::vector<Expected> expected;
    ModuleCopy copy;
    for (const NamedTensor& t : ModuleTensors(*module)) {
      expected.push_back({t.name, t.tensor.scalar_type(), t.tensor.sizes().vec()});
      copy.destinations.push_back(t.tensor);
    }
    copy.sources = StageEntry(entry, expected);
    module_copies.push_back(std::move(copy));
  }

  struct AdamRestore {
    torch::optim::Adam* optimizer;
    std::vector<std::vector<double>> options;  // per group, in kAdamOptions order
    std::vector<std::pair<std::string, std::unique_ptr<torch::optim::AdamParamState>>> states;
  };
  std::vector<AdamRestore> adam_restores;
  for (const auto& [entry_name, optimizer] : targets.optimizers) {
    const Entry& entry = FindEntry(bundle, entry_name, Entry::KIND_ADAM);
    const std::vector<torch::Tensor> staged = StageEntry(entry, AdamExpected(*optimizer));
    AdamRestore restore{optimizer, {}, {}};
    size_t next = 0;
    for (const auto& group : optimizer->param_groups()) {
      std::vector<double> values;
      for (size_t k = 0; k < std::size(kAdamOptions); ++k) {
        values.push_back(staged[next++].item<double>());
      }
      restore.options.push_back(std::move(values));
      const bool amsgrad = static_cast<const torch::optim::AdamOptions&>(group.options()).amsgrad();
      for (const torch::Tensor& param : group.params()) {
        auto state = std::make_unique<torch::optim::AdamParamState>();
        state->step(staged[next++].item<int64_t>());
        state->exp_avg(staged[next++].to(param.device()));
        state->exp_avg_sq(staged[next++].to(param.device()));
        if (amsgrad) state->max_exp_avg_sq(staged[next++].to(param.device()));
        restore.states.emplace_back(StateKey(param), std::move(state));
      }
    }
    adam_restores.push_back(std::move(restore));
  }

  if (bundle.architecture_hash() != targets.architecture_hash) {
    throw BundleError(fmt::format("architecture \"{}\": hash {:#018x} expected {:#018x}",
                                  bundle.architecture_id(), bundle.architecture_hash(),
                                  targets.architecture_hash));
  }

  torch::NoGradGuard no_grad;
  for (ModuleCopy& copy : module_copies) {
    for (size_t i = 0; i < copy.destinations.size(); ++i) {
      copy.destinations[i].copy_(copy.sources[i]);
    }
  }
  for (AdamRestore& restore : adam_restores) {
    auto& groups = restore.optimizer->param_groups();
    for (size_t g = 0; g < groups.size(); ++g) {
      auto& options = static_cast<torch::optim::AdamOptions&>(groups[g].options());
      const std::vector<double>& v = restore.options[g];
      options.lr(v[0]).betas(std::make_tuple(v[1], v[2])).eps(v[3]).weight_decay(v[4]);
    }
    for (auto& [key, state] : restore.states) restore.optimizer->state()[key] = std::move(state);
  }
}

}  // namespace socnav::common::weights
