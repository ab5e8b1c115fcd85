#pragma once
// Cyclone DDS XML configuration generated per run from a few options (NOTES-dds.md): loopback
// only for tests and single-host runs, or a named interface plus unicast peers for many hosts.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/dds/security.h"
#include "idl/config.pb.h"

namespace socnav::common::dds {

struct CycloneOptions {
  uint32_t domain_id = 0;  // ports 7400 + 250 * id; at most 232
  // Empty interface and no peers: 127.0.0.1 only, no multicast, discovery to 127.0.0.1.
  std::string interface;           // network interface name ("eth0") or address
  std::vector<std::string> peers;  // unicast discovery: every host of the run, this one too
  // Processes of this domain per host (dds.processes_per_host); unicast discovery probes this
  // many ports per peer.
  uint32_t max_auto_participant_index = 32;
  // SocketReceiveBufferSize min=: must exceed the largest sample or lost fragments cause
  // retransmit storms. Creating the participant fails if the kernel grants less.
  uint64_t receive_buffer_bytes = 8ull << 20;
  // 64 KB datagrams with one fragment each: about 2x throughput for multi-MB samples.
  uint32_t max_message_size = 65500;
  uint32_t fragment_size = 62000;
  // Bytes a reliable writer may have unacknowledged before it waits for acknowledgements
  // (Internal/Watermarks WhcHigh and WhcHighInit); once waiting it goes on when a quarter is
  // left (WhcLow). Cyclone's defaults (30 kB at first, growing to 500 kB; go on at 1 kB) make a
  // stream of 25 KB samples stop for a round trip every one or two samples. Capped at
  // receive_buffer_bytes, so a full window never overflows the receiving socket, and raised to
  // at least max_message_size.
  uint64_t writer_window_bytes = 2ull << 20;
  // DDS Security with these files (one role's identity); none: security off.
  std::optional<SecurityFiles> security;
};

// The options a DdsConfig message asks for (receive_buffer_mb in MiB), with the identity of
// `role` when cfg.security() names a directory; throws std::invalid_argument on missing identity
// files (SecurityFilesFor), no role, or a domain id Cyclone's access control cannot take.
CycloneOptions OptionsFromConfig(const config::DdsConfig& cfg, const std::string& role = "");

// The <CycloneDDS> document for `options` (Domain Id="any"), for dds_create_domain or
// CYCLONEDDS_URI; throws std::invalid_argument on an out-of-range option.
std::string CycloneXml(const CycloneOptions& options);

// Throws std::runtime_error, naming the exact `sysctl -w net.core.rmem_max=...` to run, unless
// the kernel lets a socket have a `bytes` receive buffer. `rmem_max` is net.core.rmem_max;
// unset: read from /proc/sys/net/core/rmem_max.
void CheckReceiveBuffer(uint64_t bytes, std::optional<uint64_t> rmem_max = std::nullopt);

// The value of /proc/sys/net/core/rmem_max; throws std::runtime_error if it cannot be read.
uint64_t ReadRmemMax();

// The largest receive buffer the kernel grants without raising rmem_max (Linux doubles the
// requested size and caps the request at rmem_max).
uint64_t GrantableReceiveBuffer(uint64_t rmem_max);

}  // namespace socnav::common::dds
