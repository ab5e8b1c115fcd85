#include "actors/resend_buffer.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace socnav::actors {

ResendBuffer::ResendBuffer(std::chrono::nanoseconds timeout) : timeout_(timeout) {
  if (timeout.count() <= 0) throw std::invalid_argument("ResendBuffer: the timeout must be > 0");
}

uint64_t ResendBuffer::Add(std::vector<common::StepRecord> records) {
  buffer_.push_back({next_sequence_++, std::move(records)});
  return buffer_.back().sequence;
}

WatermarkOutcome ResendBuffer::Acknowledge(uint64_t mark, SteadyTime now) {
  if (mark > max_written_) {
    if (!believe_ahead_) {
      ++counters_.refused_watermarks;
      return WatermarkOutcome::kRefused;
    }
    // A replay that stored batches of an earlier run of this actor id drops everything at or
    // below `mark` as a duplicate, so what is buffered goes again numbered after it.
    believe_ahead_ = false;
    uint64_t sequence = mark;
    for (PendingBatch& p : buffer_) p.sequence = ++sequence;
    next_sequence_ = sequence + 1;
    sent_upto_ = max_written_ = mark;
    watermark_ = mark;
    last_progress_ = now;
    return WatermarkOutcome::kRenumbered;
  }
  believe_ahead_ = false;
  const std::size_t before = buffer_.size();
  while (!buffer_.empty() && buffer_.front().sequence <= mark) buffer_.pop_front();
  if (buffer_.size() < before) {
    last_progress_ = now;
    backoff_ = 1;
  }
  sent_upto_ = std::max(sent_upto_, mark);
  watermark_ = std::max(watermark_, mark);
  return WatermarkOutcome::kApplied;
}

void ResendBuffer::OnReaderMatched() {
  believe_ahead_ = true;
  if (!buffer_.empty()) sent_upto_ = buffer_.front().sequence - 1;
}

bool ResendBuffer::ResendIfOverdue(SteadyTime now) {
  if (buffer_.empty() || sent_upto_ < buffer_.back().sequence) return false;
  if (now - last_progress_ < timeout_ * backoff_) return false;
  sent_upto_ = buffer_.front().sequence - 1;
  backoff_ = std::min(backoff_ * 2, kMaxBackoff);
  last_progress_ = now;
  ++counters_.timeouts;
  return true;
}

void ResendBuffer::MarkWritten(uint64_t sequence, SteadyTime now) {
  if (sequence <= max_written_) {
    ++counters_.resent;
  } else {
    ++counters_.sent;
    max_written_ = sequence;
  }
  sent_upto_ = sequence;
  last_progress_ = now;
}

}  // namespace socnav::actors
