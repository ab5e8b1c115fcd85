#pragma once
// Event files read back (tests, checks of a run): every record's framing CRCs checked and its
// tensorflow.Event parsed (idl/tensorboard.proto), as EventWriter wrote them.

#include <cstdint>
#include <string>
#include <vector>

#include "idl/tensorboard.pb.h"

namespace socnav::common::tensorboard {

// One scalar of an event file.
struct ScalarEvent {
  std::string tag;
  int64_t step = 0;
  float value = 0.0f;
};

// The events of the file at `path`, in file order. Throws std::runtime_error naming the file
// when it cannot be read, and the file, the record index and the fault for a truncated record,
// a bad length CRC, a bad data CRC or a record that is no Event.
std::vector<tensorflow::Event> ReadEvents(const std::string& path);

// The scalar values of `events`, in order.
std::vector<ScalarEvent> ScalarsOf(const std::vector<tensorflow::Event>& events);

// The event files (events.out.tfevents.*) directly in `dir`, sorted by name; none when `dir`
// does not exist.
std::vector<std::string> EventFilesIn(const std::string& dir);

}  // namespace socnav::common::tensorboard
