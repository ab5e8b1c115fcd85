// ScanResampler: a real laser's scan (other beam counts, fields of view, directions, invalid
// readings) onto the policy's laser.

#include "actors/ros2_scan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "sim/laser_geometry.h"

namespace socnav::actors {
namespace {

constexpr double kDeg = M_PI / 180.0;

// The policy's laser: 90 beams over -90..90 degrees, 0.21..4 m.
config::LaserConfig PolicyLaser() {
  config::LaserConfig laser;
  laser.set_beams(90);
  return laser;
}

// Real beam i reads 0.3 + 0.01 i m (below the policy's 4 m for up to 361 beams), so a reading
// names the beam it came from.
std::vector<float> Numbered(std::size_t count) {
  std::vector<float> ranges(count);
  for (std::size_t i = 0; i < count; ++i) ranges[i] = 0.3f + 0.01f * static_cast<float>(i);
  return ranges;
}

// The index of the beam a Numbered reading came from.
long BeamOf(float reading) { return std::lround((reading - 0.3) / 0.01); }

// The real beam nearest `angle` of a scan starting at `first` with `increment` (no wrap).
long Nearest(double angle, double first, double increment) {
  return std::lround((angle - first) / increment);
}

TEST(ScanResampler, EachPolicyBeamTakesTheNearestRealBeam) {
  const config::LaserConfig laser = PolicyLaser();
  const ScanResampler resampler(laser);
  const ScanGeometry real{-135 * kDeg, 0.75 * kDeg, 0.05, 30.0};  // 361 beams over 270 degrees
  const std::vector<float> ranges = Numbered(361);
  const auto scan = resampler.Resample(real, ranges.data(), ranges.size());
  ASSERT_TRUE(scan.has_value());
  ASSERT_EQ(scan->size(), 90u);
  const std::vector<double> angles = sim::BeamAngles(laser);
  for (std::size_t b = 0; b < angles.size(); ++b) {
    EXPECT_EQ(BeamOf((*scan)[b]), Nearest(angles[b], real.angle_min, real.angle_increment))
        << "policy beam " << b;
  }
}

TEST(ScanResampler, BeamsOutsideTheRealFieldReadRangeMax) {
  const config::LaserConfig laser = PolicyLaser();
  const ScanResampler resampler(laser);
  const ScanGeometry real{-45 * kDeg, 1.0 * kDeg, 0.05, 30.0};  // 91 beams over -45..45
  const std::vector<float> ranges = Numbered(91);
  const auto scan = resampler.Resample(real, ranges.data(), ranges.size());
  ASSERT_TRUE(scan.has_value());
  const std::vector<double> angles = sim::BeamAngles(laser);
  int inside = 0;
  for (std::size_t b = 0; b < angles.size(); ++b) {
    if (std::abs(angles[b]) <= 45.5 * kDeg) {
      ++inside;
      EXPECT_EQ(BeamOf((*scan)[b]), Nearest(angles[b], real.angle_min, real.angle_increment));
    } else {
      EXPECT_EQ((*scan)[b], static_cast<float>(laser.range_max_m())) << "policy beam " << b;
    }
  }
  EXPECT_GT(inside, 40);
  EXPECT_LT(inside, 50);
}

TEST(ScanResampler, InvalidReadingsReadRangeMaxTooCloseReadsRangeMinAndValidOnesAreClipped) {
  const config::LaserConfig laser = PolicyLaser();  // 0.21..4 m
  const ScanResampler resampler(laser);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  // Five beams at -90, -45, 0, 45, 90 degrees, each read by some policy beam.
  const ScanGeometry real{-90 * kDeg, 45 * kDeg, 0.1, 10.0};
  const auto max = static_cast<float>(laser.range_max_m());
  const std::vector<std::vector<float>> cases = {
      {nan, inf, -inf, 0.05f, 12.0f},  // invalid for the scan but -inf: too close (REP 117)
      {0.15f, 2.5f, 7.0f, 10.0f, 0.1f},
  };
  const std::vector<std::vector<float>> want = {
      {max, max, 0.21f, max, max},
      {0.21f, 2.5f, max, max, 0.21f},  // valid readings clipped to the policy's 0.21..4 m
  };
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const auto scan = resampler.Resample(real, cases[c].data(), cases[c].size());
    ASSERT_TRUE(scan.has_value());
    EXPECT_EQ((*scan)[0], want[c][0]) << "case " << c;
    EXPECT_EQ((*scan)[22], want[c][1]) << "case " << c;  // -45.5 degrees
    EXPECT_EQ((*scan)[45], want[c][2]) << "case " << c;  // +1 degree
    EXPECT_EQ((*scan)[67], want[c][3]) << "case " << c;  // +44.5 degrees
    EXPECT_EQ((*scan)[89], want[c][4]) << "case " << c;
  }
}

TEST(ScanResampler, AFullTurnWrapsAroundAndAClockwiseScanIsReadBackwards) {
  const config::LaserConfig laser = PolicyLaser();
  const ScanResampler resampler(laser);
  const std::vector<double> angles = sim::BeamAngles(laser);
  // 0..359 degrees counter-clockwise: -90 degrees is beam 270, -1 degree beam 359.
  const ScanGeometry turn{0.0, 1.0 * kDeg, 0.05, 30.0};
  const std::vector<float> ranges = Numbered(360);
  const auto scan = resampler.Resample(turn, ranges.data(), ranges.size());
  ASSERT_TRUE(scan.has_value());
  for (std::size_t b = 0; b < angles.size(); ++b) {
    const long deg = std::lround(angles[b] / kDeg);
    EXPECT_EQ(BeamOf((*scan)[b]), (deg + 360) % 360) << "policy beam " << b;
  }
  // From +90 degrees clockwise to -90: beam i points at 90 - i degrees.
  const ScanGeometry clockwise{90 * kDeg, -1.0 * kDeg, 0.05, 30.0};
  const std::vector<float> backwards = Numbered(181);
  const auto mirrored = resampler.Resample(clockwise, backwards.data(), backwards.size());
  ASSERT_TRUE(mirrored.has_value());
  for (std::size_t b = 0; b < angles.size(); ++b) {
    EXPECT_EQ(BeamOf((*mirrored)[b]), 90 - std::lround(angles[b] / kDeg)) << "policy beam " << b;
  }
}

TEST(ScanResampler, UnusableScansGiveNothing) {
  const ScanResampler resampler(PolicyLaser());
  const std::vector<float> ranges = Numbered(10);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(resampler.Resample({0.0, 0.1, 0.1, 10.0}, ranges.data(), 0).has_value());
  EXPECT_FALSE(resampler.Resample({0.0, 0.0, 0.1, 10.0}, ranges.data(), 10).has_value());
  EXPECT_FALSE(resampler.Resample({nan, 0.1, 0.1, 10.0}, ranges.data(), 10).has_value());
  EXPECT_FALSE(resampler.Resample({0.0, nan, 0.1, 10.0}, ranges.data(), 10).has_value());
  EXPECT_FALSE(resampler.Resample({0.0, 0.1, 5.0, 5.0}, ranges.data(), 10).has_value());
  EXPECT_FALSE(resampler.Resample({0.0, 0.1, -1.0, 5.0}, ranges.data(), 10).has_value());
  EXPECT_FALSE(resampler.Resample({0.0, 0.1, 0.1, nan}, ranges.data(), 10).has_value());
  EXPECT_TRUE(resampler.Resample({0.0, 0.1, 0.0, 5.0}, ranges.data(), 10).has_value());
}

}  // namespace
}  // namespace socnav::actors
