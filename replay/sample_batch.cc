#include "replay/sample_batch.h"

#include <array>
#include <cmath>
#include <string>

namespace socnav::replay {
namespace {

std::string Item(std::size_t i) { return "item " + std::to_string(i); }

template <std::size_t N>
bool Finite(const std::array<float, N>& values) {
  for (const float v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

std::optional<std::string> TransitionError(const TransitionSample& s, std::size_t i,
                                           const SampleLimits& limits) {
  // Two records at least: the obs and the next obs (RebuildStacks needs both).
  if (s.frames.size() < 2 || s.frames.size() > std::size_t{limits.frames} + 1) {
    return "frames: " + Item(i) + " has " + std::to_string(s.frames.size()) +
           " records, expected 2 to " + std::to_string(limits.frames + 1);
  }
  for (std::size_t f = 0; f < s.frames.size(); ++f) {
    if (s.frames[f].scan_mm.size() != limits.beams) {
      return "scan_length: " + Item(i) + " frame " + std::to_string(f) + " has " +
             std::to_string(s.frames[f].scan_mm.size()) + " ranges, expected " +
             std::to_string(limits.beams) + " beams";
    }
    if (!Finite(s.frames[f].pose)) return "non_finite: " + Item(i) + " pose";
  }
  if (!Finite(s.obs_velocity) || !Finite(s.obs_goal) || !Finite(s.next_velocity) ||
      !Finite(s.next_goal) || !Finite(s.action) || !std::isfinite(s.reward)) {
    return "non_finite: " + Item(i) + " state, action or reward";
  }
  for (const float a : s.action) {
    if (a < -1.0f || a > 1.0f) {
      return "action_range: " + Item(i) + " action " + std::to_string(a) + " outside [-1, 1]";
    }
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> ValidateSampleBatch(const SampleBatch& batch,
                                               const SampleLimits& limits) {
  for (std::size_t i = 0; i < batch.transitions.size(); ++i) {
    if (auto reason = TransitionError(batch.transitions[i], i, limits)) return reason;
  }
  for (std::size_t i = 0; i < batch.imagined.size(); ++i) {
    try {
      DecodeImagined(limits.shape, batch.imagined[i].data);
    } catch (const ImaginedCodecError& e) {
      return "imagined: " + Item(i) + ": " + e.what();
    }
  }
  return std::nullopt;
}

}  // namespace socnav::replay
