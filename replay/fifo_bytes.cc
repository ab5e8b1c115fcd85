#include "replay/fifo_bytes.h"

#include <algorithm>
#include <stdexcept>

namespace socnav::replay {

FifoBytes::FifoBytes(std::size_t block_bytes, std::pmr::memory_resource* upstream)
    : block_bytes_(block_bytes), upstream_(upstream) {
  if (block_bytes == 0) throw std::invalid_argument("FifoBytes: block_bytes must be > 0");
}

FifoBytes::~FifoBytes() {
  for (const Block& b : blocks_) upstream_->deallocate(b.data, b.capacity);
  if (spare_) upstream_->deallocate(spare_->data, spare_->capacity);
}

FifoBytes::Block FifoBytes::TakeBlock(std::size_t bytes) {
  if (spare_ && spare_->capacity >= bytes) {
    Block b = *spare_;
    spare_.reset();
    return b;
  }
  Block b;
  b.capacity = std::max(bytes, block_bytes_);
  b.data = static_cast<char*>(upstream_->allocate(b.capacity));
  held_ += b.capacity;
  return b;
}

void FifoBytes::Retire(Block block) {
  if (!spare_ && block.capacity == block_bytes_) {
    block.used = 0;
    block.strings = 0;
    spare_ = block;
    return;
  }
  upstream_->deallocate(block.data, block.capacity);
  held_ -= block.capacity;
}

std::string_view FifoBytes::PushBack(std::string_view bytes) {
  if (blocks_.empty() || blocks_.back().capacity - blocks_.back().used < bytes.size()) {
    if (!blocks_.empty() && blocks_.back().strings == 0) {  // the only block, emptied
      Retire(blocks_.back());
      blocks_.pop_back();
    }
    blocks_.push_back(TakeBlock(bytes.size()));
  }
  Block& b = blocks_.back();
  char* at = b.data + b.used;
  std::copy(bytes.begin(), bytes.end(), at);
  b.used += bytes.size();
  ++b.strings;
  ++strings_;
  return {at, bytes.size()};
}

void FifoBytes::PopFront() {
  if (strings_ == 0) throw std::logic_error("FifoBytes::PopFront: the store is empty");
  --strings_;
  Block& front = blocks_.front();
  if (--front.strings != 0) return;
  if (blocks_.size() == 1) {
    front.used = 0;  // the only block: strings start again at its beginning
    return;
  }
  Retire(front);
  blocks_.pop_front();
}

}  // namespace socnav::replay
