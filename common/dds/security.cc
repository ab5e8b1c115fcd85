#include "common/dds/security.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace socnav::common::dds {
namespace {

namespace fs = std::filesystem;

// `dir`/`name` as an absolute path; throws unless it is a readable file.
std::string RequireFile(const fs::path& dir, const std::string& name, const std::string& role) {
  const fs::path path = fs::absolute(dir / name);
  std::error_code ec;
  if (!fs::is_regular_file(path, ec) || !std::ifstream(path).good()) {
    throw std::invalid_argument(
        fmt::format("dds.security: {} is missing or unreadable (role {}); make the identities with "
                    "`deploy/security/make-identities.sh {}`",
                    path.string(), role, dir.string()));
  }
  return path.string();
}

}  // namespace

SecurityFiles SecurityFilesFor(const config::DdsSecurityConfig& cfg, const std::string& role) {
  if (cfg.directory().empty()) throw std::invalid_argument("dds.security.directory is empty");
  if (role.empty()) throw std::invalid_argument("dds.security: no role to take identities for");
  const fs::path dir(cfg.directory());
  SecurityFiles files;
  files.identity_ca = RequireFile(dir, "ca.pem", role);
  files.governance = RequireFile(
      dir, cfg.encrypt_payloads() ? "governance-encrypted.p7s" : "governance.p7s", role);
  files.certificate = RequireFile(dir, role + "/cert.pem", role);
  files.private_key = RequireFile(dir, role + "/key.pem", role);
  files.permissions = RequireFile(dir, role + "/permissions.p7s", role);
  return files;
}

}  // namespace socnav::common::dds
