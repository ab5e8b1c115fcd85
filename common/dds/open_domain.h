#pragma once
// Opening a process's DDS domain from its config, with one error that says what to change.

#include <memory>
#include <stdexcept>
#include <string>

#include "common/dds/participant.h"
#include "idl/config.pb.h"

namespace socnav::common::dds {

// The domain could not be created; what() names the domain, the cause and what to change.
class DomainStartupError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Checks that the kernel grants the configured receive buffer, then creates the domain `cfg`
// names, with the DDS Security identity of `role` when cfg.security() is set; throws
// DomainStartupError (processes exit 3 on it), also on missing identity files.
std::unique_ptr<Domain> OpenDomain(const config::DdsConfig& cfg, const std::string& role = "");

}  // namespace socnav::common::dds
