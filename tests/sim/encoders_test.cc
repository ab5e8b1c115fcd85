#include "sim/encoders.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <random>
#include <stdexcept>
#include <tuple>
#include <utility>
#include <vector>

#include "tests/support/circle_laser.h"

namespace socnav::sim {
namespace {

using ::testing::HasSubstr;

using test_support::CastScan;
using test_support::Circle;

// A laser with one beam pointing at `angle_deg`, for placing single points.
config::LaserConfig OneBeamLaser(double angle_deg, double range_max) {
  config::LaserConfig laser;
  laser.set_beams(1);
  laser.set_fov_min_deg(angle_deg);
  laser.set_fov_max_deg(angle_deg);
  laser.set_range_max_m(range_max);
  return laser;
}

ScanWindow WindowOf(const std::vector<ScanFrame>& frames) {
  ScanWindow window;
  for (const ScanFrame& f : frames) window.push_back(&f);
  return window;
}

constexpr int kRows = 80;
constexpr int kCols = 160;
constexpr int kFrames = 10;
constexpr std::size_t kFrameSize = kRows * kCols;

using Pixel = std::pair<int, int>;

// The set pixels of frame k of a stack whose columns satisfy `keep`.
std::vector<Pixel> SetPixels(
    const std::vector<uint8_t>& stack, int k,
    const std::function<bool(int)>& keep = [](int) { return true; }) {
  std::vector<Pixel> pixels;
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) {
      if (stack[k * kFrameSize + r * kCols + c] != 0 && keep(c)) pixels.emplace_back(r, c);
    }
  }
  return pixels;
}

Vec2 Centroid(const std::vector<Pixel>& pixels) {
  Vec2 sum;
  for (const Pixel& p : pixels) {
    sum.x += p.first;
    sum.y += p.second;
  }
  return {sum.x / pixels.size(), sum.y / pixels.size()};
}

// The pixel of a point in the newest robot frame, per the header's convention.
Pixel PixelOf(const Vec2& local, double res = 0.05) {
  return {kRows - 1 - static_cast<int>(std::floor(local.x / res)),
          kCols / 2 - 1 - static_cast<int>(std::floor(local.y / res))};
}

// The straightforward definition: every return through the world frame into the newest frame.
std::vector<uint8_t> ReferenceStack(const ScanWindow& window, const config::MapConfig& map,
                                    const config::LaserConfig& laser) {
  const std::vector<double> angles = BeamAngles(laser);
  const int rows = map.rows();
  const int cols = map.cols();
  const int h = map.dilation_px() / 2;
  std::vector<uint8_t> out(static_cast<std::size_t>(map.frames()) * rows * cols, 0);
  const Pose2& newest = window.back()->odom;
  for (int k = 0; k < static_cast<int>(map.frames()); ++k) {
    const int index =
        std::max(0, static_cast<int>(window.size()) - static_cast<int>(map.frames()) + k);
    const ScanFrame& scan = *window[index];
    for (std::size_t i = 0; i < angles.size(); ++i) {
      const double r = scan.ranges[i];
      if (!(r < laser.range_max_m())) continue;
      const Vec2 world = ToWorld(scan.odom, {r * std::cos(angles[i]), r * std::sin(angles[i])});
      const Vec2 q = ToLocal(newest, world);
      const int row = rows - 1 - static_cast<int>(std::floor(q.x / map.resolution_m()));
      const int col = cols / 2 - 1 - static_cast<int>(std::floor(q.y / map.resolution_m()));
      if (row < 0 || row >= rows || col < 0 || col >= cols) continue;
      for (int rr = row - h; rr <= row + h; ++rr) {
        for (int cc = col - h; cc <= col + h; ++cc) {
          if (rr >= 0 && rr < rows && cc >= 0 && cc < cols) {
            out[(static_cast<std::size_t>(k) * rows + rr) * cols + cc] = 1;
          }
        }
      }
    }
  }
  return out;
}

// Robot driving forward while turning left, a static cylinder on its left and a pedestrian on its
// right walking away to the right at 0.8 m/s (0.08 m per 0.1 s step).
struct CrowdScene {
  static Pose2 Robot(int k) { return {0.05 * k, 0.0, 0.03 * k}; }
  static Vec2 Pedestrian(int k) { return {2.5, -1.5 - 0.08 * k}; }
  static constexpr Vec2 kPillar{3.2, 1.2};

  explicit CrowdScene(const config::LaserConfig& laser) {
    for (int k = 0; k < kFrames; ++k) {
      const std::vector<Circle> world = {{kPillar, 0.1}, {Pedestrian(k), 0.2}};
      frames.push_back({CastScan(laser, Robot(k), world), Robot(k)});
    }
  }
  std::vector<ScanFrame> frames;
};

TEST(ObstacleMapEncoder, ShapeAndFrames) {
  const ObstacleMapEncoder enc(config::MapConfig{}, config::LaserConfig{});
  EXPECT_EQ(enc.shape(), (std::vector<int64_t>{10, 80, 160}));
  EXPECT_EQ(enc.frames(), 10u);
}

TEST(ObstacleMapEncoder, StaticObstacleStaysAndPedestrianLeavesATrail) {
  const config::LaserConfig laser;
  const CrowdScene scene(laser);
  const ObstacleMapEncoder enc(config::MapConfig{}, laser);
  std::vector<uint8_t> stack(kFrames * kFrameSize);
  enc.EncodeBinary(WindowOf(scene.frames), stack.data());

  const Pose2 newest = CrowdScene::Robot(kFrames - 1);
  const auto left = [](int c) { return c < kCols / 2; };
  const auto right = [](int c) { return c >= kCols / 2; };
  const std::vector<Pixel> pillar_now = SetPixels(stack, kFrames - 1, left);
  ASSERT_FALSE(pillar_now.empty());
  const Vec2 pillar_centroid = Centroid(pillar_now);
  // The pillar's pixels sit around its centre (radius 0.1 m = 2 px, plus the 3x3 dilation).
  const Pixel pillar_px = PixelOf(ToLocal(newest, CrowdScene::kPillar));
  EXPECT_NEAR(pillar_centroid.x, pillar_px.first, 3.0);
  EXPECT_NEAR(pillar_centroid.y, pillar_px.second, 3.0);

  const Vec2 walker_now = Centroid(SetPixels(stack, kFrames - 1, right));
  for (int k = 0; k < kFrames; ++k) {
    SCOPED_TRACE(k);
    // The robot moved up to 0.45 m (9 px) and turned 0.27 rad, yet the pillar stays put.
    const std::vector<Pixel> pillar = SetPixels(stack, k, left);
    ASSERT_FALSE(pillar.empty());
    const Vec2 c = Centroid(pillar);
    EXPECT_NEAR(c.x, pillar_centroid.x, 1.0);
    EXPECT_NEAR(c.y, pillar_centroid.y, 1.0);
    for (const Pixel& p : pillar) {
      const bool near_now = std::any_of(pillar_now.begin(), pillar_now.end(), [&](const Pixel& q) {
        return std::abs(p.first - q.first) <= 1 && std::abs(p.second - q.second) <= 1;
      });
      EXPECT_TRUE(near_now) << "pillar pixel (" << p.first << ", " << p.second << ")";
    }
    // The pedestrian was displaced by its own motion since scan k, seen in the newest frame.
    const std::vector<Pixel> walker = SetPixels(stack, k, right);
    ASSERT_FALSE(walker.empty());
    const Vec2 then = ToLocal(newest, CrowdScene::Pedestrian(k));
    const Vec2 now = ToLocal(newest, CrowdScene::Pedestrian(kFrames - 1));
    const double expected_drow = -(then.x - now.x) / 0.05;
    const double expected_dcol = -(then.y - now.y) / 0.05;
    const Vec2 w = Centroid(walker);
    EXPECT_NEAR(w.x - walker_now.x, expected_drow, 1.0);
    EXPECT_NEAR(w.y - walker_now.y, expected_dcol, 1.0);
  }
  // 0.72 m of walking is a 14 px trail.
  EXPECT_GT(std::hypot(Centroid(SetPixels(stack, 0, right)).x - walker_now.x,
                       Centroid(SetPixels(stack, 0, right)).y - walker_now.y),
            12.0);
}

TEST(ObstacleMapEncoder, MatchesStraightforwardDefinition) {
  const config::LaserConfig laser;
  config::MapConfig map;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::vector<Circle> world;
  for (int i = 0; i < 12; ++i) world.push_back({{1.5 + 1.5 * uni(rng), 2.5 * uni(rng)}, 0.3});
  std::vector<ScanFrame> frames;
  Pose2 pose{-1.0, 0.0, 0.0};
  for (int k = 0; k < kFrames; ++k) {
    pose = {pose.x + 0.08, pose.y + 0.01 * uni(rng), pose.yaw + 0.1 * uni(rng)};
    frames.push_back({CastScan(laser, pose, world), pose});
  }
  const ScanWindow window = WindowOf(frames);
  for (const unsigned dilation : {1u, 3u, 5u}) {
    SCOPED_TRACE(dilation);
    map.set_dilation_px(dilation);
    const ObstacleMapEncoder enc(map, laser);
    std::vector<uint8_t> stack(kFrames * kFrameSize, 7);
    enc.EncodeBinary(window, stack.data());
    EXPECT_EQ(stack, ReferenceStack(window, map, laser));
  }
}

TEST(ObstacleMapEncoder, SinglePointPixelConvention) {
  // A return 1.02 m ahead and 0.51 m to the left: x/res = 20.4, y/res = 10.2.
  const double angle = std::atan2(0.51, 1.02);
  const config::LaserConfig laser = OneBeamLaser(angle * 180.0 / M_PI, 4.0);
  config::MapConfig map;
  map.set_frames(1);
  const ObstacleMapEncoder enc(map, laser);
  const ScanFrame scan{{static_cast<float>(std::hypot(1.02, 0.51))}, {5.0, -2.0, 1.0}};
  std::vector<uint8_t> stack(kFrameSize, 9);
  enc.EncodeBinary({&scan}, stack.data());
  const int row = 79 - 20;
  const int col = 79 - 10;
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kCols; ++c) {
      const bool inside = std::abs(r - row) <= 1 && std::abs(c - col) <= 1;
      EXPECT_EQ(stack[r * kCols + c], inside ? 1 : 0) << r << ", " << c;
    }
  }
}

TEST(ObstacleMapEncoder, CornerPointIsClippedToTheMap) {
  // 0.01 m ahead, 3.99 m to the right: pixel (79, 159); only 2x2 of its square is on the map.
  const config::LaserConfig laser = OneBeamLaser(std::atan2(-3.99, 0.01) * 180.0 / M_PI, 5.0);
  config::MapConfig map;
  map.set_frames(1);
  const ObstacleMapEncoder enc(map, laser);
  const ScanFrame scan{{static_cast<float>(std::hypot(0.01, 3.99))}, {}};
  std::vector<uint8_t> stack(kFrameSize);
  enc.EncodeBinary({&scan}, stack.data());
  const std::vector<Pixel> expected = {{78, 158}, {78, 159}, {79, 158}, {79, 159}};
  EXPECT_EQ(SetPixels(stack, 0), expected);
}

TEST(ObstacleMapEncoder, NoReturnsAndOutOfMapPointsDrawNothing) {
  struct Case {
    const char* what;
    double angle_deg;
    float reading;
  };
  const Case cases[] = {
      {"no return (reading == range_max)", 0.0, 5.0f},
      {"behind the robot", 150.0, 1.0f},
      {"beyond 4 m ahead", 0.0, 4.05f},
      {"beyond 4 m to the left", 90.0, 4.1f},
      {"beyond 4 m to the right", -90.0, 4.1f},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    config::MapConfig map;
    map.set_frames(1);
    const ObstacleMapEncoder enc(map, OneBeamLaser(c.angle_deg, 5.0));
    const ScanFrame scan{{c.reading}, {1.0, 2.0, 0.5}};
    std::vector<uint8_t> stack(kFrameSize, 1);
    enc.EncodeBinary({&scan}, stack.data());
    EXPECT_TRUE(SetPixels(stack, 0).empty());
  }
}

TEST(ObstacleMapEncoder, OlderPointsLeftBehindAreDropped) {
  // 0.5 m ahead of the older pose, the robot then drives 1 m forward: the point is behind it.
  config::MapConfig map;
  map.set_frames(2);
  const ObstacleMapEncoder enc(map, OneBeamLaser(0.0, 4.0));
  const std::vector<ScanFrame> frames = {{{0.5f}, {0.0, 0.0, 0.0}}, {{4.0f}, {1.0, 0.0, 0.0}}};
  std::vector<uint8_t> stack(2 * kFrameSize, 1);
  enc.EncodeBinary(WindowOf(frames), stack.data());
  EXPECT_TRUE(SetPixels(stack, 0).empty());
  EXPECT_TRUE(SetPixels(stack, 1).empty());
}

TEST(ObstacleMapEncoder, ShortWindowRepeatsTheOldestScan) {
  const config::LaserConfig laser;
  const CrowdScene scene(laser);
  const std::vector<ScanFrame> three(scene.frames.begin(), scene.frames.begin() + 3);
  const ObstacleMapEncoder enc(config::MapConfig{}, laser);
  std::vector<uint8_t> padded(kFrames * kFrameSize, 5);
  enc.EncodeBinary(WindowOf(three), padded.data());

  ScanWindow explicit_window(8, &three[0]);
  explicit_window.push_back(&three[1]);
  explicit_window.push_back(&three[2]);
  std::vector<uint8_t> expected(kFrames * kFrameSize);
  enc.EncodeBinary(explicit_window, expected.data());
  EXPECT_EQ(padded, expected);

  const auto frame = [&](int k) {
    return std::vector<uint8_t>(padded.begin() + k * kFrameSize,
                                padded.begin() + (k + 1) * kFrameSize);
  };
  for (int k = 1; k < 8; ++k) EXPECT_EQ(frame(k), frame(0)) << k;
  EXPECT_NE(frame(8), frame(0));
  EXPECT_NE(frame(9), frame(8));
  EXPECT_FALSE(SetPixels(padded, 0).empty());
}

TEST(ObstacleMapEncoder, LongWindowUsesTheNewestFrames) {
  const config::LaserConfig laser;
  const CrowdScene scene(laser);
  std::vector<ScanFrame> twelve = {scene.frames[0], scene.frames[0]};
  twelve[0].odom.x -= 0.5;
  twelve.insert(twelve.end(), scene.frames.begin(), scene.frames.end());
  const ObstacleMapEncoder enc(config::MapConfig{}, laser);
  std::vector<uint8_t> longer(kFrames * kFrameSize);
  std::vector<uint8_t> exact(kFrames * kFrameSize);
  enc.EncodeBinary(WindowOf(twelve), longer.data());
  enc.EncodeBinary(WindowOf(scene.frames), exact.data());
  EXPECT_EQ(longer, exact);
}

TEST(ObstacleMapEncoder, FloatOutputEqualsBinaryOutput) {
  const config::LaserConfig laser;
  const CrowdScene scene(laser);
  const ObstacleMapEncoder enc(config::MapConfig{}, laser);
  for (const std::size_t n : {std::size_t{2}, std::size_t{10}}) {
    const std::vector<ScanFrame> frames(scene.frames.end() - n, scene.frames.end());
    std::vector<uint8_t> bytes(kFrames * kFrameSize);
    std::vector<float> floats(kFrames * kFrameSize, 0.5f);
    enc.EncodeBinary(WindowOf(frames), bytes.data());
    enc.Encode(WindowOf(frames), floats.data());
    EXPECT_EQ(floats, std::vector<float>(bytes.begin(), bytes.end())) << n;
  }
}

TEST(ObstacleMapEncoder, RejectsEmptyWindowsAndWrongScanSizes) {
  const ObstacleMapEncoder enc(config::MapConfig{}, config::LaserConfig{});
  std::vector<uint8_t> bytes(kFrames * kFrameSize);
  std::vector<float> floats(kFrames * kFrameSize);
  EXPECT_THROW(enc.EncodeBinary({}, bytes.data()), std::invalid_argument);
  EXPECT_THROW(enc.Encode({}, floats.data()), std::invalid_argument);
  const ScanFrame short_scan{Scan(359, 4.0f), {}};
  try {
    enc.EncodeBinary({&short_scan}, bytes.data());
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("359"));
    EXPECT_THAT(e.what(), HasSubstr("360"));
  }
}

TEST(AngleRangeEncoder, NewestScanAloneMapsBeamToBin) {
  const config::LaserConfig laser;
  const CrowdScene scene(laser);
  const AngleRangeEncoder enc(1, 360, laser);
  EXPECT_EQ(enc.shape(), (std::vector<int64_t>{1, 360}));
  std::vector<float> out(360);
  enc.Encode(WindowOf(scene.frames), out.data());
  const Scan& newest = scene.frames.back().ranges;
  for (std::size_t i = 0; i < 360; ++i) EXPECT_FLOAT_EQ(out[i], newest[i] / 4.0f) << i;
}

TEST(AngleRangeEncoder, StaticObstacleLandsInTheSameBinsFromTwoPoses) {
  const config::LaserConfig laser;
  const std::vector<Circle> world = {{{2.5, 1.0}, 0.25}};
  const Pose2 a{0.0, 0.0, 0.0};
  const Pose2 b{0.3, 0.1, 0.2};
  const std::vector<ScanFrame> frames = {{CastScan(laser, a, world), a},
                                         {CastScan(laser, b, world), b}};
  const AngleRangeEncoder enc(2, 180, laser);
  std::vector<float> out(2 * 180);
  enc.Encode(WindowOf(frames), out.data());
  const auto extent = [&](int k) {
    int first = -1;
    int last = -1;
    float nearest = 1.0f;
    for (int i = 0; i < 180; ++i) {
      const float v = out[k * 180 + i];
      if (v < 1.0f) {
        if (first < 0) first = i;
        last = i;
        nearest = std::min(nearest, v);
      }
    }
    return std::make_tuple(first, last, nearest);
  };
  const auto [first0, last0, near0] = extent(0);
  const auto [first1, last1, near1] = extent(1);
  ASSERT_GE(first1, 0);
  EXPECT_NEAR(first0, first1, 1);
  EXPECT_NEAR(last0, last1, 1);
  EXPECT_NEAR(near0, near1, 0.01);
  // Seen from b the obstacle is left of centre (bins 90..179) after the 0.2 rad turn, too.
  EXPECT_GT(first1, 90);
}

TEST(AngleRangeEncoder, RejectsEmptyWindowsAndWrongScanSizes) {
  const AngleRangeEncoder enc(10, 360, config::LaserConfig{});
  std::vector<float> out(10 * 360);
  EXPECT_THROW(enc.Encode({}, out.data()), std::invalid_argument);
  const ScanFrame wrong{Scan(100, 4.0f), {}};
  EXPECT_THROW(enc.Encode({&wrong}, out.data()), std::invalid_argument);
}

TEST(RawScanEncoder, NormalisesTheLastScans) {
  const config::LaserConfig laser;
  const CrowdScene scene(laser);
  const RawScanEncoder enc(3, laser);
  EXPECT_EQ(enc.shape(), (std::vector<int64_t>{3, 360}));
  EXPECT_EQ(enc.frames(), 3u);
  std::vector<float> out(3 * 360);
  enc.Encode(WindowOf(scene.frames), out.data());
  for (int k = 0; k < 3; ++k) {
    const Scan& scan = scene.frames[kFrames - 3 + k].ranges;
    for (int i = 0; i < 360; ++i) {
      EXPECT_FLOAT_EQ(out[k * 360 + i], scan[i] / 4.0f);
      EXPECT_LE(out[k * 360 + i], 1.0f);
    }
  }
  // One scan fills all three rows.
  enc.Encode({&scene.frames[0]}, out.data());
  for (int i = 0; i < 360; ++i) {
    EXPECT_FLOAT_EQ(out[i], scene.frames[0].ranges[i] / 4.0f);
    EXPECT_EQ(out[360 + i], out[i]);
    EXPECT_EQ(out[720 + i], out[i]);
  }
}

TEST(RawScanEncoder, RejectsEmptyWindowsAndWrongScanSizes) {
  const RawScanEncoder enc(3, config::LaserConfig{});
  std::vector<float> out(3 * 360);
  EXPECT_THROW(enc.Encode({}, out.data()), std::invalid_argument);
  const ScanFrame wrong{Scan(361, 4.0f), {}};
  try {
    enc.Encode({&wrong}, out.data());
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("361"));
    EXPECT_THAT(e.what(), HasSubstr("360"));
  }
}

TEST(MakeEncoder, PicksByKind) {
  config::Config cfg;
  cfg.mutable_map()->set_frames(6);
  cfg.mutable_encoder()->set_angle_bins(90);
  cfg.mutable_encoder()->set_raw_frames(4);

  cfg.mutable_encoder()->set_kind(config::OBSTACLE_MAP);
  std::unique_ptr<ObservationEncoder> enc = MakeEncoder(cfg);
  EXPECT_NE(dynamic_cast<ObstacleMapEncoder*>(enc.get()), nullptr);
  EXPECT_EQ(enc->shape(), (std::vector<int64_t>{6, 80, 160}));

  cfg.mutable_encoder()->set_kind(config::ANGLE_RANGE);
  enc = MakeEncoder(cfg);
  EXPECT_NE(dynamic_cast<AngleRangeEncoder*>(enc.get()), nullptr);
  EXPECT_EQ(enc->shape(), (std::vector<int64_t>{6, 90}));

  cfg.mutable_encoder()->set_kind(config::RAW_SCANS);
  enc = MakeEncoder(cfg);
  EXPECT_NE(dynamic_cast<RawScanEncoder*>(enc.get()), nullptr);
  EXPECT_EQ(enc->shape(), (std::vector<int64_t>{4, 360}));
}

}  // namespace
}  // namespace socnav::sim
