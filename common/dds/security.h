#pragma once
// DDS Security for one process: the files of its role in an identities directory made by
// deploy/security/make-identities.sh (CycloneXml turns them into the <Security> element).

#include <string>

#include "idl/config.pb.h"

namespace socnav::common::dds {

// The highest domain id Cyclone 0.10's access control accepts in governance and permissions.
inline constexpr uint32_t kMaxSecureDomainId = 230;

struct SecurityFiles {
  std::string identity_ca;  // also the permissions CA
  std::string governance;
  std::string certificate;
  std::string private_key;
  std::string permissions;
};

// The files of `role` ("learner", "actor", …) under cfg.directory(), as absolute paths; throws
// std::invalid_argument naming the first that is missing or unreadable (and the command that
// makes them).
SecurityFiles SecurityFilesFor(const config::DdsSecurityConfig& cfg, const std::string& role);

}  // namespace socnav::common::dds
