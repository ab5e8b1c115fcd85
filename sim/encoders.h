#pragma once
// Observation encoders: each turns a window of raw scans + odometry poses into the policy's
// laser input, so the replay service can rebuild observations from stored scans later.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "idl/config.pb.h"
#include "sim/geometry.h"
#include "sim/laser_geometry.h"

namespace socnav::sim {

// One laser scan with the odometry pose it was taken at.
struct ScanFrame {
  Scan ranges;
  Pose2 odom;
};

// The most recent frames of one agent, oldest first. An encoder that needs N frames and is
// given fewer repeats the oldest one given (the start of an episode); it needs at least one.
using ScanWindow = std::vector<const ScanFrame*>;

class ObservationEncoder {
 public:
  virtual ~ObservationEncoder() = default;
  // Output tensor shape, e.g. {10, 80, 160}.
  virtual std::vector<int64_t> shape() const = 0;
  // How many frames the encoder reads (the newest ones of a longer window).
  virtual std::size_t frames() const = 0;
  // Writes the observation, values in [0, 1], into out[0 .. product(shape)).
  virtual void Encode(const ScanWindow& window, float* out) const = 0;
};

// The paper's stack of ego-motion-disentangled local obstacle maps, frames x rows x cols.
// Every scan's returns (readings < range_max) are moved into the newest frame's pose by
// odometry and drawn as binary points with a dilation_px x dilation_px square.
// Pixel (r, c) covers, in the newest robot frame (x forward, y left, metres):
//   x in [(rows - 1 - r)·res, (rows - r)·res),  y in [(cols/2 - 1 - c)·res, (cols/2 - c)·res),
// so the robot sits at the middle of the bottom edge. Frame 0 is the oldest.
class ObstacleMapEncoder : public ObservationEncoder {
 public:
  ObstacleMapEncoder(const config::MapConfig& map, const config::LaserConfig& laser);
  std::vector<int64_t> shape() const override;
  std::size_t frames() const override;
  void Encode(const ScanWindow& window, float* out) const override;
  // The same stack as 0/1 bytes (what replay and the world model store and compare).
  void EncodeBinary(const ScanWindow& window, uint8_t* out) const;

 private:
  config::MapConfig map_;
  config::LaserConfig laser_;
  std::vector<double> cos_;
  std::vector<double> sin_;
};

// MNDS: each of the last `frames` scans moved into the newest frame and re-binned into
// angle_bins over the laser's field of view; a bin holds min range / range_max, 1 if empty.
class AngleRangeEncoder : public ObservationEncoder {
 public:
  AngleRangeEncoder(std::size_t frames, std::size_t angle_bins, const config::LaserConfig& laser);
  std::vector<int64_t> shape() const override;
  std::size_t frames() const override;
  void Encode(const ScanWindow& window, float* out) const override;

 private:
  std::size_t frames_;
  std::size_t bins_;
  config::LaserConfig laser_;
  std::vector<double> angles_;
};

// FDMCA: the last raw_frames scans as they are, range / range_max.
class RawScanEncoder : public ObservationEncoder {
 public:
  RawScanEncoder(std::size_t frames, const config::LaserConfig& laser);
  std::vector<int64_t> shape() const override;
  std::size_t frames() const override;
  void Encode(const ScanWindow& window, float* out) const override;

 private:
  std::size_t frames_;
  config::LaserConfig laser_;
};

// The encoder chosen by cfg.encoder (frames from cfg.map for the two history encoders).
std::unique_ptr<ObservationEncoder> MakeEncoder(const config::Config& cfg);

}  // namespace socnav::sim
