// libFuzzer target: the config loader (text format, overlays, range and cross-field checks).
// Any input either parses into a Config or throws ConfigError; nothing else may escape.

#include <cstddef>
#include <cstdint>
#include <string>

#include "common/config_loader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const socnav::config::Config cfg = socnav::common::ParseConfig(text, "fuzz.textproto");
    socnav::common::ParseConfig(socnav::common::ConfigToText(cfg), "fuzz-roundtrip.textproto");
  } catch (const socnav::common::ConfigError&) {
  }
  return 0;
}
