#include "common/tensorboard/tfrecord.h"

#include <fmt/format.h>

#include <cstdint>
#include <stdexcept>

#include "common/tensorboard/crc32c.h"

namespace socnav::common::tensorboard {
namespace {

constexpr std::size_t kLengthBytes = 8;
constexpr std::size_t kCrcBytes = 4;

void AppendLittleEndian(uint64_t value, std::size_t bytes, std::string* out) {
  for (std::size_t i = 0; i < bytes; ++i)
    out->push_back(static_cast<char>((value >> (8 * i)) & 0xFF));
}

uint64_t ReadLittleEndian(std::string_view bytes) {
  uint64_t value = 0;
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    value |= uint64_t{static_cast<uint8_t>(bytes[i])} << (8 * i);
  }
  return value;
}

}  // namespace

std::string FrameRecord(std::string_view data) {
  std::string record;
  record.reserve(kLengthBytes + 2 * kCrcBytes + data.size());
  AppendLittleEndian(data.size(), kLengthBytes, &record);
  AppendLittleEndian(MaskedCrc32c(record), kCrcBytes, &record);
  record.append(data);
  AppendLittleEndian(MaskedCrc32c(data), kCrcBytes, &record);
  return record;
}

std::vector<std::string> ParseRecords(std::string_view bytes, const std::string& name) {
  std::vector<std::string> records;
  std::size_t offset = 0;
  while (offset < bytes.size()) {
    const auto fail = [&](const std::string& what) {
      return std::runtime_error(
          fmt::format("{}: record {} at byte {}: {}", name, records.size(), offset, what));
    };
    const std::string_view rest = bytes.substr(offset);
    constexpr std::size_t kHeader = kLengthBytes + kCrcBytes;
    if (rest.size() < kHeader) {
      throw fail(fmt::format("truncated: {} of its {} header bytes", rest.size(), kHeader));
    }
    const std::string_view length_bytes = rest.substr(0, kLengthBytes);
    if (ReadLittleEndian(rest.substr(kLengthBytes, kCrcBytes)) != MaskedCrc32c(length_bytes)) {
      throw fail("bad length CRC");
    }
    const uint64_t length = ReadLittleEndian(length_bytes);
    const std::size_t available = rest.size() - kHeader;
    if (available < kCrcBytes || length > available - kCrcBytes) {
      throw fail(
          fmt::format("truncated: {} data bytes and their CRC, {} bytes left", length, available));
    }
    const std::string_view data = rest.substr(kHeader, length);
    if (ReadLittleEndian(rest.substr(kHeader + length, kCrcBytes)) != MaskedCrc32c(data)) {
      throw fail("bad data CRC");
    }
    records.emplace_back(data);
    offset += kHeader + length + kCrcBytes;
  }
  return records;
}

}  // namespace socnav::common::tensorboard
