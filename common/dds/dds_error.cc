#include "common/dds/dds_error.h"

#include <fmt/format.h>

namespace socnav::common::dds {

DdsError::DdsError(const std::string& call, dds_return_t code)
    : std::runtime_error(fmt::format("{}: {} ({})", call, dds_strretcode(code), code)),
      code_(code) {}

dds_return_t Check(dds_return_t rc, const std::string& call) {
  if (rc < 0) throw DdsError(call, rc);
  return rc;
}

}  // namespace socnav::common::dds
