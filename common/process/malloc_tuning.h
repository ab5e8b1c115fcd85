#pragma once
// glibc malloc settings for processes that allocate and free large buffers at a high rate: DDS
// samples of 25 KB to 9 MB and LibTorch activations of 1 MB to 2 GB. With glibc's defaults each
// such buffer is a fresh mmap, or heap that is grown and trimmed back again, so every use pays
// page faults and page zeroing. Measured on this kind of machine: that was half of a
// TransitionBatch subscriber's CPU (44 k -> 100 k samples/s), 40 % of a TD3 update (71 -> 114
// samples/s at 2 threads), and, for the 118 MB activations of the seed's world model (above the
// largest mmap threshold glibc takes, 32 MiB, so mmap is turned off instead), 87 % of a training
// step (1.96 -> 12.6 samples/s, with trimming off too: a 256 MiB trim threshold still gave 5.5).
// The price is resident memory: a process keeps its peak heap until it exits, and the free
// chunks between live ones at its peak, unless it trims now and then (HeapTrimTimer). A process
// linked with jemalloc (the replay, replay/CMakeLists.txt) keeps jemalloc's own defaults instead.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

namespace socnav::common::process {

// What TuneMallocForLargeBuffers did.
enum class MallocTuning {
  kApplied,              // mmap and trimming off
  kLeftToGlibcTunables,  // GLIBC_TUNABLES sets glibc.malloc.*: the user's settings stay
  kNotGlibcMalloc,       // the allocator refused mallopt (a sanitizer's or another malloc)
  kJemalloc,             // jemalloc is the process's malloc: glibc's settings do not apply
};

// Whether jemalloc is the process's malloc (linked in or preloaded: its mallctl is found).
bool JemallocInUse();

// Turns glibc's mmap of large blocks off (every block from the heap) and its trimming of free
// heap off (none given back), unless jemalloc is the malloc or `glibc_tunables` (the
// GLIBC_TUNABLES environment value, may be null) already tunes glibc.malloc; call it first in
// main, before large allocations. With `mmap_from_bytes` > 0, blocks of at least that size that
// no free heap chunk fits are mmapped after all (their own pages, gone on free): for a process
// whose large blocks are few and live long enough to be touched slowly (the monitor's DDS receive
// buffers), whose pages the heap would otherwise keep after each is freed.
MallocTuning TuneMallocForLargeBuffers(const char* glibc_tunables = std::getenv("GLIBC_TUNABLES"),
                                       std::size_t mmap_from_bytes = 0);

// One line for a process log saying what `tuning` means (with the `mmap_from_bytes` it was
// applied with).
std::string DescribeMallocTuning(MallocTuning tuning, std::size_t mmap_from_bytes = 0);

// Gives the whole free pages of every malloc arena back to the kernel: glibc's malloc_trim(0),
// true when some were given back; under jemalloc a purge of all its arenas, true when it ran.
// The glibc settings above never do it by themselves; jemalloc does it after its decay time.
bool ReleaseFreeHeap();

// Calls ReleaseFreeHeap at most once per interval, from a loop that ticks it often. A process
// whose tables turn over (the replay) otherwise keeps, page by page, the high-water mark of its
// heap's fragmentation; once a minute costs a few milliseconds and the page faults of reusing
// what was given back, which the tuning above saves on every allocation.
class HeapTrimTimer {
 public:
  using Clock = std::chrono::steady_clock;
  // The first trim comes one `interval` (positive) after `start`; throws std::invalid_argument
  // on a non-positive interval.
  explicit HeapTrimTimer(Clock::duration interval, Clock::time_point start = Clock::now());
  // Trims when an interval has passed since the last trim (or the start); true when it trimmed.
  bool Tick(Clock::time_point now = Clock::now());
  // Trims done.
  uint64_t trims() const { return trims_; }

 private:
  Clock::duration interval_;
  Clock::time_point next_;
  uint64_t trims_ = 0;
};

}  // namespace socnav::common::process
