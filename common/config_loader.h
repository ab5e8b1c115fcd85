#pragma once
// Loads socnav configs from Protocol Buffers text format and validates them.

#include <stdexcept>
#include <string>

#include "idl/config.pb.h"

namespace socnav::common {

// A config that cannot be used; what() reads "file:line:col: field: what is wrong".
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Parses `text` (named `source` in errors), rejects unknown fields, bad values and
// out-of-range or inconsistent settings; throws ConfigError naming the first problem.
config::Config ParseConfig(const std::string& text, const std::string& source);

// Reads and parses the file at `path` as ParseConfig does; a missing file is a ConfigError too.
config::Config LoadConfig(const std::string& path);

// Renders `cfg` as text format (the written fields; the run directory keeps this copy).
std::string ConfigToText(const config::Config& cfg);

}  // namespace socnav::common
