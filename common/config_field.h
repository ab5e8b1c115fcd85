#pragma once
// One field of a config by its dotted path, as text, for scripts (socnav-config --print-field).

#include <google/protobuf/message.h>

#include <string>

namespace socnav::common {

// The value of the field at dotted `path` (e.g. "learner.publish_every") in `message`, its
// default when unset: numbers in shortest round-trip form, bools "true"/"false", strings raw,
// enums by value name, repeated fields' values joined by ','. Throws ConfigError naming the path
// for an unknown field, a path through a non-message or repeated field, and a message-typed field.
std::string FieldText(const google::protobuf::Message& message, const std::string& path);

}  // namespace socnav::common
