#include "common/process/malloc_tuning.h"

#include <dlfcn.h>
#include <malloc.h>

#include <cstring>
#include <stdexcept>
#include <string>

namespace socnav::common::process {
namespace {

// jemalloc's control entry point (jemalloc(3)), looked up at run time so that only the processes
// linked with jemalloc need it.
using Mallctl = int (*)(const char* name, void* old_value, std::size_t* old_size, void* new_value,
                        std::size_t new_size);

Mallctl FindMallctl() { return reinterpret_cast<Mallctl>(dlsym(RTLD_DEFAULT, "mallctl")); }

}  // namespace

bool JemallocInUse() { return FindMallctl() != nullptr; }

MallocTuning TuneMallocForLargeBuffers(const char* glibc_tunables, std::size_t mmap_from_bytes) {
  if (JemallocInUse()) return MallocTuning::kJemalloc;
  if (glibc_tunables != nullptr && std::strstr(glibc_tunables, "glibc.malloc.") != nullptr) {
    return MallocTuning::kLeftToGlibcTunables;
  }
  // A fixed threshold also stops glibc raising it on every free of an mmapped block; 65536 is
  // glibc's own M_MMAP_MAX (an earlier call may have set 0).
  const bool mmap_set = mmap_from_bytes > 0
                            ? mallopt(M_MMAP_MAX, 65536) == 1 &&
                                  mallopt(M_MMAP_THRESHOLD, static_cast<int>(mmap_from_bytes)) == 1
                            : mallopt(M_MMAP_MAX, 0) == 1;
  const bool trim_set = mallopt(M_TRIM_THRESHOLD, -1) == 1;  // -1: never trim (mallopt(3))
  return mmap_set && trim_set ? MallocTuning::kApplied : MallocTuning::kNotGlibcMalloc;
}

std::string DescribeMallocTuning(MallocTuning tuning, std::size_t mmap_from_bytes) {
  switch (tuning) {
    case MallocTuning::kApplied:
      if (mmap_from_bytes > 0) {
        return "malloc: blocks of " + std::to_string(mmap_from_bytes) +
               " bytes and more mmapped, the rest from the heap, free heap kept (no trim)";
      }
      return "malloc: every block from the heap and free heap kept (no mmap, no trim)";
    case MallocTuning::kLeftToGlibcTunables:
      return "malloc: GLIBC_TUNABLES sets glibc.malloc.*; its settings are used";
    case MallocTuning::kNotGlibcMalloc:
      return "malloc: the allocator does not take glibc's mallopt; its defaults are used";
    case MallocTuning::kJemalloc:
      return "malloc: jemalloc with its defaults (unused pages go back to the kernel after its "
             "decay time); glibc's settings do not apply";
  }
  return "malloc: unknown tuning";
}

bool ReleaseFreeHeap() {
  if (const Mallctl mallctl = FindMallctl()) {
    // 4096 is MALLCTL_ARENAS_ALL of jemalloc 5 (<jemalloc/jemalloc.h>): every arena.
    return mallctl("arena.4096.purge", nullptr, nullptr, nullptr, 0) == 0;
  }
  return malloc_trim(0) == 1;
}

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
