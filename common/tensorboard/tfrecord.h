#pragma once
// TFRecord framing, the container of TensorBoard's event files: each record is its length
// (uint64, little-endian), the masked CRC-32C of those 8 bytes, the data, and the masked CRC-32C
// of the data (both CRCs uint32, little-endian).

#include <string>
#include <string_view>
#include <vector>

namespace socnav::common::tensorboard {

// `data` framed as one TFRecord.
std::string FrameRecord(std::string_view data);

// The data of every record in `bytes`, each record's CRCs checked. Throws std::runtime_error
// "<name>: record <i> at byte <offset>: <what>" (i from 0) for a truncated record, a bad length
// CRC or a bad data CRC.
std::vector<std::string> ParseRecords(std::string_view bytes, const std::string& name);

}  // namespace socnav::common::tensorboard
