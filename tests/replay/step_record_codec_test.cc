#include "replay/step_record_codec.h"

#include <gtest/gtest.h>

#include "replay/scan_codec.h"
#include "test_records.h"

namespace socnav::replay {
namespace {

using testing_records::ExpectSameRecord;
using testing_records::MakeEpisode;

TEST(ReplayCodec, StepBatchRoundTrips) {
  std::vector<StepRecord> records = MakeEpisode(3, 9, 4, 360);
  records[2].truncated = true;
  const std::string bytes = EncodeStepBatch(3, 42, records);
  EXPECT_EQ(bytes.size(), 18 + 4 * (75 + 720));
  EXPECT_EQ(PeekPayloadKind(bytes), PayloadKind::kStepBatch);
  const StepBatch batch = DecodeStepBatch(bytes);
  EXPECT_EQ(batch.actor, 3u);
  EXPECT_EQ(batch.sequence, 42u);
  ASSERT_EQ(batch.records.size(), records.size());
  for (std::size_t i = 0; i < records.size(); ++i) ExpectSameRecord(batch.records[i], records[i]);
}

TEST(ReplayCodec, WatermarksRoundTrip) {
  const Watermarks marks = {{1, 10}, {7, 3}};
  const std::string bytes = EncodeWatermarks(marks);
  EXPECT_EQ(PeekPayloadKind(bytes), PayloadKind::kWatermarks);
  EXPECT_EQ(DecodeWatermarks(bytes), marks);
}

TEST(ReplayCodec, MalformedPayloadsAreErrors) {
  const std::string bytes = EncodeStepBatch(1, 1, MakeEpisode(1, 1, 2, 8));
  EXPECT_THROW(DecodeStepBatch(bytes.substr(0, bytes.size() - 1)), CodecError);
  EXPECT_THROW(DecodeStepBatch(bytes + "x"), CodecError);
  EXPECT_THROW(DecodeWatermarks(bytes), CodecError);
  std::string future = bytes;
  future[1] = 2;  // format version
  EXPECT_THROW(PeekPayloadKind(future), CodecError);
  EXPECT_THROW(PeekPayloadKind(""), CodecError);
}

TEST(ReplayScanCodec, MillimetresWithNoReturn) {
  const sim::Scan scan = {0.21f, 1.2344f, 1.2346f, 3.9994f, 3.9996f, 4.0f, 0.0004f};
  const std::vector<uint16_t> mm = ScanToMm(scan, 4.0);
  EXPECT_EQ(mm, (std::vector<uint16_t>{210, 1234, 1235, 3999, 4000, 0, 1}));
  sim::Scan back;
  MmToScan(mm.data(), mm.size(), 4.0, &back);
  EXPECT_EQ(back, (sim::Scan{0.21f, 1.234f, 1.235f, 3.999f, 4.0f, 4.0f, 0.001f}));
}

}  // namespace
}  // namespace socnav::replay
