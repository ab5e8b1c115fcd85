#pragma once
// The paper's Fig. 5 for the learned model: per held-out sample, one row of three panels, the
// history (the stack's frames overlaid, older frames darker grey, as sim::RenderMapStackPng),
// the true next map and the predicted next map (occupancy probability as grey), separated by
// 2 px blue gaps. No LibTorch here.

#include <cstdint>
#include <string>
#include <vector>

#include "replay/imagined_codec.h"

namespace socnav::modelserver {

struct FigureSample {
  std::vector<uint8_t> history;  // frames·rows·cols 0/1, frame-major, newest last
  std::vector<uint8_t> truth;    // rows·cols 0/1: the newest map after the step
  std::vector<float> predicted;  // rows·cols in [0, 1]
};

// Writes the figure of `samples` (each of `shape`) as a PNG, `scale` px per map pixel, to
// `path` through a temporary file beside it, creating its folder. Throws std::invalid_argument
// naming the sample and field of a wrong size (or no samples), std::runtime_error when the file
// cannot be written.
void WriteModelFigure(const std::vector<FigureSample>& samples, const replay::StackShape& shape,
                      const std::string& path, int scale = 2);

}  // namespace socnav::modelserver
