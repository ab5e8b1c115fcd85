#include "sim/scan_codec.h"

#include <algorithm>
#include <cmath>

namespace socnav::sim {

std::vector<uint16_t> ScanToMm(const Scan& scan, double range_max_m) {
  const auto no_return = static_cast<float>(range_max_m);
  std::vector<uint16_t> mm(scan.size());
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const float r = scan[i];
    if (!(r < no_return)) continue;
    const double rounded = std::round(static_cast<double>(r) * 1000.0);
    mm[i] = static_cast<uint16_t>(std::clamp(rounded, 1.0, 65535.0));
  }
  return mm;
}

void MmToScan(const uint16_t* mm, std::size_t n, double range_max_m, Scan* out) {
  const double limit_mm = range_max_m * 1000.0;
  const auto no_return = static_cast<float>(range_max_m);
  out->resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const uint16_t v = mm[i];
    (*out)[i] = (v == 0 || v >= limit_mm) ? no_return : static_cast<float>(v) / 1000.0f;
  }
}

std::array<float, 3> PoseToWire(const Pose2& pose) {
  return {static_cast<float>(pose.x), static_cast<float>(pose.y), static_cast<float>(pose.yaw)};
}

Pose2 PoseFromWire(const std::array<float, 3>& pose) { return {pose[0], pose[1], pose[2]}; }

}  // namespace socnav::sim
