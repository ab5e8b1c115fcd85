#include "common/dds/open_domain.h"

#include <fmt/format.h>

#include "common/dds/cyclone_config.h"
#include "common/dds/dds_error.h"

namespace socnav::common::dds {

std::unique_ptr<Domain> OpenDomain(const config::DdsConfig& cfg, const std::string& role) {
  CycloneOptions options;
  try {
    options = OptionsFromConfig(cfg, role);
  } catch (const std::invalid_argument& e) {
    throw DomainStartupError(
        fmt::format("cannot create DDS domain {}: {}", cfg.domain_id(), e.what()));
  }
  try {
    CheckReceiveBuffer(options.receive_buffer_bytes);
    return std::make_unique<Domain>(options);
  } catch (const DdsError& e) {
    throw DomainStartupError(fmt::format(
        "cannot create DDS domain {}: {} (check dds.interface and dds.peers in the config)",
        options.domain_id, e.what()));
  } catch (const std::runtime_error& e) {
    throw DomainStartupError(
        fmt::format("cannot create DDS domain {}: {}", options.domain_id, e.what()));
  }
}

}  // namespace socnav::common::dds
