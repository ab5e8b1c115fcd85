#pragma once
// A durable, append-only, payload-agnostic log: numbered segment files of bounded size in one
// directory, segment-<20 digits>.log. A segment is a 16-byte header ("SNAVSEG\0", u32 version 1,
// u32 0) then records, each
//   u32 magic 0x9E3779B9 | u32 length | u32 CRC-32 (zlib) of length bytes + payload | payload
// (little-endian). Opening replays every record in order. A torn tail of the last segment (bytes
// after its last valid record that hold no valid record) is cut off with a warning and appending
// goes on after it; an unreadable record followed by a valid one is skipped, counted, and
// reading resyncs at the next valid record; a file that is not a segment is an error naming it,
// and nothing is truncated then. Not thread-safe: the owner locks.

#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace socnav::replay {

// An I/O failure or a file in the log directory that is not a segment; what() names the file.
class SegmentLogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct SegmentLogOptions {
  std::string directory;
  uint64_t segment_bytes = 64ull << 20;  // a new segment starts before a record would pass this
  bool fsync = true;                     // fdatasync after every Append (and in Sync)
  // When set, its result is written as the first record of every segment this log starts (a
  // snapshot of state that lets older segments be deleted).
  std::function<std::string()> segment_preamble;
};

// Where a record lies.
struct LogPosition {
  uint64_t segment = 0;
  uint64_t offset = 0;  // of its magic, in bytes from the start of the file
};

struct RecoveryReport {
  uint64_t segments = 0;         // segment files read
  uint64_t records = 0;          // records delivered
  uint64_t corrupt_records = 0;  // unreadable records skipped (valid ones follow them)
  uint64_t torn_tail_bytes = 0;  // bytes cut off the end of the last segment
  std::vector<std::string> warnings;
};

struct SegmentLogCounters {
  uint64_t appends = 0;  // records written by this process (preambles included)
  uint64_t bytes = 0;    // record bytes written by this process
  uint64_t fsyncs = 0;
  uint64_t segments = 0;  // segment files present
  uint64_t segments_created = 0;
  uint64_t segments_deleted = 0;
};

class SegmentLog {
 public:
  using ReplayFn = std::function<void(const LogPosition& where, std::string_view payload)>;

  // Opens the log in options.directory (created if missing), passes every stored record to
  // `replay` in order and fills `report`; throws SegmentLogError on I/O errors or foreign files.
  static std::unique_ptr<SegmentLog> Open(const SegmentLogOptions& options, const ReplayFn& replay,
                                          RecoveryReport* report);
  ~SegmentLog();
  SegmentLog(const SegmentLog&) = delete;
  SegmentLog& operator=(const SegmentLog&) = delete;

  // Writes one record (starting a new segment when this one is full) and returns once it is
  // written and, with options.fsync, on disk. Throws SegmentLogError when it cannot.
  LogPosition Append(std::string_view payload);

  // Writes one record as Append does, but only the next Sync (or the start of a new segment)
  // makes it durable: a group of records then costs one fsync.
  LogPosition AppendUnsynced(std::string_view payload);

  // Puts every record written so far on disk (with options.fsync; nothing to do when none is
  // pending). Throws SegmentLogError when it cannot.
  void Sync();

  // Deletes the segments numbered below `segment`, except the one being appended to; returns
  // how many went.
  std::size_t DeleteSegmentsBefore(uint64_t segment);

  // The segment the next record goes to unless it starts a new one.
  uint64_t active_segment() const { return active_; }
  const SegmentLogCounters& counters() const { return counters_; }

  // The file of segment `index` in `directory`.
  static std::string SegmentPath(const std::string& directory, uint64_t index);

 private:
  explicit SegmentLog(const SegmentLogOptions& options);
  void OpenForAppend(uint64_t index, uint64_t size);
  void StartSegment(uint64_t index);
  void WriteRecord(std::string_view payload);
  void CloseActive();

  SegmentLogOptions options_;
  std::deque<uint64_t> segments_;  // present, ascending
  uint64_t active_ = 0;
  uint64_t active_size_ = 0;
  int fd_ = -1;            // the active segment, or -1 before the first
  bool unsynced_ = false;  // records written to fd_ since its last fdatasync
  SegmentLogCounters counters_;
};

}  // namespace socnav::replay
