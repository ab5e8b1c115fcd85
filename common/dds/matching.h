#pragma once
// Discovery: how many remote (or local) endpoints a reader or writer is matched with.

#include <dds/dds.h>

#include <chrono>
#include <cstdint>

namespace socnav::common::dds {

// The number of readers `writer` is matched with now; throws DdsError.
uint32_t MatchedReaders(dds_entity_t writer);

// The number of writers `reader` is matched with now; throws DdsError.
uint32_t MatchedWriters(dds_entity_t reader);

// Waits until `writer` is matched with at least `count` readers; false after `timeout`.
bool WaitForReaders(dds_entity_t writer, uint32_t count, std::chrono::nanoseconds timeout);

// Waits until `reader` is matched with at least `count` writers; false after `timeout`.
bool WaitForWriters(dds_entity_t reader, uint32_t count, std::chrono::nanoseconds timeout);

}  // namespace socnav::common::dds
