#pragma once
// A memory resource over new/delete that counts what it has handed out and not got back, for
// tests of what the replay's stores take from upstream.

#include <cstddef>
#include <memory_resource>

namespace socnav::replay::testing_memory {

class CountingResource : public std::pmr::memory_resource {
 public:
  // Bytes handed out and not given back.
  std::size_t held() const { return held_; }
  // Allocations ever.
  std::size_t allocations() const { return allocations_; }

 private:
  void* do_allocate(std::size_t bytes, std::size_t alignment) override {
    held_ += bytes;
    ++allocations_;
    return std::pmr::new_delete_resource()->allocate(bytes, alignment);
  }
  void do_deallocate(void* p, std::size_t bytes, std::size_t alignment) override {
    held_ -= bytes;
    std::pmr::new_delete_resource()->deallocate(p, bytes, alignment);
  }
  bool do_is_equal(const std::pmr::memory_resource& other) const noexcept override {
    return this == &other;
  }

  std::size_t held_ = 0;
  std::size_t allocations_ = 0;
};

}  // namespace socnav::replay::testing_memory
