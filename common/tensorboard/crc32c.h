#pragma once
// CRC-32C (Castagnoli, RFC 3720), the checksum of TFRecord framing, and TFRecord's masked form of
// it. Hand-written because Debian 12 packages no CRC-32C library for C++ (`apt-cache search
// crc32c` finds only python3-crc32c) and zlib's crc32 is the other polynomial; a byte-wise table
// is fast enough for event files (a few records a second).

#include <cstdint>
#include <string_view>

namespace socnav::common::tensorboard {

// CRC-32C of `data` (reflected polynomial 0x82F63B78, initial and final XOR 0xFFFFFFFF).
uint32_t Crc32c(std::string_view data);

// TFRecord's mask of a CRC, so that a CRC of data holding CRCs stays well spread:
// ((crc >> 15) | (crc << 17)) + 0xa282ead8.
uint32_t MaskCrc(uint32_t crc);

// MaskCrc(Crc32c(data)), the checksum TFRecord stores.
uint32_t MaskedCrc32c(std::string_view data);

}  // namespace socnav::common::tensorboard
