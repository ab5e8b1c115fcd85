#include "sim/encoders.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace socnav::sim {
namespace {

// The window entry that fills frame slot `slot` of `frames`: the last `frames` entries, with the
// oldest one repeated in front when the window is shorter.
const ScanFrame& SlotFrame(const ScanWindow& window, std::size_t frames, std::size_t slot) {
  const std::size_t missing = frames > window.size() ? frames - window.size() : 0;
  const std::size_t first = window.size() + missing - frames;
  return *window[slot < missing ? 0 : first + slot - missing];
}

// Throws std::invalid_argument unless the window has a frame and every frame it supplies to the
// encoder holds exactly `beams` readings.
void CheckWindow(const char* encoder, const ScanWindow& window, std::size_t frames,
                 std::size_t beams) {
  if (window.empty()) {
    throw std::invalid_argument(std::string(encoder) +
                                ": empty scan window; pass at least the newest ScanFrame");
  }
  const std::size_t first = window.size() > frames ? window.size() - frames : 0;
  for (std::size_t i = first; i < window.size(); ++i) {
    if (window[i] == nullptr) {
      throw std::invalid_argument(std::string(encoder) + ": scan window entry " +
                                  std::to_string(i) + " is null");
    }
    if (window[i]->ranges.size() != beams) {
      throw std::invalid_argument(std::string(encoder) + ": scan " + std::to_string(i) + " has " +
                                  std::to_string(window[i]->ranges.size()) +
                                  " readings but the laser config has " + std::to_string(beams) +
                                  " beams");
    }
  }
}

// Floor of `u` as an int, for |u| well inside the int range.
inline int FloorToInt(double u) {
  const int i = static_cast<int>(u);
  return i - (u < i ? 1 : 0);
}

// What the map drawing needs, in pixels and the readings' own float type.
struct MapLayout {
  int rows;
  int cols;
  int half_cols;
  int before;       // kernel cells above / left of the centre pixel
  int after;        // kernel cells below / right of it
  double inv_res;   // pixels per metre
  float no_return;  // readings at or above this are "no return"
};

// Draws the returns of `ranges`, taken at pose `rel` in the map's frame, into one zeroed frame.
// Neighbouring beams often hit the same pixel; its square is drawn once.
template <typename T>
void DrawFrame(const Scan& ranges, const Pose2& rel, const std::vector<double>& cos_beam,
               const std::vector<double>& sin_beam, const MapLayout& m, T* frame) {
  const double c = std::cos(rel.yaw);
  const double s = std::sin(rel.yaw);
  const double v_lo = m.half_cols - m.cols;
  const double v_hi = m.half_cols;
  int last_row = -1;
  int last_col = -1;
  for (std::size_t i = 0; i < ranges.size(); ++i) {
    const float r = ranges[i];
    if (!(r < m.no_return)) continue;
    const double px = r * cos_beam[i];
    const double py = r * sin_beam[i];
    const double u = (rel.x + c * px - s * py) * m.inv_res;
    const double v = (rel.y + s * px + c * py) * m.inv_res;
    if (!(u >= 0.0 && u < m.rows && v >= v_lo && v < v_hi)) continue;
    const int row = m.rows - 1 - FloorToInt(u);
    const int col = m.half_cols - 1 - FloorToInt(v);
    if (row == last_row && col == last_col) continue;
    last_row = row;
    last_col = col;
    const int r0 = std::max(row - m.before, 0);
    const int r1 = std::min(row + m.after, m.rows - 1);
    const int c0 = std::max(col - m.before, 0);
    const int c1 = std::min(col + m.after, m.cols - 1);
    for (int rr = r0; rr <= r1; ++rr) {
      T* line = frame + static_cast<std::ptrdiff_t>(rr) * m.cols;
      std::fill(line + c0, line + c1 + 1, T{1});
    }
  }
}

// Writes the whole obstacle-map stack as T (0/1) into out.
template <typename T>
void EncodeStack(const ScanWindow& window, const config::MapConfig& map,
                 const config::LaserConfig& laser, const std::vector<double>& cos_beam,
                 const std::vector<double>& sin_beam, T* out) {
  CheckWindow("ObstacleMapEncoder", window, map.frames(), laser.beams());
  const int d = static_cast<int>(map.dilation_px());
  const MapLayout layout{static_cast<int>(map.rows()),
                         static_cast<int>(map.cols()),
                         static_cast<int>(map.cols() / 2),
                         (d - 1) / 2,
                         d / 2,
                         1.0 / map.resolution_m(),
                         static_cast<float>(laser.range_max_m())};
  const std::size_t frame_size = static_cast<std::size_t>(map.rows()) * map.cols();
  const Pose2& newest = window.back()->odom;
  const ScanFrame* previous = nullptr;
  for (std::size_t k = 0; k < map.frames(); ++k) {
    const ScanFrame& scan = SlotFrame(window, map.frames(), k);
    T* frame = out + k * frame_size;
    if (&scan == previous) {
      std::memcpy(frame, frame - frame_size, frame_size * sizeof(T));
      continue;
    }
    std::fill(frame, frame + frame_size, T{0});
    DrawFrame(scan.ranges, RelativePose(newest, scan.odom), cos_beam, sin_beam, layout, frame);
    previous = &scan;
  }
}

}  // namespace

ObstacleMapEncoder::ObstacleMapEncoder(const config::MapConfig& map,
                                       const config::LaserConfig& laser)
    : map_(map), laser_(laser) {
  for (const double a : BeamAngles(laser)) {
    cos_.push_back(std::cos(a));
    sin_.push_back(std::sin(a));
  }
}

std::vector<int64_t> ObstacleMapEncoder::shape() const {
  return {map_.frames(), map_.rows(), map_.cols()};
}

std::size_t ObstacleMapEncoder::frames() const { return map_.frames(); }

void ObstacleMapEncoder::Encode(const ScanWindow& window, float* out) const {
  EncodeStack(window, map_, laser_, cos_, sin_, out);
}

void ObstacleMapEncoder::EncodeBinary(const ScanWindow& window, uint8_t* out) const {
  EncodeStack(window, map_, laser_, cos_, sin_, out);
}

AngleRangeEncoder::AngleRangeEncoder(std::size_t frames, std::size_t angle_bins,
                                     const config::LaserConfig& laser)
    : frames_(frames), bins_(angle_bins), laser_(laser), angles_(BeamAngles(laser)) {}

std::vector<int64_t> AngleRangeEncoder::shape() const {
  return {static_cast<int64_t>(frames_), static_cast<int64_t>(bins_)};
}

std::size_t AngleRangeEncoder::frames() const { return frames_; }

void AngleRangeEncoder::Encode(const ScanWindow& window, float* out) const {
  CheckWindow("AngleRangeEncoder", window, frames_, laser_.beams());
  // The bins split the field of view the beams cover, half a beam spacing beyond the outer
  // beams, so with angle_bins == beams beam i falls in the middle of bin i.
  const double lo = laser_.fov_min_deg() * M_PI / 180.0;
  const double hi = laser_.fov_max_deg() * M_PI / 180.0;
  const double margin = laser_.beams() > 1 ? 0.5 * (hi - lo) / (laser_.beams() - 1) : 0.0;
  const double span_lo = lo - margin;
  const double bins_per_rad = static_cast<double>(bins_) / (hi - lo + 2.0 * margin);
  const double range_max = laser_.range_max_m();
  const float no_return = static_cast<float>(range_max);
  const Pose2& newest = window.back()->odom;
  for (std::size_t k = 0; k < frames_; ++k) {
    const ScanFrame& scan = SlotFrame(window, frames_, k);
    const Pose2 rel = RelativePose(newest, scan.odom);
    const double c = std::cos(rel.yaw);
    const double s = std::sin(rel.yaw);
    float* row = out + k * bins_;
    std::fill(row, row + bins_, 1.0f);
    for (std::size_t i = 0; i < scan.ranges.size(); ++i) {
      const float r = scan.ranges[i];
      if (!(r < no_return)) continue;
      const double px = r * std::cos(angles_[i]);
      const double py = r * std::sin(angles_[i]);
      const double x = rel.x + c * px - s * py;
      const double y = rel.y + s * px + c * py;
      const double b = std::floor((std::atan2(y, x) - span_lo) * bins_per_rad);
      if (!(b >= 0.0 && b < static_cast<double>(bins_))) continue;
      const float value = static_cast<float>(std::min(std::hypot(x, y) / range_max, 1.0));
      float& bin = row[static_cast<std::size_t>(b)];
      bin = std::min(bin, value);
    }
  }
}

RawScanEncoder::RawScanEncoder(std::size_t frames, const config::LaserConfig& laser)
    : frames_(frames), laser_(laser) {}

std::vector<int64_t> RawScanEncoder::shape() const {
  return {static_cast<int64_t>(frames_), static_cast<int64_t>(laser_.beams())};
}

std::size_t RawScanEncoder::frames() const { return frames_; }

void RawScanEncoder::Encode(const ScanWindow& window, float* out) const {
  CheckWindow("RawScanEncoder", window, frames_, laser_.beams());
  const double range_max = laser_.range_max_m();
  for (std::size_t k = 0; k < frames_; ++k) {
    const Scan& ranges = SlotFrame(window, frames_, k).ranges;
    float* row = out + k * ranges.size();
    for (std::size_t i = 0; i < ranges.size(); ++i) {
      row[i] = static_cast<float>(std::clamp(ranges[i] / range_max, 0.0, 1.0));
    }
  }
}

std::unique_ptr<ObservationEncoder> MakeEncoder(const config::Config& cfg) {
  switch (cfg.encoder().kind()) {
    case config::OBSTACLE_MAP:
      return std::make_unique<ObstacleMapEncoder>(cfg.map(), cfg.laser());
    case config::ANGLE_RANGE:
      return std::make_unique<AngleRangeEncoder>(cfg.map().frames(), cfg.encoder().angle_bins(),
                                                 cfg.laser());
    case config::RAW_SCANS:
      return std::make_unique<RawScanEncoder>(cfg.encoder().raw_frames(), cfg.laser());
  }
  throw std::invalid_argument("MakeEncoder: unknown encoder kind " +
                              std::to_string(static_cast<int>(cfg.encoder().kind())));
}

}  // namespace socnav::sim
