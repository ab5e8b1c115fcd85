#include "replay/sample.h"

#include <stdexcept>
#include <string>

#include "sim/scan_codec.h"

namespace socnav::replay {

void RebuildStacks(const TransitionSample& sample, const sim::ObstacleMapEncoder& encoder,
                   const config::LaserConfig& laser, uint8_t* out_obs, uint8_t* out_next) {
  if (sample.frames.size() < 2) {
    throw std::invalid_argument("RebuildStacks: transition " + std::to_string(sample.key) +
                                " has " + std::to_string(sample.frames.size()) +
                                " frames; a transition needs at least 2");
  }
  std::vector<sim::ScanFrame> frames(sample.frames.size());
  sim::ScanWindow window(frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const SampleFrame& f = sample.frames[i];
    sim::MmToScan(f.scan_mm.data(), f.scan_mm.size(), laser.range_max_m(), &frames[i].ranges);
    frames[i].odom = {f.pose[0], f.pose[1], f.pose[2]};
    window[i] = &frames[i];
  }
  encoder.EncodeBinary(window, out_next);
  window.pop_back();
  encoder.EncodeBinary(window, out_obs);
}

}  // namespace socnav::replay
