// jemalloc as the replay links it: it is found at run time, glibc's settings are not applied
// (also where GLIBC_TUNABLES names some), and a purge gives freed pages back to the kernel at once
// instead of after jemalloc's decay time. Built without the sanitizers: their allocator and
// jemalloc cannot both be the process's malloc.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <vector>

#include "common/process/malloc_tuning.h"

namespace socnav::common::process {
namespace {

// This process's resident set in bytes (/proc/self/statm).
std::size_t ResidentBytes() {
  std::ifstream statm("/proc/self/statm");
  std::size_t size_pages = 0;
  std::size_t resident_pages = 0;
  statm >> size_pages >> resident_pages;
  return resident_pages * static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
}

TEST(Jemalloc, IsFoundAndGlibcSettingsAreNotApplied) {
  EXPECT_TRUE(JemallocInUse());
  EXPECT_EQ(TuneMallocForLargeBuffers(nullptr), MallocTuning::kJemalloc);
  EXPECT_EQ(TuneMallocForLargeBuffers("glibc.malloc.trim_threshold=4096"), MallocTuning::kJemalloc);
  EXPECT_NE(DescribeMallocTuning(MallocTuning::kJemalloc).find("jemalloc"), std::string::npos);
}

TEST(Jemalloc, APurgeGivesFreedPagesBack) {
  // 64 MiB in 16 KiB blocks, the size of the DDS layer's serialization buffers: freed, their pages
  // stay with jemalloc (dirty) until its decay time or a purge.
  constexpr std::size_t kBlock = std::size_t{16} << 10;
  constexpr std::size_t kBlocks = 4096;
  const std::size_t before = ResidentBytes();
  std::vector<void*> blocks;
  blocks.reserve(kBlocks);
  for (std::size_t i = 0; i < kBlocks; ++i) {
    blocks.push_back(std::malloc(kBlock));
    ASSERT_NE(blocks.back(), nullptr);
    std::memset(blocks.back(), 1, kBlock);
  }
  const std::size_t touched = ResidentBytes();
  EXPECT_GE(touched, before + (std::size_t{48} << 20));
  for (void* block : blocks) std::free(block);
  EXPECT_TRUE(ReleaseFreeHeap());
  EXPECT_LE(ResidentBytes(), before + (std::size_t{16} << 20));
}

}  // namespace
}  // namespace socnav::common::process
