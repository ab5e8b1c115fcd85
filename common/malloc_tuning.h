#pragma once
// glibc malloc settings for processes that allocate and free large buffers at a high rate: DDS
// samples of 25 KB to 9 MB and LibTorch activations of 1 to 33 MB. With glibc's defaults each
// such buffer is a fresh mmap, or heap that is grown and trimmed back again, so every use pays
// page faults and page zeroing. Measured on this kind of machine: that was half of a
// TransitionBatch subscriber's CPU (44 k -> 100 k samples/s) and 40 % of a TD3 update
// (71 -> 114 samples/s at 2 threads). The price is resident memory: freed blocks stay mapped.

#include <cstddef>
#include <cstdlib>
#include <string>

namespace socnav::common {

// Blocks below this come from the heap (glibc's largest allowed value on 64-bit).
inline constexpr std::size_t kMallocMmapThresholdBytes = std::size_t{32} << 20;
// Free memory at the top of a heap is kept up to this size before it is given back.
inline constexpr std::size_t kMallocTrimThresholdBytes = std::size_t{256} << 20;

// What TuneMallocForLargeBuffers did.
enum class MallocTuning {
  kApplied,              // both thresholds set
  kLeftToGlibcTunables,  // GLIBC_TUNABLES sets glibc.malloc.*: the user's settings stay
  kNotGlibcMalloc,       // the allocator refused mallopt (a sanitizer's or another malloc)
};

// Sets glibc's mmap and trim thresholds to the values above, unless `glibc_tunables` (the
// GLIBC_TUNABLES environment value, may be null) already tunes glibc.malloc; call it first in
// main, before large allocations.
MallocTuning TuneMallocForLargeBuffers(const char* glibc_tunables = std::getenv("GLIBC_TUNABLES"));

// One line for a process log saying what `tuning` means.
std::string DescribeMallocTuning(MallocTuning tuning);

}  // namespace socnav::common
