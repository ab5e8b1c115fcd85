#include "common/process/malloc_tuning.h"

#include <malloc.h>

#include <cstring>
#include <stdexcept>

namespace socnav::common::process {

MallocTuning TuneMallocForLargeBuffers(const char* glibc_tunables) {
  if (glibc_tunables != nullptr && std::strstr(glibc_tunables, "glibc.malloc.") != nullptr) {
    return MallocTuning::kLeftToGlibcTunables;
  }
  const bool mmap_set = mallopt(M_MMAP_MAX, 0) == 1;
  const bool trim_set = mallopt(M_TRIM_THRESHOLD, -1) == 1;  // -1: never trim (mallopt(3))
  return mmap_set && trim_set ? MallocTuning::kApplied : MallocTuning::kNotGlibcMalloc;
}

std::string DescribeMallocTuning(MallocTuning tuning) {
  switch (tuning) {
    case MallocTuning::kApplied:
      return "malloc: every block from the heap and free heap kept (no mmap, no trim)";
    case MallocTuning::kLeftToGlibcTunables:
      return "malloc: GLIBC_TUNABLES sets glibc.malloc.*; its settings are used";
    case MallocTuning::kNotGlibcMalloc:
      return "malloc: the allocator does not take glibc's mallopt; its defaults are used";
  }
  return "malloc: unknown tuning";
}

bool ReleaseFreeHeap() { return malloc_trim(0) == 1; }

HeapTrimTimer::HeapTrimTimer(Clock::duration interval, Clock::time_point start)
    : interval_(interval), next_(start + interval) {
  if (interval <= Clock::duration::zero()) {
    throw std::invalid_argument("HeapTrimTimer: the interval must be positive");
  }
}

bool HeapTrimTimer::Tick(Clock::time_point now) {
  if (now < next_) return false;
  ReleaseFreeHeap();
  ++trims_;
  next_ = now + interval_;
  return true;
}

}  // namespace socnav::common::process
