// The actor's resend buffer without DDS: what a watermark frees, renumbers or is refused, what
// goes again after a match or a timeout, and the timeout's backoff.
#include "actors/resend_buffer.h"

#include <gtest/gtest.h>

#include <chrono>
#include <vector>

namespace socnav::actors {
namespace {

using std::chrono::seconds;

const SteadyTime kT0{};

std::vector<common::StepRecord> OneRecord(uint32_t step) {
  common::StepRecord r;
  r.step = step;
  return {r};
}

// Writes every unsent batch and returns their sequences.
std::vector<uint64_t> WriteAll(ResendBuffer* buffer, SteadyTime now) {
  std::vector<uint64_t> written;
  buffer->WriteUnsent(now, [&](const PendingBatch& p) {
    written.push_back(p.sequence);
    return true;
  });
  return written;
}

TEST(ResendBuffer, WatermarksFreeWhatTheyCoverAndAMatchSendsTheRestAgain) {
  ResendBuffer buffer(seconds(5));
  for (uint32_t i = 0; i < 4; ++i) EXPECT_EQ(buffer.Add(OneRecord(i)), i + 1);
  EXPECT_EQ(WriteAll(&buffer, kT0), (std::vector<uint64_t>{1, 2, 3, 4}));
  EXPECT_TRUE(WriteAll(&buffer, kT0).empty()) << "written once until something asks again";

  EXPECT_EQ(buffer.Acknowledge(2, kT0), WatermarkOutcome::kApplied);
  EXPECT_EQ(buffer.size(), 2u);
  EXPECT_EQ(buffer.front().sequence, 3u);
  EXPECT_EQ(buffer.Acknowledge(1, kT0), WatermarkOutcome::kApplied) << "an old one frees nothing";
  EXPECT_EQ(buffer.size(), 2u);
  EXPECT_EQ(buffer.watermark(), 2u);

  buffer.OnReaderMatched();
  EXPECT_EQ(WriteAll(&buffer, kT0), (std::vector<uint64_t>{3, 4}));
  EXPECT_EQ(buffer.counters().sent, 4u);
  EXPECT_EQ(buffer.counters().resent, 2u);
}

TEST(ResendBuffer, AStoppedWriteLeavesThatBatchAndTheRestUnsent) {
  ResendBuffer buffer(seconds(5));
  for (uint32_t i = 0; i < 3; ++i) buffer.Add(OneRecord(i));
  const std::size_t written =
      buffer.WriteUnsent(kT0, [](const PendingBatch& p) { return p.sequence < 2; });
  EXPECT_EQ(written, 1u);
  EXPECT_EQ(WriteAll(&buffer, kT0), (std::vector<uint64_t>{2, 3}));
}

TEST(ResendBuffer, NoAcknowledgementForTheTimeoutSendsEverythingAgainWithBackoff) {
  ResendBuffer buffer(seconds(5));
  buffer.Add(OneRecord(0));
  buffer.Add(OneRecord(1));
  WriteAll(&buffer, kT0);
  EXPECT_FALSE(buffer.ResendIfOverdue(kT0 + seconds(4)));
  EXPECT_TRUE(buffer.ResendIfOverdue(kT0 + seconds(5)));
  EXPECT_EQ(WriteAll(&buffer, kT0 + seconds(5)), (std::vector<uint64_t>{1, 2}));
  // The second try waits twice as long, the third four times, then eight times at most.
  EXPECT_FALSE(buffer.ResendIfOverdue(kT0 + seconds(14)));
  EXPECT_TRUE(buffer.ResendIfOverdue(kT0 + seconds(15)));
  WriteAll(&buffer, kT0 + seconds(15));
  EXPECT_FALSE(buffer.ResendIfOverdue(kT0 + seconds(34)));
  EXPECT_TRUE(buffer.ResendIfOverdue(kT0 + seconds(35)));
  WriteAll(&buffer, kT0 + seconds(35));
  EXPECT_TRUE(buffer.ResendIfOverdue(kT0 + seconds(75)));
  WriteAll(&buffer, kT0 + seconds(75));
  EXPECT_FALSE(buffer.ResendIfOverdue(kT0 + seconds(114)));
  EXPECT_TRUE(buffer.ResendIfOverdue(kT0 + seconds(115))) << "capped at 8 x 5 s";
  EXPECT_EQ(buffer.counters().timeouts, 5u);

  // An acknowledgement resets the backoff; nothing is overdue with everything acknowledged.
  WriteAll(&buffer, kT0 + seconds(115));
  buffer.Acknowledge(1, kT0 + seconds(116));
  EXPECT_FALSE(buffer.ResendIfOverdue(kT0 + seconds(120)));
  EXPECT_TRUE(buffer.ResendIfOverdue(kT0 + seconds(121)));
  WriteAll(&buffer, kT0 + seconds(121));
  buffer.Acknowledge(2, kT0 + seconds(122));
  EXPECT_FALSE(buffer.ResendIfOverdue(kT0 + seconds(1000)));
}

TEST(ResendBuffer, NothingIsOverdueWhileSomethingIsUnsent) {
  ResendBuffer buffer(seconds(1));
  buffer.Add(OneRecord(0));
  EXPECT_FALSE(buffer.ResendIfOverdue(kT0 + seconds(100))) << "unsent: the next write sends it";
}

TEST(ResendBuffer, TheFirstWatermarkAboveThisRunRenumbersLaterOnesAreRefused) {
  ResendBuffer buffer(seconds(5));
  for (uint32_t i = 0; i < 3; ++i) buffer.Add(OneRecord(i));
  WriteAll(&buffer, kT0);
  // A replay that holds 40 batches of an earlier run of this actor id.
  EXPECT_EQ(buffer.Acknowledge(40, kT0), WatermarkOutcome::kRenumbered);
  EXPECT_EQ(WriteAll(&buffer, kT0), (std::vector<uint64_t>{41, 42, 43}));
  EXPECT_EQ(buffer.Add(OneRecord(3)), 44u);
  EXPECT_EQ(buffer.Acknowledge(42, kT0), WatermarkOutcome::kApplied);
  EXPECT_EQ(buffer.size(), 2u);

  // 43 was written, 44 not yet: a watermark of 44 or more acknowledges what no replay has.
  EXPECT_EQ(buffer.Acknowledge(44, kT0), WatermarkOutcome::kRefused);
  EXPECT_EQ(buffer.Acknowledge(1000000, kT0), WatermarkOutcome::kRefused);
  EXPECT_EQ(buffer.size(), 2u) << "nothing freed by a refused watermark";
  EXPECT_EQ(buffer.watermark(), 42u);
  EXPECT_EQ(buffer.counters().refused_watermarks, 2u);
  EXPECT_EQ(WriteAll(&buffer, kT0), (std::vector<uint64_t>{44}));

  // A new replay may again hold more than this run wrote.
  buffer.OnReaderMatched();
  EXPECT_EQ(buffer.Acknowledge(100, kT0), WatermarkOutcome::kRenumbered);
  EXPECT_EQ(WriteAll(&buffer, kT0), (std::vector<uint64_t>{101, 102}));
}

TEST(ResendBuffer, RejectsANonPositiveTimeout) {
  EXPECT_THROW(ResendBuffer(seconds(0)), std::invalid_argument);
}

}  // namespace
}  // namespace socnav::actors
