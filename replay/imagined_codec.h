#pragma once
// The bytes of one imagined transition in the "model" table (ImaginedItem::data, the wire's
// ImaginedTransition::data): both F x rows x cols 0/1 stacks bit-packed (a stack is 16 KB at the
// default sizes instead of 128 KB), then velocity, goal, action, reward, next velocity, next
// goal and the terminal flag. Both stacks are stored whole: the next stack's older frames are
// the obs frames warped by the ego motion, not a copy of them. Little-endian, fixed layout.

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace socnav::replay {

// Stack dimensions every item of one run shares (config map.frames, map.rows, map.cols).
struct StackShape {
  uint32_t frames = 0;
  uint32_t rows = 0;
  uint32_t cols = 0;
  std::size_t voxels() const { return std::size_t{frames} * rows * cols; }
};

// One imagined transition, decoded. Stacks hold shape.voxels() bytes of 0 or 1, frame-major,
// the newest frame last.
struct ImaginedTransitionData {
  std::vector<uint8_t> stack;
  std::vector<uint8_t> next_stack;
  std::array<float, 2> velocity{};  // normalized, as the policy sees them
  std::array<float, 2> goal{};
  std::array<float, 2> action{};  // in [-1, 1]
  float reward = 0.0f;
  std::array<float, 2> next_velocity{};
  std::array<float, 2> next_goal{};
  bool terminal = false;
};

// What is wrong with bytes that do not decode (names the field). what() starts with a stable
// kind and ':' ("size", "non_finite", "padding", "flag") so a receiver can count drops per kind.
class ImaginedCodecError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The encoded size of one item of `shape`.
std::size_t EncodedImaginedSize(const StackShape& shape);

// Encodes `item` (stacks of shape.voxels() bytes; any non-zero byte is a 1); throws
// ImaginedCodecError on a stack of another size or a non-finite number.
std::string EncodeImagined(const StackShape& shape, const ImaginedTransitionData& item);

// Decodes bytes made by EncodeImagined for `shape`; throws ImaginedCodecError on a wrong size or
// a non-finite number, so malformed items can be dropped and counted.
ImaginedTransitionData DecodeImagined(const StackShape& shape, std::string_view bytes);

}  // namespace socnav::replay
