#pragma once
// A reader for high-rate streams that a consumer thread takes from a pass at a time. A consumer
// waiting on a waitset is woken once per arriving sample, which on a busy machine costs more
// than receiving the sample. Here a DATA_AVAILABLE listener (on Cyclone's receive thread) only
// rings a doorbell: a pass starts with the first sample and then lingers (1 ms by default) unless
// a full take arrives sooner, so 40 k samples/s cost about 1 k wake-ups per second. Samples wait
// in the reader itself, so its QoS (KEEP_ALL with resource limits) still holds writers back.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>

#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/reader.h"
#include "common/dds/topic.h"

namespace socnav::common::dds {

template <class T>
class BatchingReader {
 public:
  // Creates a reader on `topic` with `qos` and its doorbell listener; throws DdsError.
  BatchingReader(const Participant& participant, const Topic<T>& topic, const Qos& qos,
                 std::chrono::nanoseconds linger = std::chrono::milliseconds(1))
      : reader_(participant, topic, qos), linger_(linger) {
    dds_listener_t* listener = dds_create_listener(this);
    dds_lset_data_available(listener, &BatchingReader::OnDataAvailable);
    const dds_return_t rc = dds_set_listener(reader_.handle(), listener);
    dds_delete_listener(listener);
    Check(rc, "dds_set_listener");
  }
  // Removes the listener (waiting for a call in progress) before the doorbell goes.
  ~BatchingReader() { dds_set_listener(reader_.handle(), nullptr); }
  BatchingReader(const BatchingReader&) = delete;
  BatchingReader& operator=(const BatchingReader&) = delete;

  // Takes what the reader holds into `out` (at most out.capacity() samples, oldest first), or
  // when it holds nothing waits up to `timeout` for a first sample, then up to the linger time
  // for out.capacity() of them, and takes those; the count taken (0: nothing arrived). Taking
  // into caller-owned samples reuses their sequences' storage. One consumer thread.
  std::size_t Pop(std::chrono::nanoseconds timeout, Samples<T>& out) {
    if (reader_.Take(out) > 0) return out.size();
    {
      std::unique_lock<std::mutex> lock(mu_);
      full_pass_ = out.capacity();
      if (ring_.wait_for(lock, timeout, [this] { return arrived_ > 0; })) {
        ring_.wait_for(lock, linger_, [this] { return arrived_ >= full_pass_; });
      }
      arrived_ = 0;
    }
    return reader_.Take(out);
  }

  // The number of writers matched now.
  uint32_t MatchedWriters() const { return reader_.MatchedWriters(); }

  // Waits until at least `count` writers are matched; false after `timeout`.
  bool WaitForMatch(uint32_t count, std::chrono::nanoseconds timeout) const {
    return reader_.WaitForMatch(count, timeout);
  }

  dds_entity_t handle() const { return reader_.handle(); }

 private:
  static void OnDataAvailable(dds_entity_t, void* arg) {
    auto* self = static_cast<BatchingReader*>(arg);
    bool ring = false;
    {
      std::lock_guard<std::mutex> lock(self->mu_);
      ++self->arrived_;
      ring = self->arrived_ == 1 || self->arrived_ == self->full_pass_;
    }
    if (ring) self->ring_.notify_one();
  }

  Reader<T> reader_;
  const std::chrono::nanoseconds linger_;
  std::mutex mu_;
  std::condition_variable ring_;
  std::size_t arrived_ = 0;    // listener calls since the last pass began taking; mu_
  std::size_t full_pass_ = 1;  // arrivals that end a pass's linger; mu_
};

}  // namespace socnav::common::dds
