#pragma once
// The actor's side of "acknowledged" (the partner of replay/reorder_buffer.h): every batch it made
// stays here, under its sequence number, until the replay's Watermark covers it, and goes out
// again when a new transitions reader matches or when no acknowledgement came for a while (a
// replay whose append failed, or a lost sample, would otherwise leave the actor stalled). A
// watermark above what this run wrote is believed once per reader match, as a replay holding an
// earlier run of this actor id (the buffer is renumbered after it); after that it is a forged or
// broken one and is refused. No DDS and no clock of its own: callers pass the time. Not
// thread-safe.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <vector>

#include "common/step_record.h"

namespace socnav::actors {

using SteadyTime = std::chrono::steady_clock::time_point;

struct PendingBatch {
  uint64_t sequence = 0;
  std::vector<common::StepRecord> records;
};

enum class WatermarkOutcome {
  kApplied,     // batches at or below it freed (possibly none: an old or repeated watermark)
  kRenumbered,  // the first after a match, above this run: the buffer now follows it
  kRefused,     // above every sequence written, after the match's first: ignored
};

struct ResendCounters {
  uint64_t sent = 0;                // distinct batches written at least once
  uint64_t resent = 0;              // writes of a batch written before
  uint64_t timeouts = 0;            // resends of everything after resend_timeout
  uint64_t refused_watermarks = 0;  // WatermarkOutcome::kRefused
};

class ResendBuffer {
 public:
  // Resends after `timeout` (> 0) without an acknowledgement, doubling after each resend that
  // brings none up to kMaxBackoff times it; throws std::invalid_argument on a timeout <= 0.
  explicit ResendBuffer(std::chrono::nanoseconds timeout);

  static constexpr int kMaxBackoff = 8;

  // Buffers `records` under the next sequence number (from 1) and returns that number.
  uint64_t Add(std::vector<common::StepRecord> records);

  // Applies the replay's watermark `mark` received at `now` (see the file comment).
  WatermarkOutcome Acknowledge(uint64_t mark, SteadyTime now);

  // A transitions reader (re)matched: every buffered batch is unsent again, and the next
  // watermark may renumber the buffer.
  void OnReaderMatched();

  // When everything buffered was written, some of it is unacknowledged, and the current timeout
  // has passed since the last acknowledgement or write: every buffered batch is unsent again,
  // the timeout doubles (up to kMaxBackoff times), and true comes back.
  bool ResendIfOverdue(SteadyTime now);

  // The buffered batches not written since the last (re)send, oldest first; `write` is called
  // for each in order and returns false to stop there (that batch stays unsent). Returns how
  // many were written.
  template <typename WriteFn>
  std::size_t WriteUnsent(SteadyTime now, WriteFn write) {
    std::size_t written = 0;
    for (const PendingBatch& p : buffer_) {
      if (p.sequence <= sent_upto_) continue;
      if (!write(p)) break;
      MarkWritten(p.sequence, now);
      ++written;
    }
    return written;
  }

  std::size_t size() const { return buffer_.size(); }
  bool empty() const { return buffer_.empty(); }
  const PendingBatch& front() const { return buffer_.front(); }
  uint64_t watermark() const { return watermark_; }  // highest watermark applied
  const ResendCounters& counters() const { return counters_; }

 private:
  void MarkWritten(uint64_t sequence, SteadyTime now);

  std::chrono::nanoseconds timeout_;
  int backoff_ = 1;
  std::deque<PendingBatch> buffer_;  // every batch above the watermark, sequence order
  uint64_t next_sequence_ = 1;
  uint64_t sent_upto_ = 0;    // highest sequence written since the last (re)send
  uint64_t max_written_ = 0;  // highest sequence ever written
  uint64_t watermark_ = 0;
  bool believe_ahead_ = true;   // no watermark taken since the last reader match
  SteadyTime last_progress_{};  // the last acknowledgement that freed a batch, or write
  ResendCounters counters_;
};

}  // namespace socnav::actors
