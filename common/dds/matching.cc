#include "common/dds/matching.h"

#include <thread>

#include "common/dds/dds_error.h"

namespace socnav::common::dds {
namespace {

// Polls `matched` every millisecond until it reaches `count` or `timeout` passes. Matching
// happens once per endpoint at start-up, so polling costs nothing that matters and leaves the
// entity's status mask (and any listener) alone.
template <class F>
bool PollUntil(F matched, uint32_t count, std::chrono::nanoseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (matched() < count) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

}  // namespace

uint32_t MatchedReaders(dds_entity_t writer) {
  dds_publication_matched_status_t status;
  Check(dds_get_publication_matched_status(writer, &status), "dds_get_publication_matched_status");
  return status.current_count;
}

uint32_t MatchedWriters(dds_entity_t reader) {
  dds_subscription_matched_status_t status;
  Check(dds_get_subscription_matched_status(reader, &status),
        "dds_get_subscription_matched_status");
  return status.current_count;
}

bool WaitForReaders(dds_entity_t writer, uint32_t count, std::chrono::nanoseconds timeout) {
  return PollUntil([writer] { return MatchedReaders(writer); }, count, timeout);
}

bool WaitForWriters(dds_entity_t reader, uint32_t count, std::chrono::nanoseconds timeout) {
  return PollUntil([reader] { return MatchedWriters(reader); }, count, timeout);
}

}  // namespace socnav::common::dds
