#include "common/weights/weights_signature.h"

#include <fmt/format.h>
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>

#include <array>
#include <filesystem>
#include <stdexcept>

#include "common/weights/tensor_bundle.h"

namespace socnav::common::weights {
namespace {

constexpr std::string_view kWeightsContext = "socnav-policy-weights-v1";
constexpr std::string_view kFileContext = "socnav-signed-file-v1";

// OpenSSL's most recent error as text.
std::string OpenSslError() {
  const unsigned long code = ERR_get_error();
  if (code == 0) return "no OpenSSL error";
  std::array<char, 256> text{};
  ERR_error_string_n(code, text.data(), text.size());
  return text.data();
}

struct PkeyDeleter {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
using Pkey = std::unique_ptr<EVP_PKEY, PkeyDeleter>;

// Reads an Ed25519 key from `path` with `read` (private or public PEM reader).
template <typename ReadFn>
Pkey ReadKey(const std::string& path, const char* what, ReadFn read) {
  std::unique_ptr<BIO, decltype(&BIO_free)> bio(BIO_new_file(path.c_str(), "r"), &BIO_free);
  if (!bio) throw BundleError(fmt::format("cannot open the {} {}", what, path));
  Pkey key(read(bio.get()));
  if (!key) {
    throw BundleError(fmt::format("{} is not a PEM {}: {}", path, what, OpenSslError()));
  }
  if (EVP_PKEY_id(key.get()) != EVP_PKEY_ED25519) {
    throw BundleError(fmt::format("{} is not an Ed25519 {}", path, what));
  }
  return key;
}

void PutU64(std::string* out, uint64_t v) {
  for (int i = 0; i < 8; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

// What is signed: the context, version, architecture hash, size and SHA-512 of the bundle.
std::string Manifest(std::string_view context, uint64_t version, uint64_t architecture_hash,
                     std::string_view bundle) {
  std::array<unsigned char, 64> digest{};
  unsigned int length = 0;
  if (EVP_Digest(bundle.data(), bundle.size(), digest.data(), &length, EVP_sha512(), nullptr) !=
      1) {
    throw BundleError("SHA-512 of the weights failed: " + OpenSslError());
  }
  std::string out(context);
  PutU64(&out, version);
  PutU64(&out, architecture_hash);
  PutU64(&out, bundle.size());
  out.append(reinterpret_cast<const char*>(digest.data()), length);
  return out;
}

struct MdCtxDeleter {
  void operator()(EVP_MD_CTX* c) const { EVP_MD_CTX_free(c); }
};
using MdCtx = std::unique_ptr<EVP_MD_CTX, MdCtxDeleter>;

// <key directory>/<file> as an absolute path, or "" when the config names no key directory.
std::string KeyFile(const config::Config& cfg, const char* file) {
  const std::string dir = WeightsKeyDirectory(cfg);
  if (dir.empty()) return "";
  return std::filesystem::absolute(std::filesystem::path(dir) / file).string();
}

}  // namespace

struct WeightsSigner::Key {
  Pkey pkey;
};
struct WeightsVerifier::Key {
  Pkey pkey;
};

WeightsSigner::WeightsSigner(const std::string& pem_path)
    : key_(std::make_unique<Key>(Key{ReadKey(pem_path, "weights signing key", [](BIO* b) {
        return PEM_read_bio_PrivateKey(b, nullptr, nullptr, nullptr);
      })})) {}

WeightsSigner::~WeightsSigner() = default;

std::string WeightsSigner::Sign(uint64_t version, uint64_t architecture_hash,
                                std::string_view bundle) const {
  return Seal(Manifest(kWeightsContext, version, architecture_hash, bundle), bundle);
}

std::string WeightsSigner::SignFile(std::string_view bytes) const {
  return Seal(Manifest(kFileContext, 0, 0, bytes), bytes);
}

std::string WeightsSigner::Seal(const std::string& manifest, std::string_view bundle) const {
  MdCtx ctx(EVP_MD_CTX_new());
  std::array<unsigned char, kSignatureBytes> signature{};
  std::size_t length = signature.size();
  if (!ctx || EVP_DigestSignInit(ctx.get(), nullptr, nullptr, nullptr, key_->pkey.get()) != 1 ||
      EVP_DigestSign(ctx.get(), signature.data(), &length,
                     reinterpret_cast<const unsigned char*>(manifest.data()),
                     manifest.size()) != 1 ||
      length != kSignatureBytes) {
    throw BundleError("signing failed: " + OpenSslError());
  }
  std::string out(kSignedMagic);
  out.append(reinterpret_cast<const char*>(signature.data()), signature.size());
  out.append(bundle);
  return out;
}

WeightsVerifier::WeightsVerifier(const std::string& pem_path)
    : key_(std::make_unique<Key>(
          Key{ReadKey(pem_path, "weights public key",
                      [](BIO* b) { return PEM_read_bio_PUBKEY(b, nullptr, nullptr, nullptr); })})),
      path_(pem_path) {}

WeightsVerifier::~WeightsVerifier() = default;

std::string_view WeightsVerifier::Open(std::string_view blob, uint64_t version,
                                       uint64_t architecture_hash) const {
  const std::string_view bundle = Payload(blob, "unsigned weights");
  if (!Verifies(blob, Manifest(kWeightsContext, version, architecture_hash, bundle))) {
    throw BundleError(fmt::format(
        "bad signature: version {} was not signed by the key in {} (or was changed since)", version,
        path_));
  }
  return bundle;
}

std::string_view WeightsVerifier::OpenFile(std::string_view blob, const std::string& path) const {
  const std::string_view bytes = Payload(blob, "\"" + path + "\" is not signed");
  if (!Verifies(blob, Manifest(kFileContext, 0, 0, bytes))) {
    throw BundleError(fmt::format(
        "\"{}\": bad signature: not signed by the key in {} (or changed since)", path, path_));
  }
  return bytes;
}

std::string_view WeightsVerifier::Payload(std::string_view blob, const std::string& what) const {
  const std::size_t header = kSignedMagic.size() + kSignatureBytes;
  if (blob.size() < header || blob.substr(0, kSignedMagic.size()) != kSignedMagic) {
    throw BundleError(fmt::format("{}: only what the key in {} signed is accepted", what, path_));
  }
  return blob.substr(header);
}

bool WeightsVerifier::Verifies(std::string_view blob, const std::string& manifest) const {
  MdCtx ctx(EVP_MD_CTX_new());
  const auto* signature = reinterpret_cast<const unsigned char*>(blob.data() + kSignedMagic.size());
  const bool ok =
      ctx && EVP_DigestVerifyInit(ctx.get(), nullptr, nullptr, nullptr, key_->pkey.get()) == 1 &&
      EVP_DigestVerify(ctx.get(), signature, kSignatureBytes,
                       reinterpret_cast<const unsigned char*>(manifest.data()),
                       manifest.size()) == 1;
  ERR_clear_error();
  return ok;
}

std::string WeightsKeyDirectory(const config::Config& cfg) {
  const std::string& secured = cfg.dds().security().directory();
  return secured.empty() ? cfg.signing().key_directory() : secured;
}

void RequireWeightsKeys(const config::Config& cfg) {
  if (!WeightsKeyDirectory(cfg).empty() || cfg.signing().allow_unsigned()) return;
  throw std::runtime_error(
      "signing.key_directory: no weights key named; policy weights are signed on every run "
      "(deploy/security/make-weights-keys.sh DIR makes a key pair; deploy/launch.sh makes one "
      "per run), or set signing.allow_unsigned: true on a closed bench");
}

std::unique_ptr<WeightsSigner> SignerFromConfig(const config::Config& cfg) {
  const std::string path = KeyFile(cfg, "learner/weights-key.pem");
  return path.empty() ? nullptr : std::make_unique<WeightsSigner>(path);
}

std::unique_ptr<WeightsVerifier> VerifierFromConfig(const config::Config& cfg) {
  const std::string path = KeyFile(cfg, "weights-pub.pem");
  return path.empty() ? nullptr : std::make_unique<WeightsVerifier>(path);
}

std::unique_ptr<WeightsSigner> CheckpointSignerFromConfig(const config::Config& cfg) {
  const std::string path = KeyFile(cfg, "modelserver/checkpoint-key.pem");
  return path.empty() ? nullptr : std::make_unique<WeightsSigner>(path);
}

std::unique_ptr<WeightsVerifier> CheckpointVerifierFromConfig(const config::Config& cfg) {
  const std::string path = KeyFile(cfg, "modelserver/checkpoint-pub.pem");
  return path.empty() ? nullptr : std::make_unique<WeightsVerifier>(path);
}

bundle::TensorBundle ReadSignedBundleFile(const std::string& path,
                                          const WeightsVerifier* verifier) {
  if (verifier == nullptr) return ReadBundleFile(path);
  const std::string bytes = ReadFileBytes(path);
  const std::string_view inside = verifier->OpenFile(bytes, path);  // errors name the path
  try {
    return ParseBundle(std::string(inside));
  } catch (const BundleError& e) {
    throw BundleError(fmt::format("\"{}\": {}", path, e.what()));
  }
}

}  // namespace socnav::common::weights
