#pragma once
// A reader for high-rate streams that a consumer thread takes from a pass at a time. A consumer
// waiting on a waitset is woken once per arriving sample, which on a busy machine costs more
// than receiving the sample. Here a DATA_AVAILABLE listener (on Cyclone's receive thread) takes
// each sample as it arrives, while its bytes are still in the receiving core's cache, into a
// pass buffer, and rings a doorbell; a pass starts with the first sample and then lingers (1 ms
// by default) unless the buffer fills sooner, so 40 k samples/s cost about 1 k wake-ups per
// second. The consumer gets the filled buffer by a swap. Once the buffer is full the listener
// leaves samples in the reader, so its QoS (KEEP_ALL with resource limits) still holds writers
// back.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <stdexcept>

#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/reader.h"
#include "common/dds/topic.h"
#include "common/thread_annotations.h"

namespace socnav::common::dds {

template <class T>
class BatchingReader {
 public:
  // Creates a reader on `topic` with `qos` and its listener; a pass holds at most
  // `pass_capacity` samples. Throws DdsError, or std::invalid_argument for a zero capacity.
  BatchingReader(const Participant& participant, const Topic<T>& topic, const Qos& qos,
                 std::size_t pass_capacity = 256,
                 std::chrono::nanoseconds linger = std::chrono::milliseconds(1))
      : reader_(participant, topic, qos),
        linger_(linger),
        filling_(CheckedCapacity(pass_capacity)),
        pass_(pass_capacity) {
    dds_listener_t* listener = dds_create_listener(this);
    dds_lset_data_available(listener, &BatchingReader::OnDataAvailable);
    const dds_return_t rc = dds_set_listener(reader_.handle(), listener);
    dds_delete_listener(listener);
    Check(rc, "dds_set_listener");
  }
  // Removes the listener (waiting for a call in progress) before the buffers go.
  ~BatchingReader() { dds_set_listener(reader_.handle(), nullptr); }
  BatchingReader(const BatchingReader&) = delete;
  BatchingReader& operator=(const BatchingReader&) = delete;

  // The next pass: what has arrived (oldest first), or when nothing has, what arrives within
  // `timeout` of waiting for a first sample and then up to the linger time for a full pass;
  // empty when nothing arrived. Valid until the next Pop, whose storage it reuses. One consumer
  // thread.
  const Samples<T>& Pop(std::chrono::nanoseconds timeout) {
    MutexLock lock(mu_);
    // Samples stay in the reader only while the pass buffer is full, so these are the oldest.
    if (filling_.size() == 0) reader_.TakeMore(filling_);
    if (filling_.size() == 0 &&
        lock.WaitFor(ring_, timeout, [this]() SOCNAV_REQUIRES(mu_) { return Arrived(); })) {
      lock.WaitFor(ring_, linger_, [this]() SOCNAV_REQUIRES(mu_) { return Full(); });
    }
    pass_.Swap(filling_);
    filling_.Clear();
    return pass_;
  }

  // The most samples one pass holds.
  std::size_t pass_capacity() const { return pass_.capacity(); }

  // The number of writers matched now.
  uint32_t MatchedWriters() const { return reader_.MatchedWriters(); }

  // Waits until at least `count` writers are matched; false after `timeout`.
  bool WaitForMatch(uint32_t count, std::chrono::nanoseconds timeout) const {
    return reader_.WaitForMatch(count, timeout);
  }

  dds_entity_t handle() const { return reader_.handle(); }

 private:
  static std::size_t CheckedCapacity(std::size_t capacity) {
    if (capacity == 0) throw std::invalid_argument("BatchingReader: pass capacity must be >= 1");
    return capacity;
  }

  static void OnDataAvailable(dds_entity_t, void* arg) {
    auto* self = static_cast<BatchingReader*>(arg);
    bool ring = false;
    {
      MutexLock lock(self->mu_);
      const bool was_empty = !self->Arrived();
      if (self->reader_.TakeMore(self->filling_) > 0) ring = was_empty || self->Full();
    }
    if (ring) self->ring_.notify_one();
  }

  bool Arrived() const SOCNAV_REQUIRES(mu_) { return filling_.size() > 0; }
  bool Full() const SOCNAV_REQUIRES(mu_) { return filling_.size() == filling_.capacity(); }

  Reader<T> reader_;
  const std::chrono::nanoseconds linger_;
  Mutex mu_;
  std::condition_variable ring_;
  // Taken by the listener (or by Pop), not yet handed out.
  Samples<T> filling_ SOCNAV_GUARDED_BY(mu_);
  Samples<T> pass_;  // the consumer's, returned by Pop
};

}  // namespace socnav::common::dds
