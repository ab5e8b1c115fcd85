#pragma once
// Ownership of one DDS entity handle: deleted (with its children) when the owner goes.

#include <dds/dds.h>

namespace socnav::common::dds {

class Entity {
 public:
  Entity() = default;
  // Takes ownership of `handle` (> 0).
  explicit Entity(dds_entity_t handle) : handle_(handle) {}
  ~Entity() { Reset(); }
  Entity(Entity&& other) noexcept : handle_(other.handle_) { other.handle_ = 0; }
  Entity& operator=(Entity&& other) noexcept {
    if (this != &other) {
      Reset();
      handle_ = other.handle_;
      other.handle_ = 0;
    }
    return *this;
  }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;

  // The DDS handle, for calls the wrappers do not cover; 0 when empty.
  dds_entity_t handle() const { return handle_; }

 private:
  // Deletes the entity; an already deleted one (its parent went first) is not an error here.
  void Reset() {
    if (handle_ > 0) dds_delete(handle_);
    handle_ = 0;
  }

  dds_entity_t handle_ = 0;
};

}  // namespace socnav::common::dds
