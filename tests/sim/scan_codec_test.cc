// The millimetre scan codec shared by the actor (what it sends and encodes) and the replay (what
// it decodes).

#include "sim/scan_codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <vector>

namespace socnav::sim {
namespace {

TEST(ScanCodec, MillimetresWithNoReturn) {
  const Scan scan = {0.21f, 1.2344f, 1.2346f, 3.9994f, 3.9996f, 4.0f, 0.0004f};
  const std::vector<uint16_t> mm = ScanToMm(scan, 4.0);
  EXPECT_EQ(mm, (std::vector<uint16_t>{210, 1234, 1235, 3999, 4000, 0, 1}));
  Scan back;
  MmToScan(mm.data(), mm.size(), 4.0, &back);
  EXPECT_EQ(back, (Scan{0.21f, 1.234f, 1.235f, 3.999f, 4.0f, 4.0f, 0.001f}));
}

TEST(ScanCodec, BeyondRangeAndNanAreNoReturn) {
  EXPECT_EQ(ScanToMm({0.2104f, 1.0f, 3.9994f, 4.0f, 7.0f, std::nanf("")}, 4.0),
            (std::vector<uint16_t>{210, 1000, 3999, 0, 0, 0}));
}

}  // namespace
}  // namespace socnav::sim
