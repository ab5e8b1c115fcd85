// The malloc settings: the user's GLIBC_TUNABLES win, and under glibc's allocator a 64 MiB block
// comes from the heap and stays there after free (no mmap, no trim); under a sanitizer's
// allocator, which does not take mallopt, the refusal is reported. Free heap pages go back to the
// kernel on a trim, and the trim timer trims once per interval.
#include "common/process/malloc_tuning.h"

#include <gtest/gtest.h>
#include <malloc.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace socnav::common::process {
namespace {

TEST(MallocTuning, GlibcMallocTunablesAreLeftAlone) {
  EXPECT_EQ(TuneMallocForLargeBuffers("glibc.malloc.trim_threshold=4096"),
            MallocTuning::kLeftToGlibcTunables);
  EXPECT_EQ(TuneMallocForLargeBuffers("glibc.rtld.nns=2:glibc.malloc.arena_max=1"),
            MallocTuning::kLeftToGlibcTunables);
}

TEST(MallocTuning, EveryOutcomeIsDescribed) {
  EXPECT_NE(DescribeMallocTuning(MallocTuning::kApplied).find("no mmap"), std::string::npos);
  EXPECT_NE(DescribeMallocTuning(MallocTuning::kApplied, 262144).find("262144 bytes and more"),
            std::string::npos);
  EXPECT_NE(DescribeMallocTuning(MallocTuning::kLeftToGlibcTunables).find("GLIBC_TUNABLES"),
            std::string::npos);
  EXPECT_NE(DescribeMallocTuning(MallocTuning::kNotGlibcMalloc).find("defaults"),
            std::string::npos);
}

TEST(HeapTrimTimer, TrimsOncePerIntervalAndNotBefore) {
  using std::chrono::seconds;
  const HeapTrimTimer::Clock::time_point start{};
  HeapTrimTimer timer(seconds(60), start);
  EXPECT_FALSE(timer.Tick(start));
  EXPECT_FALSE(timer.Tick(start + seconds(59)));
  EXPECT_TRUE(timer.Tick(start + seconds(61)));
  EXPECT_FALSE(timer.Tick(start + seconds(100)));  // the next one is due 60 s after the last
  EXPECT_TRUE(timer.Tick(start + seconds(121)));
  EXPECT_EQ(timer.trims(), 2u);
}

TEST(HeapTrimTimer, RefusesAnIntervalThatIsNotPositive) {
  EXPECT_THROW(HeapTrimTimer(std::chrono::seconds(0)), std::invalid_argument);
  EXPECT_THROW(HeapTrimTimer(std::chrono::seconds(-1)), std::invalid_argument);
}

#if defined(__SANITIZE_ADDRESS__)
TEST(MallocTuning, SanitizerAllocatorRefusalIsReported) {
  EXPECT_EQ(TuneMallocForLargeBuffers("glibc.rtld.nns=2"), MallocTuning::kNotGlibcMalloc);
}
#else
TEST(MallocTuning, LargeBlocksComeFromTheHeapAndStayAfterFree) {
  ASSERT_EQ(TuneMallocForLargeBuffers("glibc.rtld.nns=2"), MallocTuning::kApplied);
  // Above the largest mmap threshold glibc takes (32 MiB): only mmap off keeps it on the heap.
  constexpr std::size_t kBlock = std::size_t{64} << 20;
  const struct mallinfo2 before = mallinfo2();
  auto* volatile block = static_cast<char*>(std::malloc(kBlock));
  ASSERT_NE(block, nullptr);
  std::memset(block, 1, 4096);
  const struct mallinfo2 held = mallinfo2();
  EXPECT_EQ(held.hblks, before.hblks);  // not mmapped
  EXPECT_GE(held.arena, kBlock);        // on the heap (free heap left by others may hold part)
  std::free(block);
  const struct mallinfo2 after = mallinfo2();
  EXPECT_GE(after.arena, held.arena);  // not trimmed: the next 64 MiB needs no faults
}

TEST(MallocTuning, BlocksFromTheGivenSizeAreMmappedTheOthersComeFromTheHeap) {
  ASSERT_EQ(TuneMallocForLargeBuffers("glibc.rtld.nns=2", std::size_t{1} << 20),
            MallocTuning::kApplied);
  const struct mallinfo2 before = mallinfo2();
  // Larger than all the free heap: a block that fits a free chunk comes from there, mmap or not.
  const std::size_t large_bytes = before.fordblks + (std::size_t{4} << 20);
  auto* volatile large = static_cast<char*>(std::malloc(large_bytes));
  auto* volatile small = static_cast<char*>(std::malloc(std::size_t{64} << 10));
  ASSERT_NE(large, nullptr);
  ASSERT_NE(small, nullptr);
  EXPECT_EQ(mallinfo2().hblks, before.hblks + 1);  // the large one only
  std::free(large);
  std::free(small);
  EXPECT_EQ(mallinfo2().hblks, before.hblks);  // its pages went with it
  ASSERT_EQ(TuneMallocForLargeBuffers("glibc.rtld.nns=2"), MallocTuning::kApplied);  // no mmap
}

TEST(MallocTuning, ATrimGivesTheFreeHeapBack) {
  ASSERT_EQ(TuneMallocForLargeBuffers("glibc.rtld.nns=2"), MallocTuning::kApplied);
  constexpr std::size_t kBlock = std::size_t{16} << 20;
  auto* volatile block = static_cast<char*>(std::malloc(kBlock));
  ASSERT_NE(block, nullptr);
  std::memset(block, 1, kBlock);
  std::free(block);
  EXPECT_TRUE(ReleaseFreeHeap());  // 16 MiB of free, touched pages: some go back
}
#endif

}  // namespace
}  // namespace socnav::common::process
