#pragma once
// Errors of the Cyclone DDS C API as exceptions that name the failing call.

#include <dds/dds.h>

#include <stdexcept>
#include <string>

namespace socnav::common::dds {

// A failed DDS call; what() reads "<call>: <dds_strretcode> (<code>)".
class DdsError : public std::runtime_error {
 public:
  DdsError(const std::string& call, dds_return_t code);
  // The DDS_RETCODE_* value (negative), e.g. DDS_RETCODE_TIMEOUT when a write was blocked.
  dds_return_t code() const { return code_; }

 private:
  dds_return_t code_;
};

// Returns `rc` when it is not negative; throws DdsError(call, rc) when it is.
dds_return_t Check(dds_return_t rc, const std::string& call);

}  // namespace socnav::common::dds
