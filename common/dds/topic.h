#pragma once
// A topic of wire type T on a participant.

#include <string>

#include "common/dds/dds_error.h"
#include "common/dds/entity.h"
#include "common/dds/participant.h"
#include "common/dds/wire_types.h"

namespace socnav::common::dds {

template <class T>
class Topic {
 public:
  // Creates topic `name` (default: the type's agreed name) of type T on `participant`; throws
  // DdsError.
  explicit Topic(const Participant& participant, const std::string& name = TopicTraits<T>::kName)
      : entity_(Check(dds_create_topic(participant.handle(), TopicTraits<T>::Descriptor(),
                                       name.c_str(), nullptr, nullptr),
                      "dds_create_topic(" + name + ")")),
        name_(name) {}

  dds_entity_t handle() const { return entity_.handle(); }
  const std::string& name() const { return name_; }

 private:
  Entity entity_;
  std::string name_;
};

}  // namespace socnav::common::dds
