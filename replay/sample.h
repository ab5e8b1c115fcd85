#pragma once
// One sampled real transition as the replay hands it out: everything a client needs to rebuild
// both obstacle-map stacks (scans + poses) and train on it, about (F + 1) x 0.75 KB instead of
// two F x rows x cols stacks.

#include <array>
#include <cstdint>
#include <vector>

#include "idl/config.pb.h"
#include "sim/encoders.h"

namespace socnav::replay {

// One stored scan with the odometry pose it was taken at.
struct SampleFrame {
  std::vector<uint16_t> scan_mm;
  std::array<float, 3> pose{};  // x, y (m), yaw (rad)
};

// Transition k of an episode: (obs_{k-1}, action, reward, obs_k).
struct TransitionSample {
  uint64_t key = 0;  // the item's key in its table
  uint32_t actor = 0;
  uint32_t world = 0;
  uint32_t agent = 0;
  uint64_t episode = 0;
  uint32_t step = 0;  // k >= 1
  // Records max(0, k - F) .. k, oldest first, each once. The obs window is all but the newest,
  // the next-obs window is all of them; the encoder reads the newest F of each and, at the
  // episode start, repeats record 0 in front (the ScanWindow rule).
  std::vector<SampleFrame> frames;
  std::array<float, 2> obs_velocity{};   // record k - 1
  std::array<float, 2> obs_goal{};       // record k - 1
  std::array<float, 2> next_velocity{};  // record k
  std::array<float, 2> next_goal{};      // record k
  std::array<float, 2> action{};
  float reward = 0.0f;
  bool terminal = false;
  bool truncated = false;
  uint64_t policy_version = 0;
};

// Rebuilds obs and next-obs stacks (each encoder.shape() bytes of 0/1) from the sample's scans:
// mm -> m as MmToScan does for `laser`, poses as doubles, then encoder.EncodeBinary. Throws
// std::invalid_argument when the sample has no frames or a scan does not fit the laser.
void RebuildStacks(const TransitionSample& sample, const sim::ObstacleMapEncoder& encoder,
                   const config::LaserConfig& laser, uint8_t* out_obs, uint8_t* out_next);

// The same windows through any encoder (product(encoder.shape()) floats each), as the actors
// feed their policy: encoder.Encode on the scans mm -> m and the poses as doubles. Throws
// std::invalid_argument when the sample has no frames or a scan does not fit the laser.
void RebuildObservations(const TransitionSample& sample, const sim::ObservationEncoder& encoder,
                         const config::LaserConfig& laser, float* out_obs, float* out_next);

}  // namespace socnav::replay
