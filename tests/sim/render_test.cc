#include "sim/render.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace socnav::sim {
namespace {

// The renderer's fixed colours (BGR).
const cv::Vec3b kWhite(255, 255, 255);
const cv::Vec3b kBlack(0, 0, 0);
const cv::Vec3b kObstacle(90, 90, 90);
const cv::Vec3b kAgent0(200, 60, 20);
const cv::Vec3b kAgent1(30, 30, 220);

constexpr int kMarginPx = 20;
constexpr double kPxPerM = 50.0;

// Coordinates used below are odd multiples of 0.01 m, which land on pixel centres at 50 px/m.
std::string TempPng(const std::string& name) { return testing::TempDir() + "render_" + name; }

// A 12 m x 8 m walled arena with a box rotated by 90 degrees and a cylinder.
ScenarioLayout TestLayout() {
  ScenarioLayout layout;
  layout.width = 12.0;
  layout.height = 8.0;
  layout.walls = true;
  Obstacle box;
  box.shape = ObstacleShape::kBox;
  box.pose = {2.01, 1.01, M_PI / 2};
  box.half_x = 1.0;
  box.half_y = 0.2;
  Obstacle cylinder;
  cylinder.shape = ObstacleShape::kCylinder;
  cylinder.pose = {-3.01, -2.01, 0.0};
  cylinder.radius = 0.5;
  layout.obstacles = {box, cylinder};
  return layout;
}

// The pixel (row, col) that world point (x, y) falls in.
cv::Point2i PixelOf(const ScenarioLayout& layout, double x, double y) {
  return {static_cast<int>(std::floor(kMarginPx + (x + 0.5 * layout.width) * kPxPerM)),
          static_cast<int>(std::floor(kMarginPx + (0.5 * layout.height - y) * kPxPerM))};
}

cv::Vec3b ColorAt(const cv::Mat& image, const ScenarioLayout& layout, double x, double y) {
  const cv::Point2i p = PixelOf(layout, x, y);
  return image.at<cv::Vec3b>(p.y, p.x);
}

config::LaserConfig ThreeBeamLaser() {
  config::LaserConfig laser;
  laser.set_beams(3);
  laser.set_fov_min_deg(-90.0);
  laser.set_fov_max_deg(90.0);
  laser.set_range_max_m(4.0);
  return laser;
}

AgentState Agent(double x, double y, double yaw, Vec2 goal, AgentStatus status) {
  AgentState a;
  a.pose = {x, y, yaw};
  a.goal = goal;
  a.radius = 0.3;
  a.status = status;
  return a;
}

cv::Mat ReadColor(const std::string& path) {
  cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
  EXPECT_FALSE(image.empty()) << path;
  return image;
}

TEST(Render, WorldImageSizeFollowsArenaAndScale) {
  const ScenarioLayout layout = TestLayout();
  const std::string path = TempPng("size.png");
  RenderWorldPng(path, layout, {}, {}, ThreeBeamLaser(), kPxPerM);
  cv::Mat image = ReadColor(path);
  EXPECT_EQ(image.cols, 12 * 50 + 2 * kMarginPx);
  EXPECT_EQ(image.rows, 8 * 50 + 2 * kMarginPx);
  RenderWorldPng(path, layout, {}, {}, ThreeBeamLaser(), 20.0);
  image = ReadColor(path);
  EXPECT_EQ(image.cols, 12 * 20 + 2 * kMarginPx);
  EXPECT_EQ(image.rows, 8 * 20 + 2 * kMarginPx);
}

TEST(Render, WorldDrawsRotatedBoxCylinderWallsAndFreeSpace) {
  ScenarioLayout layout = TestLayout();
  const std::string path = TempPng("obstacles.png");
  RenderWorldPng(path, layout, {}, {}, ThreeBeamLaser(), kPxPerM);
  cv::Mat image = ReadColor(path);
  // The box's long axis points along world y after the 90-degree turn.
  EXPECT_EQ(ColorAt(image, layout, 2.01, 1.01), kObstacle);
  EXPECT_EQ(ColorAt(image, layout, 2.01, 1.81), kObstacle);
  EXPECT_EQ(ColorAt(image, layout, 2.81, 1.01), kWhite);
  EXPECT_EQ(ColorAt(image, layout, -3.01, -2.01), kObstacle);
  EXPECT_EQ(ColorAt(image, layout, -3.01 + 0.35, -2.01), kObstacle);
  EXPECT_EQ(ColorAt(image, layout, -3.01 + 0.71, -2.01), kWhite);
  EXPECT_EQ(ColorAt(image, layout, 0.01, 3.01), kWhite);
  // The wall runs along the arena's edge: the left edge at x = -6 is pixel column kMarginPx.
  const int mid_row = image.rows / 2;
  EXPECT_EQ(image.at<cv::Vec3b>(mid_row, kMarginPx), kBlack);
  EXPECT_EQ(image.at<cv::Vec3b>(mid_row, kMarginPx + 5), kWhite);

  layout.walls = false;
  RenderWorldPng(path, layout, {}, {}, ThreeBeamLaser(), kPxPerM);
  image = ReadColor(path);
  EXPECT_NE(image.at<cv::Vec3b>(mid_row, kMarginPx), kBlack);
}

TEST(Render, WorldDrawsAgentsHeadingsGoalsAndFinishedHollow) {
  const ScenarioLayout layout = TestLayout();
  const std::vector<AgentState> agents = {
      Agent(-1.01, 0.01, 0.0, {4.01, 3.01}, AgentStatus::kRunning),
      Agent(1.01, -2.01, 0.0, {-4.99, 3.01}, AgentStatus::kArrived)};
  const std::string path = TempPng("agents.png");
  RenderWorldPng(path, layout, agents, {}, ThreeBeamLaser(), kPxPerM);
  const cv::Mat image = ReadColor(path);
  EXPECT_EQ(ColorAt(image, layout, -1.01, 0.01), kAgent0);
  // The heading tick (black) runs from half the radius to 1.5 radii ahead, here along +x.
  EXPECT_EQ(ColorAt(image, layout, -1.01 + 0.31, 0.01), kBlack);
  EXPECT_EQ(ColorAt(image, layout, -1.01 - 0.21, 0.01), kAgent0);
  // Goals: the centre of the cross is in the agent's colour.
  EXPECT_EQ(ColorAt(image, layout, 4.01, 3.01), kAgent0);
  EXPECT_EQ(ColorAt(image, layout, 4.01, 3.01 - 0.11), kWhite);
  // The finished agent is a ring: its centre is background, its rim is tinted but not solid.
  EXPECT_EQ(ColorAt(image, layout, 1.01, -2.01), kWhite);
  const cv::Vec3b rim = ColorAt(image, layout, 1.01, -2.01 - 0.3);
  EXPECT_NE(rim, kWhite);
  EXPECT_NE(rim, kAgent1);
}

TEST(Render, WorldDrawsLaserReturnsOnlyBelowRangeMax) {
  const ScenarioLayout layout = TestLayout();
  const config::LaserConfig laser = ThreeBeamLaser();
  // Agent 0 faces +y: its middle beam points up, its right beam (-90 degrees) along +x.
  const std::vector<AgentState> agents = {
      Agent(-1.01, -1.01, M_PI / 2, {-5.01, -3.01}, AgentStatus::kRunning),
      Agent(4.01, -3.01, 0.0, {5.01, -3.01}, AgentStatus::kRunning)};
  const std::vector<Scan> scans = {{4.0f, 2.0f, 4.0f}, {}};
  const std::string path = TempPng("laser.png");
  RenderWorldPng(path, layout, agents, scans, laser, kPxPerM);
  const cv::Mat image = ReadColor(path);
  EXPECT_EQ(ColorAt(image, layout, -1.01, 0.99), kAgent0);
  EXPECT_EQ(ColorAt(image, layout, -1.01, 0.99 + 0.15), kWhite);
  EXPECT_EQ(ColorAt(image, layout, -1.01 + 4.0, -1.01), kWhite);
  EXPECT_EQ(ColorAt(image, layout, -1.01 - 4.0, -1.01), kWhite);
}

TEST(Render, WorldRejectsMismatchedScansAndBadScale) {
  const ScenarioLayout layout = TestLayout();
  const std::vector<AgentState> agents = {
      Agent(0.01, 0.01, 0.0, {1.01, 1.01}, AgentStatus::kRunning)};
  const std::string path = TempPng("bad.png");
  const config::LaserConfig laser = ThreeBeamLaser();
  EXPECT_THROW(RenderWorldPng(path, layout, agents, {{}, {}}, laser), std::invalid_argument);
  EXPECT_THROW(RenderWorldPng(path, layout, agents, {{1.0f, 2.0f}}, laser), std::invalid_argument);
  EXPECT_THROW(RenderWorldPng(path, layout, agents, {}, laser, 0.0), std::invalid_argument);
  EXPECT_THROW(RenderTrajectoriesPng(path, layout, {}, {}, -1.0), std::invalid_argument);
  EXPECT_THROW(RenderTrajectoriesPng(path, layout, {{}}), std::invalid_argument);
  EXPECT_NO_THROW(RenderWorldPng(path, layout, agents, {{}}, laser));
}

TEST(Render, TrajectoriesFollowThePolylineWithStartAndGoalMarkers) {
  ScenarioLayout layout = TestLayout();
  AgentSpawn a0;
  a0.start = {-4.01, -2.99, 0.0};
  a0.goal = {2.99, 2.99};
  AgentSpawn a1;
  a1.start = {4.99, -3.01, M_PI};
  a1.goal = {-4.99, 3.01};
  layout.agents = {a0, a1};
  const std::vector<std::vector<Pose2>> trajectories = {
      {{-4.01, -2.99, 0.0}, {0.01, -2.99, 0.0}, {0.01, 2.99, M_PI / 2}},
      {{4.99, -3.01, M_PI}, {4.99, -1.01, M_PI / 2}}};
  const std::string path = TempPng("trajectories.png");
  RenderTrajectoriesPng(path, layout, trajectories, {}, kPxPerM);
  const cv::Mat image = ReadColor(path);
  EXPECT_EQ(image.cols, 12 * 50 + 2 * kMarginPx);
  EXPECT_EQ(image.rows, 8 * 50 + 2 * kMarginPx);
  EXPECT_EQ(ColorAt(image, layout, -2.01, -2.99), kAgent0);
  EXPECT_EQ(ColorAt(image, layout, 0.01, 0.01), kAgent0);
  EXPECT_EQ(ColorAt(image, layout, 0.01 + 0.11, 0.01), kWhite);
  EXPECT_EQ(ColorAt(image, layout, -2.01, -2.99 + 0.11), kWhite);
  EXPECT_EQ(ColorAt(image, layout, -4.01, -2.99 + 0.05), kAgent0);  // start dot
  EXPECT_EQ(ColorAt(image, layout, 2.99, 2.99), kAgent0);           // goal cross
  EXPECT_EQ(ColorAt(image, layout, 4.99, -2.01), kAgent1);
  EXPECT_EQ(ColorAt(image, layout, -4.99, 3.01), kAgent1);
  EXPECT_EQ(ColorAt(image, layout, -3.01, -2.01), kObstacle);
}

TEST(Render, PedestriansAreDrawnInTheirOwnGrey) {
  const cv::Vec3b pedestrian(150, 150, 150);
  ScenarioLayout layout = TestLayout();
  AgentSpawn a0;
  a0.start = {-4.01, -2.99, 0.0};
  a0.goal = {2.99, 2.99};
  layout.agents = {a0};
  PedestrianSpawn p0;
  p0.start = {-4.99, 2.01};
  p0.goal = {4.99, 2.01};
  layout.pedestrians = {p0};
  const std::string path = TempPng("pedestrians.png");
  RenderTrajectoriesPng(path, layout, {{{-4.01, -2.99, 0.0}, {0.01, -2.99, 0.0}}},
                        {{{-4.99, 2.01}, {0.01, 2.01}}}, kPxPerM);
  const cv::Mat image = ReadColor(path);
  EXPECT_EQ(ColorAt(image, layout, -2.01, 2.01), pedestrian);  // its path
  EXPECT_EQ(ColorAt(image, layout, -4.99, 2.01), pedestrian);  // start dot
  EXPECT_EQ(ColorAt(image, layout, 4.99, 2.01), pedestrian);   // goal cross
  EXPECT_EQ(ColorAt(image, layout, -2.01, -2.99), kAgent0);
  EXPECT_THROW(RenderTrajectoriesPng(path, layout, {{}}, {{}, {}}), std::invalid_argument);
}

TEST(Render, MapStackOverlaysFramesNewestBrightest) {
  constexpr int kFrames = 3, kRows = 4, kCols = 5, kScale = 4;
  std::vector<uint8_t> stack(kFrames * kRows * kCols, 0);
  auto set = [&](int k, int r, int c) { stack[(k * kRows + r) * kCols + c] = 1; };
  set(0, 0, 0);                              // oldest only
  set(1, 1, 2);                              // middle only
  set(2, 2, 3);                              // newest only
  set(0, 3, 4), set(1, 3, 4);                // oldest and middle: middle wins
  set(0, 3, 0), set(1, 3, 0), set(2, 3, 0);  // all three: newest wins
  const int oldest = 60 + 195 * 1 / 3, middle = 60 + 195 * 2 / 3;
  std::vector<std::vector<int>> expected(kRows, std::vector<int>(kCols, 0));
  expected[0][0] = oldest;
  expected[1][2] = middle;
  expected[2][3] = 255;
  expected[3][4] = middle;
  expected[3][0] = 255;

  const std::string path = TempPng("stack.png");
  RenderMapStackPng(path, stack.data(), kFrames, kRows, kCols, kScale);
  const cv::Mat image = cv::imread(path, cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(image.empty());
  ASSERT_EQ(image.type(), CV_8UC1);
  const int strip = 4 * kScale + 4;
  EXPECT_EQ(image.rows, kRows * kScale + strip);
  EXPECT_EQ(image.cols, kCols * kScale);
  for (int y = 0; y < kRows * kScale; ++y) {
    for (int x = 0; x < kCols * kScale; ++x) {
      ASSERT_EQ(image.at<uint8_t>(y, x), expected[y / kScale][x / kScale])
          << "pixel (" << y << ", " << x << ")";
    }
  }
  // The robot marker sits in the strip under the middle of the bottom edge.
  EXPECT_GT(image.at<uint8_t>(kRows * kScale + strip / 2, kCols * kScale / 2), 0);
  EXPECT_EQ(image.at<uint8_t>(kRows * kScale + strip / 2, 0), 0);

  RenderMapStackPng(path, stack.data() + 2 * kRows * kCols, 1, kRows, kCols, 1);
  const cv::Mat single = cv::imread(path, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(single.rows, kRows + 8);
  EXPECT_EQ(single.at<uint8_t>(2, 3), 255);
  EXPECT_EQ(single.at<uint8_t>(0, 0), 0);
}

TEST(Render, MapStackRejectsBadArguments) {
  const std::vector<uint8_t> stack(16, 0);
  const std::string path = TempPng("stack_bad.png");
  EXPECT_THROW(RenderMapStackPng(path, nullptr, 1, 4, 4), std::invalid_argument);
  EXPECT_THROW(RenderMapStackPng(path, stack.data(), 0, 4, 4), std::invalid_argument);
  EXPECT_THROW(RenderMapStackPng(path, stack.data(), 1, -4, 4), std::invalid_argument);
  EXPECT_THROW(RenderMapStackPng(path, stack.data(), 1, 4, 0), std::invalid_argument);
  EXPECT_THROW(RenderMapStackPng(path, stack.data(), 1, 4, 4, 0), std::invalid_argument);
}

// Expects `write` to throw std::runtime_error whose message names `path`.
template <typename Fn>
void ExpectWriteErrorNaming(const std::string& path, Fn write) {
  try {
    write();
    ADD_FAILURE() << "no exception writing " << path;
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(Render, UnwritablePathThrowsNamingIt) {
  const std::string path = "/nonexistent-dir/x.png";
  const ScenarioLayout layout = TestLayout();
  const std::vector<uint8_t> stack(16, 1);
  ExpectWriteErrorNaming(path, [&] { RenderWorldPng(path, layout, {}, {}, ThreeBeamLaser()); });
  ExpectWriteErrorNaming(path, [&] { RenderTrajectoriesPng(path, layout, {}); });
  ExpectWriteErrorNaming(path, [&] { RenderMapStackPng(path, stack.data(), 1, 4, 4); });
}

}  // namespace
}  // namespace socnav::sim
