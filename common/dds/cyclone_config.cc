#include "common/dds/cyclone_config.h"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <stdexcept>

namespace socnav::common::dds {
namespace {

constexpr uint32_t kMaxDomainId = 232;  // the highest id whose ports fit in 16 bits

// Escapes the XML special characters of an attribute value.
std::string XmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// A NetworkInterface element naming `iface` by address when it looks like one, else by name.
std::string InterfaceElement(const std::string& iface) {
  const bool is_address = iface.find_first_not_of("0123456789.:") == std::string::npos;
  return fmt::format(R"(<NetworkInterface {}="{}"/>)", is_address ? "address" : "name",
                     XmlEscape(iface));
}

// The <Security> element loading Cyclone's three plugins (found by their short names: Debian's
// libddsc looks in its own directory) with `files`.
std::string SecurityElement(const SecurityFiles& files) {
  return fmt::format(
      "<Security><Authentication>"
      R"(<Library path="dds_security_auth" initFunction="init_authentication" )"
      R"(finalizeFunction="finalize_authentication"/>)"
      "<IdentityCA>file:{}</IdentityCA><IdentityCertificate>file:{}</IdentityCertificate>"
      "<PrivateKey>file:{}</PrivateKey></Authentication><AccessControl>"
      R"(<Library path="dds_security_ac" initFunction="init_access_control" )"
      R"(finalizeFunction="finalize_access_control"/>)"
      "<PermissionsCA>file:{}</PermissionsCA><Governance>file:{}</Governance>"
      "<Permissions>file:{}</Permissions></AccessControl><Cryptographic>"
      R"(<Library path="dds_security_crypto" initFunction="init_crypto" )"
      R"(finalizeFunction="finalize_crypto"/>)"
      "</Cryptographic></Security>",
      XmlEscape(files.identity_ca), XmlEscape(files.certificate), XmlEscape(files.private_key),
      XmlEscape(files.identity_ca), XmlEscape(files.governance), XmlEscape(files.permissions));
}

}  // namespace

CycloneOptions OptionsFromConfig(const config::DdsConfig& cfg, const std::string& role) {
  CycloneOptions options;
  options.domain_id = cfg.domain_id();
  options.interface = cfg.interface();
  options.peers.assign(cfg.peers().begin(), cfg.peers().end());
  options.receive_buffer_bytes = static_cast<uint64_t>(cfg.receive_buffer_mb()) << 20;
  options.max_auto_participant_index = cfg.processes_per_host();
  if (!cfg.security().directory().empty()) {
    if (cfg.domain_id() > kMaxSecureDomainId) {
      throw std::invalid_argument(fmt::format(
          "dds.domain_id {} with dds.security: Cyclone's access control takes ids up to {}",
          cfg.domain_id(), kMaxSecureDomainId));
    }
    options.security = SecurityFilesFor(cfg.security(), role);
  }
  return options;
}

std::string CycloneXml(const CycloneOptions& options) {
  if (options.domain_id > kMaxDomainId) {
    throw std::invalid_argument(
        fmt::format("dds domain id {} is above {}", options.domain_id, kMaxDomainId));
  }
  if (options.fragment_size > options.max_message_size) {
    throw std::invalid_argument(fmt::format("dds fragment size {} exceeds max message size {}",
                                            options.fragment_size, options.max_message_size));
  }
  const uint64_t window =
      std::max<uint64_t>(options.max_message_size,
                         std::min(options.writer_window_bytes, options.receive_buffer_bytes));
  const bool loopback = options.interface.empty() && options.peers.empty();
  if (!loopback && (options.interface.empty() || options.peers.empty())) {
    throw std::invalid_argument(
        "dds multi-host config needs both an interface and peers (every host, this one too)");
  }
  std::string peers;
  if (loopback) {
    peers = R"(<Peer Address="127.0.0.1"/>)";
  } else {
    for (const std::string& peer : options.peers) {
      peers += fmt::format(R"(<Peer Address="{}"/>)", XmlEscape(peer));
    }
  }
  return fmt::format(
      R"(<CycloneDDS xmlns="https://cdds.io/config"><Domain Id="any">)"
      "<General><Interfaces>{}</Interfaces><AllowMulticast>false</AllowMulticast>"
      "<MaxMessageSize>{}B</MaxMessageSize><FragmentSize>{}B</FragmentSize></General>"
      "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
      "<MaxAutoParticipantIndex>{}</MaxAutoParticipantIndex><Peers>{}</Peers></Discovery>"
      R"(<Internal><SocketReceiveBufferSize min="{}B"/>)"
      "<Watermarks><WhcHigh>{}B</WhcHigh><WhcHighInit>{}B</WhcHighInit><WhcLow>{}B</WhcLow>"
      "</Watermarks></Internal>{}</Domain></CycloneDDS>",
      InterfaceElement(loopback ? "127.0.0.1" : options.interface), options.max_message_size,
      options.fragment_size, options.max_auto_participant_index, peers,
      options.receive_buffer_bytes, window, window, window / 4,
      options.security ? SecurityElement(*options.security) : std::string());
}

uint64_t ReadRmemMax() {
  const char* path = "/proc/sys/net/core/rmem_max";
  std::ifstream in(path);
  uint64_t value = 0;
  if (!(in >> value)) throw std::runtime_error(fmt::format("cannot read {}", path));
  return value;
}

uint64_t GrantableReceiveBuffer(uint64_t rmem_max) { return 2 * rmem_max; }

void CheckReceiveBuffer(uint64_t bytes, std::optional<uint64_t> rmem_max) {
  const uint64_t limit = rmem_max ? *rmem_max : ReadRmemMax();
  if (bytes <= GrantableReceiveBuffer(limit)) return;
  throw std::runtime_error(fmt::format(
      "Cyclone DDS needs a {} byte ({:.1f} MiB) socket receive buffer but net.core.rmem_max is {} "
      "(the kernel grants at most {} bytes): as root run `sysctl -w net.core.rmem_max={}`, or "
      "lower dds.receive_buffer_mb if no sample is that large",
      bytes, bytes / 1048576.0, limit, GrantableReceiveBuffer(limit), bytes));
}

}  // namespace socnav::common::dds
