#include "replay/sample.h"

#include <stdexcept>
#include <string>

#include "sim/scan_codec.h"

namespace socnav::replay {

namespace {

// The sample's records as scan frames (mm -> m, poses as doubles), oldest first.
std::vector<sim::ScanFrame> SampleScanFrames(const TransitionSample& sample,
                                             const config::LaserConfig& laser) {
  if (sample.frames.size() < 2) {
    throw std::invalid_argument("replay: transition " + std::to_string(sample.key) + " has " +
                                std::to_string(sample.frames.size()) +
                                " frames; a transition needs at least 2");
  }
  std::vector<sim::ScanFrame> frames(sample.frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const SampleFrame& f = sample.frames[i];
    sim::MmToScan(f.scan_mm.data(), f.scan_mm.size(), laser.range_max_m(), &frames[i].ranges);
    frames[i].odom = sim::PoseFromWire(f.pose);
  }
  return frames;
}

// The next-obs window: every frame, oldest first (the obs window is it without the newest).
sim::ScanWindow AllFrames(const std::vector<sim::ScanFrame>& frames) {
  sim::ScanWindow window(frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) window[i] = &frames[i];
  return window;
}

}  // namespace

void RebuildStacks(const TransitionSample& sample, const sim::ObstacleMapEncoder& encoder,
                   const config::LaserConfig& laser, uint8_t* out_obs, uint8_t* out_next) {
  const std::vector<sim::ScanFrame> frames = SampleScanFrames(sample, laser);
  sim::ScanWindow window = AllFrames(frames);
  encoder.EncodeBinary(window, out_next);
  window.pop_back();
  encoder.EncodeBinary(window, out_obs);
}

void RebuildObservations(const TransitionSample& sample, const sim::ObservationEncoder& encoder,
                         const config::LaserConfig& laser, float* out_obs, float* out_next) {
  const std::vector<sim::ScanFrame> frames = SampleScanFrames(sample, laser);
  sim::ScanWindow window = AllFrames(frames);
  encoder.Encode(window, out_next);
  window.pop_back();
  encoder.Encode(window, out_obs);
}

}  // namespace socnav::replay
