#include "replay/log_codec.h"

#include <gtest/gtest.h>

#include "test_records.h"

namespace socnav::replay {
namespace {

using testing_records::ExpectSameRecord;
using testing_records::MakeEpisode;

TEST(ReplayCodec, StepBatchRoundTrips) {
  std::vector<common::StepRecord> records = MakeEpisode(3, 9, 4, 360);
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

}  // namespace
}  // namespace socnav::replay
