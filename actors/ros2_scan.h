#pragma once
// A real laser's scan resampled onto the policy's laser (laser.beams over
// fov_min_deg..fov_max_deg): each policy beam takes the reading of the real beam nearest its angle.
// A beam outside the real scan's field, and a reading that is not a finite number within the scan's
// own range_min.. range_max, reads laser.range_max_m ("no return"), except -inf, which REP 117
// gives to an object too close to measure: it reads laser.range_min_m. The others are clipped to
// the policy's range_min_m..range_max_m, as the simulated laser's are.

#include <cstddef>
#include <optional>
#include <vector>

#include "idl/config.pb.h"
#include "sim/laser_geometry.h"

namespace socnav::actors {

// Where a real scan's beams point and what its readings may be (ROS 2's LaserScan fields).
struct ScanGeometry {
  double angle_min = 0.0;        // rad of the first beam, counter-clockwise from x forward
  double angle_increment = 0.0;  // rad from one beam to the next (negative: clockwise)
  double range_min = 0.0;        // m; readings below are invalid
  double range_max = 0.0;        // m; readings above are invalid
};

class ScanResampler {
 public:
  // Resamples onto `laser`'s beams.
  explicit ScanResampler(const config::LaserConfig& laser);

  // The policy's scan from `count` readings laid out as `geometry` says; nothing when the scan
  // is unusable (no readings, a zero or non-finite angle or increment, or a range_min..range_max
  // that is not finite, non-negative and increasing).
  std::optional<sim::Scan> Resample(const ScanGeometry& geometry, const float* ranges,
                                    std::size_t count) const;

 private:
  config::LaserConfig laser_;
  std::vector<double> angles_;  // the policy's beam angles, rad
};

}  // namespace socnav::actors
