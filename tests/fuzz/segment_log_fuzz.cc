// libFuzzer target: replay recovery from a damaged log. The input becomes one segment file (after
// a valid segment header unless the first byte is odd) in a scratch directory; SegmentLog::Open
// replays it and every payload goes through the log codec, as ReplayService::Recover does. Open
// may throw SegmentLogError (a foreign file) and a payload CodecError; nothing else may escape.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "replay/log_codec.h"
#include "replay/segment_log.h"

namespace {

namespace fs = std::filesystem;

// This process's scratch directory, emptied for each input.
fs::path ScratchDir() {
  static const fs::path dir =
      fs::temp_directory_path() / ("socnav_fuzz_segment_log_" + std::to_string(::getpid()));
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  namespace replay = socnav::replay;
  const fs::path dir = ScratchDir();
  fs::remove_all(dir);
  fs::create_directories(dir);
  {
    std::ofstream out(dir / "segment-00000000000000000001.log", std::ios::binary);
    if (size == 0 || data[0] % 2 == 0) {
      static constexpr char kHeader[16] = {'S', 'N', 'A', 'V', 'S', 'E', 'G', '\0',
                                           1,   0,   0,   0,   0,   0,   0,   0};
      out.write(kHeader, sizeof(kHeader));
    }
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  replay::SegmentLogOptions options;
  options.directory = dir.string();
  options.fsync = false;
  replay::RecoveryReport report;
  try {
    replay::SegmentLog::Open(
        options,
        [](const replay::LogPosition&, std::string_view payload) {
          try {
            if (replay::PeekPayloadKind(payload) == replay::PayloadKind::kStepBatch) {
              replay::DecodeStepBatch(payload);
            } else {
              replay::DecodeWatermarks(payload);
            }
          } catch (const replay::CodecError&) {
          }
        },
        &report);
  } catch (const replay::SegmentLogError&) {
  }
  return 0;
}
