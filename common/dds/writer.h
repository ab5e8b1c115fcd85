#pragma once
// A writer of wire type T.

#include <chrono>
#include <cstdint>

#include "common/dds/dds_error.h"
#include "common/dds/entity.h"
#include "common/dds/matching.h"
#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/topic.h"

namespace socnav::common::dds {

template <class T>
class Writer {
 public:
  // Creates a writer on `topic` with `qos` (a partition in it applies); throws DdsError.
  Writer(const Participant& participant, const Topic<T>& topic, const Qos& qos)
      : entity_(Check(dds_create_writer(participant.handle(), topic.handle(), qos.get(), nullptr),
                      "dds_create_writer(" + topic.name() + ")")) {}

  // Publishes `sample` (serialized before returning, so borrowed buffers may go afterwards);
  // throws DdsError, with code() DDS_RETCODE_TIMEOUT when back-pressure outlasted the QoS's
  // max blocking time.
  void Write(const T& sample) const { Check(dds_write(handle(), &sample), "dds_write"); }

  // Sends what process-wide write batching (dds_write_set_batch) holds back; throws DdsError.
  void Flush() const { Check(dds_write_flush(handle()), "dds_write_flush"); }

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
