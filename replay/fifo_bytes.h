#pragma once
// Byte strings in first-in, first-out order, stored end to end in blocks of a fixed size (a string
// longer than a block gets a block of its own). A store that turns over at a steady size reuses
// the block its oldest strings emptied for its newest, so it stops allocating, and it holds its
// strings with no allocation or padding of their own. The "model" table keeps its imagined
// transitions in one. Not thread-safe.

#include <cstddef>
#include <deque>
#include <memory_resource>
#include <optional>
#include <string_view>

namespace socnav::replay {

class FifoBytes {
 public:
  static constexpr std::size_t kDefaultBlockBytes = std::size_t{1} << 20;

  // Blocks of `block_bytes` (> 0) from `upstream`, which must outlive the store; throws
  // std::invalid_argument on 0.
  explicit FifoBytes(std::size_t block_bytes = kDefaultBlockBytes,
                     std::pmr::memory_resource* upstream = std::pmr::new_delete_resource());
  ~FifoBytes();
  FifoBytes(const FifoBytes&) = delete;
  FifoBytes& operator=(const FifoBytes&) = delete;

  // Appends a copy of `bytes`; returns the stored copy, valid until PopFront drops it.
  std::string_view PushBack(std::string_view bytes);
  // Drops the oldest string; throws std::logic_error when there is none.
  void PopFront();

  // Strings held.
  std::size_t size() const { return strings_; }
  // Bytes of the blocks held, the spare one included.
  std::size_t block_bytes_held() const { return held_; }

 private:
  struct Block {
    char* data = nullptr;
    std::size_t capacity = 0;
    std::size_t used = 0;
    std::size_t strings = 0;
  };

  // A block of at least `bytes` bytes: the spare one when it is large enough, else a new one.
  Block TakeBlock(std::size_t bytes);
  // Keeps an emptied block as the spare (a block of block_bytes_ when there is none yet) or
  // gives it back to upstream.
  void Retire(Block block);

  std::size_t block_bytes_;
  std::pmr::memory_resource* upstream_;
  std::deque<Block> blocks_;  // oldest first; strings are appended to the last
  std::optional<Block> spare_;
  std::size_t strings_ = 0;
  std::size_t held_ = 0;
};

}  // namespace socnav::replay
