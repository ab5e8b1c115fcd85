// replay::EncodeImagined / DecodeImagined: bit-exact round trips at the default and odd shapes,
// and malformed bytes rejected with an ImaginedCodecError that names the field.

#include "replay/imagined_codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>

namespace socnav::replay {
namespace {

ImaginedTransitionData RandomItem(const StackShape& shape, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
  ImaginedTransitionData item;
  item.stack.resize(shape.voxels());
  item.next_stack.resize(shape.voxels());
  for (uint8_t& v : item.stack) v = rng() % 29 == 0;  // ~3 % set, as obstacle maps
  for (uint8_t& v : item.next_stack) v = rng() % 2;
  item.velocity = {unit(rng), unit(rng)};
  item.goal = {unit(rng), unit(rng)};
  item.action = {unit(rng), unit(rng)};
  item.reward = 20.0f * unit(rng);
  item.next_velocity = {unit(rng), unit(rng)};
  item.next_goal = {unit(rng), unit(rng)};
  item.terminal = seed % 2 == 1;
  return item;
}

void ExpectSame(const ImaginedTransitionData& a, const ImaginedTransitionData& b) {
  EXPECT_EQ(a.stack, b.stack);
  EXPECT_EQ(a.next_stack, b.next_stack);
  EXPECT_EQ(a.velocity, b.velocity);
  EXPECT_EQ(a.goal, b.goal);
  EXPECT_EQ(a.action, b.action);
  EXPECT_EQ(a.reward, b.reward);
  EXPECT_EQ(a.next_velocity, b.next_velocity);
  EXPECT_EQ(a.next_goal, b.next_goal);
  EXPECT_EQ(a.terminal, b.terminal);
}

// Runs `f` and returns the ImaginedCodecError's message; fails the test when none is thrown.
template <class F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const ImaginedCodecError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no ImaginedCodecError";
  return "";
}

TEST(ImaginedCodec, DefaultShapeRoundTripIsBitExactAndPacked) {
  const StackShape shape{10, 80, 160};
  EXPECT_EQ(EncodedImaginedSize(shape), 2u * 16000 + 11 * 4 + 1);
  for (uint32_t seed = 1; seed <= 3; ++seed) {
    const ImaginedTransitionData item = RandomItem(shape, seed);
    const std::string bytes = EncodeImagined(shape, item);
    ASSERT_EQ(bytes.size(), EncodedImaginedSize(shape));
    ExpectSame(DecodeImagined(shape, bytes), item);
    EXPECT_EQ(EncodeImagined(shape, DecodeImagined(shape, bytes)), bytes);
  }
}

TEST(ImaginedCodec, OddShapesRoundTrip) {
  for (const StackShape shape :
       {StackShape{1, 1, 1}, StackShape{3, 5, 7}, StackShape{2, 9, 13}, StackShape{1, 4, 4}}) {
    const ImaginedTransitionData item = RandomItem(shape, static_cast<uint32_t>(shape.voxels()));
    const std::string bytes = EncodeImagined(shape, item);
    EXPECT_EQ(bytes.size(), 2 * ((shape.voxels() + 7) / 8) + 45) << shape.voxels();
    ExpectSame(DecodeImagined(shape, bytes), item);
  }
}

TEST(ImaginedCodec, AnyNonZeroVoxelIsAOneAndTheLayoutIsLittleEndian) {
  const StackShape shape{1, 3, 3};  // 9 voxels: 2 bytes per stack
  ImaginedTransitionData item = RandomItem(shape, 7);
  item.stack = {0, 7, 0, 0, 0, 0, 0, 0, 255};
  item.reward = 1.0f;  // 0x3f800000
  const std::string bytes = EncodeImagined(shape, item);
  EXPECT_EQ(static_cast<uint8_t>(bytes[0]), 0x02);  // voxel 1 is bit 1 of byte 0
  EXPECT_EQ(static_cast<uint8_t>(bytes[1]), 0x01);  // voxel 8 is bit 0 of byte 1
  const std::size_t reward_at = 4 + 6 * 4;          // after both stacks and 3 pairs
  EXPECT_EQ(bytes.substr(reward_at, 4), std::string("\x00\x00\x80\x3f", 4));
  EXPECT_EQ(DecodeImagined(shape, bytes).stack, (std::vector<uint8_t>{0, 1, 0, 0, 0, 0, 0, 0, 1}));
}

TEST(ImaginedCodec, WrongSizesAreRejectedNamingTheField) {
  const StackShape shape{2, 4, 5};
  ImaginedTransitionData item = RandomItem(shape, 3);
  const std::string bytes = EncodeImagined(shape, item);
  const std::string short_data = ErrorOf([&] { DecodeImagined(shape, bytes.substr(1)); });
  EXPECT_EQ(short_data.rfind("size:", 0), 0u) << short_data;
  EXPECT_NE(short_data.find("data has " + std::to_string(bytes.size() - 1) + " bytes"),
            std::string::npos)
      << short_data;
  const std::string other_shape = ErrorOf([&] { DecodeImagined(StackShape{2, 4, 6}, bytes); });
  EXPECT_NE(other_shape.find("2 x 4 x 6"), std::string::npos) << other_shape;

  item.next_stack.pop_back();
  const std::string stack = ErrorOf([&] { EncodeImagined(shape, item); });
  EXPECT_NE(stack.find("next_stack has 39 bytes"), std::string::npos) << stack;
}

TEST(ImaginedCodec, NonFiniteNumbersAreRejectedNamingTheField) {
  const StackShape shape{1, 4, 4};
  ImaginedTransitionData item = RandomItem(shape, 5);
  item.reward = std::numeric_limits<float>::quiet_NaN();
  const std::string encode = ErrorOf([&] { EncodeImagined(shape, item); });
  EXPECT_EQ(encode.rfind("non_finite:", 0), 0u) << encode;
  EXPECT_NE(encode.find("reward"), std::string::npos) << encode;

  item.reward = 0.5f;
  std::string bytes = EncodeImagined(shape, item);
  // next_goal[1] is the last float, just before the terminal flag.
  const float inf = std::numeric_limits<float>::infinity();
  std::memcpy(&bytes[bytes.size() - 5], &inf, 4);
  const std::string decode = ErrorOf([&] { DecodeImagined(shape, bytes); });
  EXPECT_NE(decode.find("next_goal[1] is inf"), std::string::npos) << decode;
}

TEST(ImaginedCodec, PaddingBitsAndBadFlagsAreRejected) {
  const StackShape shape{1, 3, 3};
  const ImaginedTransitionData item = RandomItem(shape, 2);
  std::string padded = EncodeImagined(shape, item);
  padded[1] = static_cast<char>(padded[1] | 0x80);  // bit 15 of a 9-voxel stack
  const std::string padding = ErrorOf([&] { DecodeImagined(shape, padded); });
  EXPECT_EQ(padding.rfind("padding:", 0), 0u) << padding;
  EXPECT_NE(padding.find("stack"), std::string::npos) << padding;

  std::string flagged = EncodeImagined(shape, item);
  flagged.back() = '\2';
  const std::string flag = ErrorOf([&] { DecodeImagined(shape, flagged); });
  EXPECT_NE(flag.find("terminal is 2"), std::string::npos) << flag;
}

}  // namespace
}  // namespace socnav::replay
