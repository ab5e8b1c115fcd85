#pragma once
// The type-independent part of Reader<T>: the reader entity and a waitset on "any data".

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <string>

#include "common/dds/entity.h"

namespace socnav::common::dds {

class ReaderCore {
 public:
  // Creates a reader of `topic` with `qos` on `participant`, and its data waitset; throws
  // DdsError naming `topic_name`.
  ReaderCore(dds_entity_t participant, dds_entity_t topic, const dds_qos_t* qos,
             const std::string& topic_name);

  // Blocks until the reader holds at least one sample or `timeout` passes; true if it does.
  bool WaitForData(std::chrono::nanoseconds timeout) const;

  // dds_take of at most `max` samples into `buf` (buf[0] == nullptr: a loan); the count taken.
  uint32_t Take(void** buf, dds_sample_info_t* infos, uint32_t max) const;

  dds_entity_t handle() const { return reader_.handle(); }

 private:
  Entity reader_;
  Entity condition_;  // a read condition on every sample state (child of reader_)
  Entity waitset_;    // holds condition_
};

}  // namespace socnav::common::dds
