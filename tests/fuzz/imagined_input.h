#pragma once
// The imagined target's input (imagined_fuzz.cc reads it, make_corpus.cc writes valid ones): a
// small stack shape (frames in [1, 4], rows and cols in [1, 16]) and then, as the rest of the
// input, the bytes of one item.

#include <cstdint>
#include <string>

#include "replay/imagined_codec.h"

namespace socnav::fuzz {

struct ImaginedInput {
  replay::StackShape shape;
  std::string bytes;
};

template <class IO>
void Visit(IO& io, ImaginedInput& x) {
  io.Int(x.shape.frames, 1, 4);
  io.Int(x.shape.rows, 1, 16);
  io.Int(x.shape.cols, 1, 16);
  io.Rest(x.bytes);
}

}  // namespace socnav::fuzz
