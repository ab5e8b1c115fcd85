#include "replay/segment_log.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tests/support/scratch_dir.h"

namespace socnav::replay {
namespace {

namespace fs = std::filesystem;

SegmentLogOptions Options(const std::string& dir, uint64_t segment_bytes = 1 << 20) {
  SegmentLogOptions o;
  o.directory = dir;
  o.segment_bytes = segment_bytes;
  o.fsync = false;
  return o;
}

std::string Payload(int i) { return "record-" + std::to_string(i) + std::string(i % 7, '#'); }

// Opens the log, collecting every replayed payload.
std::unique_ptr<SegmentLog> Reopen(const SegmentLogOptions& options, std::vector<std::string>* out,
                                   RecoveryReport* report) {
  out->clear();
  return SegmentLog::Open(
      options, [out](const LogPosition&, std::string_view p) { out->emplace_back(p); }, report);
}

std::vector<std::string> Expected(int from, int to) {
  std::vector<std::string> out;
  for (int i = from; i < to; ++i) out.push_back(Payload(i));
  return out;
}

TEST(ReplaySegmentLog, ReopenRestoresEverythingAcrossSegments) {
  const std::string dir = test_support::ClearedDir("replay_log", "reopen");
  SegmentLogOptions options = Options(dir, 200);
  options.fsync = true;
  std::vector<std::string> got;
  RecoveryReport report;
  {
    auto log = Reopen(options, &got, &report);
    EXPECT_TRUE(got.empty());
    for (int i = 0; i < 30; ++i) log->Append(Payload(i));
    EXPECT_GT(log->counters().segments, 3u);
    EXPECT_EQ(log->counters().fsyncs, 30u);
  }
  {
    auto log = Reopen(options, &got, &report);
    EXPECT_EQ(got, Expected(0, 30));
    EXPECT_EQ(report.corrupt_records, 0u);
    EXPECT_EQ(report.torn_tail_bytes, 0u);
    EXPECT_TRUE(report.warnings.empty());
    for (int i = 30; i < 40; ++i) log->Append(Payload(i));
  }
  Reopen(options, &got, &report);
  EXPECT_EQ(got, Expected(0, 40));
}

TEST(ReplaySegmentLog, UnsyncedAppendsShareOneFsyncAcrossSegments) {
  const std::string dir = test_support::ClearedDir("replay_log", "group");
  SegmentLogOptions options = Options(dir, 200);
  options.fsync = true;
  std::vector<std::string> got;
  RecoveryReport report;
  {
    auto log = Reopen(options, &got, &report);
    for (int i = 0; i < 4; ++i) log->AppendUnsynced(Payload(i));
    EXPECT_EQ(log->counters().fsyncs, 0u);  // one segment so far: nothing synced yet
    log->Sync();
    EXPECT_EQ(log->counters().fsyncs, 1u);
    log->Sync();  // nothing pending
    EXPECT_EQ(log->counters().fsyncs, 1u);
    // Filling segments: each full one is synced before the next starts, then one Sync for the
    // last: 1 + (segments - 1) + 1 in all.
    for (int i = 4; i < 30; ++i) log->AppendUnsynced(Payload(i));
    const uint64_t segments = log->counters().segments;
    EXPECT_GT(segments, 3u);
    log->Sync();
    EXPECT_EQ(log->counters().fsyncs, segments + 1);
    EXPECT_EQ(log->counters().appends, 30u);
  }
  Reopen(options, &got, &report);
  EXPECT_EQ(got, Expected(0, 30));
}

TEST(ReplaySegmentLog, TornTailIsCutAndAppendingGoesOn) {
  const std::string dir = test_support::ClearedDir("replay_log", "torn");
  const SegmentLogOptions options = Options(dir);
  std::vector<std::string> got;
  RecoveryReport report;
  uint64_t last_offset = 0;
  {
    auto log = Reopen(options, &got, &report);
    for (int i = 0; i < 10; ++i) last_offset = log->Append(Payload(i)).offset;
  }
  const std::string path = SegmentLog::SegmentPath(dir, 0);
  const uint64_t full = fs::file_size(path);
  const uint64_t last_size = full - last_offset;
  // Cut inside the last record's magic, length, CRC and payload, and at its very end - 1.
  for (const uint64_t cut : {uint64_t{1}, uint64_t{5}, uint64_t{11}, uint64_t{12}, last_size - 1}) {
    const std::string copy = test_support::ClearedDir("replay_log", "torn_copy");
    fs::create_directories(copy);
    fs::copy_file(path, SegmentLog::SegmentPath(copy, 0));
    fs::resize_file(SegmentLog::SegmentPath(copy, 0), last_offset + cut);
    {
      auto log = Reopen(Options(copy), &got, &report);
      EXPECT_EQ(got, Expected(0, 9)) << "cut " << cut;
      EXPECT_EQ(report.torn_tail_bytes, cut);
      EXPECT_EQ(report.corrupt_records, 0u);
      EXPECT_EQ(report.warnings.size(), 1u);
      EXPECT_EQ(fs::file_size(SegmentLog::SegmentPath(copy, 0)), last_offset);
      log->Append("after");
    }
    Reopen(Options(copy), &got, &report);
    std::vector<std::string> want = Expected(0, 9);
    want.push_back("after");
    EXPECT_EQ(got, want) << "cut " << cut;
    EXPECT_EQ(report.torn_tail_bytes, 0u);
  }
}

TEST(ReplaySegmentLog, TornSegmentHeaderIsRewritten) {
  const std::string dir = test_support::ClearedDir("replay_log", "torn_header");
  std::vector<std::string> got;
  RecoveryReport report;
  { Reopen(Options(dir, 64), &got, &report)->Append(Payload(40)); }
  { Reopen(Options(dir, 64), &got, &report)->Append(Payload(41)); }  // rotates: segment 1
  fs::resize_file(SegmentLog::SegmentPath(dir, 1), 7);
  { Reopen(Options(dir, 64), &got, &report)->Append(Payload(42)); }
  EXPECT_EQ(report.torn_tail_bytes, 7u);
  Reopen(Options(dir, 64), &got, &report);
  EXPECT_EQ(got, (std::vector<std::string>{Payload(40), Payload(42)}));
}

TEST(ReplaySegmentLog, CorruptMiddleRecordIsSkippedAndCounted) {
  const std::string dir = test_support::ClearedDir("replay_log", "corrupt");
  std::vector<std::string> got;
  RecoveryReport report;
  std::vector<LogPosition> where;
  {
    auto log = Reopen(Options(dir), &got, &report);
    for (int i = 0; i < 10; ++i) where.push_back(log->Append(Payload(i)));
  }
  const std::string path = SegmentLog::SegmentPath(dir, 0);
  // Flip one byte each in record 3's payload, record 5's length and record 7's magic.
  for (const uint64_t offset : {where[3].offset + 14, where[5].offset + 4, where[7].offset}) {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(static_cast<std::streamoff>(offset));
    const char c = static_cast<char>(f.get());
    f.seekp(static_cast<std::streamoff>(offset));
    f.put(static_cast<char>(c ^ 0x20));
  }
  const uint64_t size = fs::file_size(path);
  {
    auto log = Reopen(Options(dir), &got, &report);
    EXPECT_EQ(got, (std::vector<std::string>{Payload(0), Payload(1), Payload(2), Payload(4),
                                             Payload(6), Payload(8), Payload(9)}));
    EXPECT_EQ(report.corrupt_records, 3u);
    EXPECT_EQ(report.torn_tail_bytes, 0u);
    EXPECT_EQ(fs::file_size(path), size) << "a corrupt middle record must not be truncated";
    log->Append("after");
  }
  Reopen(Options(dir), &got, &report);
  EXPECT_EQ(got.back(), "after");
  EXPECT_EQ(got.size(), 8u);
}

TEST(ReplaySegmentLog, GarbageFileIsAClearErrorAndNothingIsLost) {
  const std::string dir = test_support::ClearedDir("replay_log", "garbage");
  std::vector<std::string> got;
  RecoveryReport report;
  { Reopen(Options(dir), &got, &report)->Append(Payload(1)); }
  const std::string garbage = SegmentLog::SegmentPath(dir, 1);
  { std::ofstream(garbage, std::ios::binary) << "this is not a replay segment at all"; }
  const uint64_t first_size = fs::file_size(SegmentLog::SegmentPath(dir, 0));
  try {
    Reopen(Options(dir), &got, &report);
    FAIL() << "opened a log with a garbage segment";
  } catch (const SegmentLogError& e) {
    EXPECT_NE(std::string(e.what()).find(garbage), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not a socnav replay segment"), std::string::npos);
  }
  EXPECT_EQ(fs::file_size(garbage), 35u);
  EXPECT_EQ(fs::file_size(SegmentLog::SegmentPath(dir, 0)), first_size);
  // A short garbage file is no torn header either.
  { std::ofstream(garbage, std::ios::binary | std::ios::trunc) << "xy"; }
  EXPECT_THROW(Reopen(Options(dir), &got, &report), SegmentLogError);
  EXPECT_EQ(fs::file_size(garbage), 2u);
  fs::remove(garbage);
  Reopen(Options(dir), &got, &report);
  EXPECT_EQ(got, Expected(1, 2));
}

TEST(ReplaySegmentLog, ASegmentNumberAbove64BitsIsNamedAndNothingIsLost) {
  const std::string dir = test_support::ClearedDir("replay_log", "overflow");
  std::vector<std::string> got;
  RecoveryReport report;
  { Reopen(Options(dir), &got, &report)->Append(Payload(1)); }
  const std::string huge = dir + "/segment-99999999999999999999.log";
  { std::ofstream(huge, std::ios::binary) << "x"; }
  try {
    Reopen(Options(dir), &got, &report);
    FAIL() << "opened a log with an overflowing segment name";
  } catch (const SegmentLogError& e) {
    EXPECT_NE(std::string(e.what()).find(huge), std::string::npos) << e.what();
  }
  fs::remove(huge);
  Reopen(Options(dir), &got, &report);
  EXPECT_EQ(got, Expected(1, 2));
}

TEST(ReplaySegmentLog, PreambleStartsEverySegmentAndOldSegmentsCanGo) {
  const std::string dir = test_support::ClearedDir("replay_log", "preamble");
  SegmentLogOptions options = Options(dir, 100);
  int segments_started = 0;
  options.segment_preamble = [&] { return "preamble-" + std::to_string(segments_started++); };
  std::vector<std::string> got;
  RecoveryReport report;
  {
    auto log = Reopen(options, &got, &report);
    for (int i = 0; i < 12; ++i) log->Append(Payload(i));
    ASSERT_GE(log->active_segment(), 3u);
    EXPECT_EQ(log->DeleteSegmentsBefore(2), 2u);
    EXPECT_EQ(log->DeleteSegmentsBefore(1000), log->active_segment() - 2);
    EXPECT_EQ(log->counters().segments, 1u);
    EXPECT_EQ(log->counters().segments_deleted, log->active_segment());
  }
  Reopen(options, &got, &report);
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.front(), "preamble-" + std::to_string(segments_started - 1));
  EXPECT_EQ(got.back(), Payload(11));
}

}  // namespace
}  // namespace socnav::replay
