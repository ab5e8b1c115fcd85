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
// A line starting with "# socnav-overlay" begins an overlay: the text up to the first such line
// is the base and each overlay is parsed on its own (a field given twice within one layer is an
// error, as text format has it) and then merged over what precedes it: its scalars override,
// its messages merge field by field, its repeated fields replace the earlier lists.
config::Config ParseConfig(const std::string& text, const std::string& source);

// Reads and parses the file at `path` as ParseConfig does; a missing file is a ConfigError too.
config::Config LoadConfig(const std::string& path);

// Renders `cfg` as text format (the written fields; the run directory keeps this copy).
std::string ConfigToText(const config::Config& cfg);

}  // namespace socnav::common
