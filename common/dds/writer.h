#pragma once
// A writer of wire type T.

#include <chrono>
#include <cstdint>
#include <string>

#include "common/dds/dds_error.h"
#include "common/dds/entity.h"
#include "common/dds/matching.h"
#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/topic.h"
#include "common/thread_annotations.h"

namespace socnav::common::dds {

// When a writer puts its samples on the wire.
enum class Sending {
  kEachWrite,  // one datagram per Write, sent before Write returns
  // Samples packed into datagrams of up to MaxMessageSize, sent when one is full, when the
  // writer blocks on back-pressure, and on Flush: fewer datagrams, acknowledgements and reader
  // wake-ups per sample for a stream of samples much smaller than MaxMessageSize.
  kBatched,
};

namespace internal {

// Creates a DDS writer sending as `sending` says. Cyclone 0.10 copies a process-wide switch
// (dds_write_set_batch) into each writer it creates, so every Writer is created under one lock
// with the switch set for that writer alone.
inline dds_entity_t CreateWriter(dds_entity_t participant, dds_entity_t topic, const dds_qos_t* qos,
                                 Sending sending, const std::string& topic_name) {
  static Mutex creation;
  MutexLock lock(creation);
  const bool batched = sending == Sending::kBatched;
  if (batched) dds_write_set_batch(true);
  const dds_entity_t writer = dds_create_writer(participant, topic, qos, nullptr);
  if (batched) dds_write_set_batch(false);
  return Check(writer, "dds_create_writer(" + topic_name + ")");
}

}  // namespace internal

template <class T>
class Writer {
 public:
  // Creates a writer on `topic` with `qos` (a partition in it applies) sending as `sending`
  // says; throws DdsError.
  Writer(const Participant& participant, const Topic<T>& topic, const Qos& qos,
         Sending sending = Sending::kEachWrite)
      : entity_(internal::CreateWriter(participant.handle(), topic.handle(), qos.get(), sending,
                                       topic.name())) {}

  // Publishes `sample` (serialized before returning, so borrowed buffers may go afterwards;
  // a kBatched writer may hold it until Flush); throws DdsError, with code()
  // DDS_RETCODE_TIMEOUT when back-pressure outlasted the QoS's max blocking time.
  void Write(const T& sample) const { Check(dds_write(handle(), &sample), "dds_write"); }

  // Sends what a kBatched writer holds back (nothing for kEachWrite).
  void Flush() const { dds_write_flush(handle()); }

  // The number of readers matched now.
  uint32_t MatchedReaders() const { return dds::MatchedReaders(handle()); }

  // Waits until at least `count` readers are matched; false after `timeout`.
  bool WaitForMatch(uint32_t count, std::chrono::nanoseconds timeout) const {
    return WaitForReaders(handle(), count, timeout);
  }

  dds_entity_t handle() const { return entity_.handle(); }

 private:
  Entity entity_;
};

}  // namespace socnav::common::dds
