#include "common/malloc_tuning.h"

#include <fmt/format.h>
#include <malloc.h>

#include <cstring>

namespace socnav::common {

MallocTuning TuneMallocForLargeBuffers(const char* glibc_tunables) {
  if (glibc_tunables != nullptr && std::strstr(glibc_tunables, "glibc.malloc.") != nullptr) {
    return MallocTuning::kLeftToGlibcTunables;
  }
  const bool mmap_set = mallopt(M_MMAP_THRESHOLD, static_cast<int>(kMallocMmapThresholdBytes)) == 1;
  const bool trim_set = mallopt(M_TRIM_THRESHOLD, static_cast<int>(kMallocTrimThresholdBytes)) == 1;
  return mmap_set && trim_set ? MallocTuning::kApplied : MallocTuning::kNotGlibcMalloc;
}

std::string DescribeMallocTuning(MallocTuning tuning) {
  switch (tuning) {
    case MallocTuning::kApplied:
      return fmt::format(
          "malloc: blocks below {} MiB from the heap, up to {} MiB of free heap kept",
          kMallocMmapThresholdBytes >> 20, kMallocTrimThresholdBytes >> 20);
    case MallocTuning::kLeftToGlibcTunables:
      return "malloc: GLIBC_TUNABLES sets glibc.malloc.*; its settings are used";
    case MallocTuning::kNotGlibcMalloc:
      return "malloc: the allocator does not take glibc's mallopt; its defaults are used";
  }
  return "malloc: unknown tuning";
}

}  // namespace socnav::common
