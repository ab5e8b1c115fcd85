#include "replay/imagined_codec.h"

#include <cmath>
#include <cstring>

namespace socnav::replay {
namespace {

// Velocity, goal, action (2 each), reward, next velocity, next goal (2 each), then the flag.
constexpr std::size_t kTrailerBytes = 11 * sizeof(float) + 1;

std::size_t PackedBytes(const StackShape& shape) { return (shape.voxels() + 7) / 8; }

std::string ShapeText(const StackShape& shape) {
  return std::to_string(shape.frames) + " x " + std::to_string(shape.rows) + " x " +
         std::to_string(shape.cols);
}

// Throws unless `value` is finite; `field` (with `index` when >= 0) names it.
void CheckFinite(const char* verb, const char* field, int index, float value) {
  if (std::isfinite(value)) return;
  std::string name = field;
  if (index >= 0) name += "[" + std::to_string(index) + "]";
  throw ImaginedCodecError(std::string("non_finite: imagined item ") + verb + ": " + name + " is " +
                           std::to_string(value));
}

// Appends the voxels of `stack` one bit each, voxel i at bit i % 8 of byte i / 8.
void PackStack(const StackShape& shape, const char* field, const std::vector<uint8_t>& stack,
               std::string* out) {
  if (stack.size() != shape.voxels()) {
    throw ImaginedCodecError("size: imagined item encode: " + std::string(field) + " has " +
                             std::to_string(stack.size()) + " bytes; a " + ShapeText(shape) +
                             " stack needs " + std::to_string(shape.voxels()));
  }
  const std::size_t begin = out->size();
  out->resize(begin + PackedBytes(shape), '\0');
  char* bytes = out->data() + begin;
  for (std::size_t i = 0; i < stack.size(); ++i) {
    if (stack[i] != 0) bytes[i / 8] = static_cast<char>(bytes[i / 8] | (1u << (i % 8)));
  }
}

void PutFloat(const char* field, int index, float value, std::string* out) {
  CheckFinite("encode", field, index, value);
  uint32_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  for (int b = 0; b < 4; ++b) out->push_back(static_cast<char>((bits >> (8 * b)) & 0xffu));
}

void PutPair(const char* field, const std::array<float, 2>& v, std::string* out) {
  PutFloat(field, 0, v[0], out);
  PutFloat(field, 1, v[1], out);
}

// Reads the encoded fields in order from `bytes` (whose size was checked).
class Cursor {
 public:
  explicit Cursor(std::string_view bytes) : bytes_(bytes) {}

  // Unpacks one stack; throws when a padding bit past the last voxel is set.
  std::vector<uint8_t> Stack(const StackShape& shape, const char* field) {
    const std::size_t voxels = shape.voxels();
    const std::size_t packed = PackedBytes(shape);
    const auto* in = reinterpret_cast<const uint8_t*>(bytes_.data()) + pos_;
    std::vector<uint8_t> stack(voxels);
    for (std::size_t i = 0; i < voxels; ++i) stack[i] = (in[i / 8] >> (i % 8)) & 1u;
    if (voxels % 8 != 0 && (in[packed - 1] >> (voxels % 8)) != 0) {
      throw ImaginedCodecError("padding: imagined item decode: " + std::string(field) +
                               " has bits set past its " + std::to_string(voxels) +
                               " voxels; it was not encoded for a " + ShapeText(shape) + " stack");
    }
    pos_ += packed;
    return stack;
  }

  float Float(const char* field, int index) {
    uint32_t bits = 0;
    for (int b = 0; b < 4; ++b) {
      bits |= uint32_t{static_cast<uint8_t>(bytes_[pos_ + b])} << (8 * b);
    }
    pos_ += 4;
    float value = 0.0f;
    std::memcpy(&value, &bits, sizeof value);
    CheckFinite("decode", field, index, value);
    return value;
  }

  std::array<float, 2> Pair(const char* field) {
    const float a = Float(field, 0);
    return {a, Float(field, 1)};
  }

  bool Flag(const char* field) {
    const auto v = static_cast<uint8_t>(bytes_[pos_++]);
    if (v > 1) {
      throw ImaginedCodecError("flag: imagined item decode: " + std::string(field) + " is " +
                               std::to_string(v) + "; it must be 0 or 1");
    }
    return v == 1;
  }

 private:
  std::string_view bytes_;
  std::size_t pos_ = 0;
};

}  // namespace

std::size_t EncodedImaginedSize(const StackShape& shape) {
  return 2 * PackedBytes(shape) + kTrailerBytes;
}

std::string EncodeImagined(const StackShape& shape, const ImaginedTransitionData& item) {
  std::string out;
  out.reserve(EncodedImaginedSize(shape));
  PackStack(shape, "stack", item.stack, &out);
  PackStack(shape, "next_stack", item.next_stack, &out);
  PutPair("velocity", item.velocity, &out);
  PutPair("goal", item.goal, &out);
  PutPair("action", item.action, &out);
  PutFloat("reward", -1, item.reward, &out);
  PutPair("next_velocity", item.next_velocity, &out);
  PutPair("next_goal", item.next_goal, &out);
  out.push_back(item.terminal ? '\1' : '\0');
  return out;
}

ImaginedTransitionData DecodeImagined(const StackShape& shape, std::string_view bytes) {
  const std::size_t expected = EncodedImaginedSize(shape);
  if (bytes.size() != expected) {
    throw ImaginedCodecError("size: imagined item decode: data has " +
                             std::to_string(bytes.size()) + " bytes; an item of " +
                             ShapeText(shape) + " stacks has " + std::to_string(expected));
  }
  Cursor in(bytes);
  ImaginedTransitionData item;
  item.stack = in.Stack(shape, "stack");
  item.next_stack = in.Stack(shape, "next_stack");
  item.velocity = in.Pair("velocity");
  item.goal = in.Pair("goal");
  item.action = in.Pair("action");
  item.reward = in.Float("reward", -1);
  item.next_velocity = in.Pair("next_velocity");
  item.next_goal = in.Pair("next_goal");
  item.terminal = in.Flag("terminal");
  return item;
}

}  // namespace socnav::replay
