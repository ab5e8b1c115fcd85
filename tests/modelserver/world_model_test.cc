#include "modelserver/world_model.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <cstring>
#include <initializer_list>
#include <random>
#include <vector>

#include "common/config_loader.h"
#include "modelserver/ego_motion.h"
#include "modelserver/ensemble.h"
#include "modelserver/map_metrics.h"
#include "sim/crowd_env.h"
#include "sim/encoders.h"
#include "sim/scripted_policy.h"
#include "sim/state_normalization.h"

namespace socnav::modelserver {
namespace {

config::Config Smoke() {
  return common::LoadConfig(std::string(SOCNAV_SOURCE_DIR) + "/deploy/configs/smoke.textproto");
}

// Normalized velocity and action tensors [1, 2] for a robot at `current` commanded `command`.
struct Motion {
  torch::Tensor velocity;
  torch::Tensor action;
};

Motion MakeMotion(const config::SimConfig& sim, sim::Velocity current, sim::Velocity command) {
  const sim::VelocityLimits limits = sim::LimitsFromConfig(sim);
  const std::array<float, 2> v = sim::NormalizeVelocity(current, limits);
  return {torch::tensor({{v[0], v[1]}}),
          torch::tensor({{static_cast<float>(2.0 * command.v / limits.max_v - 1.0),
                          static_cast<float>(command.w / limits.max_w)}})};
}

// Continuous pixel coordinates (row, col) of a point (x ahead, y left) per sim/encoders.h.
std::array<double, 2> PixelOf(const config::MapConfig& map, double x, double y) {
  return {map.rows() - 0.5 - x / map.resolution_m(),
          map.cols() / 2.0 - 0.5 - y / map.resolution_m()};
}

// Intensity-weighted centroid (row, col) of a [1, 1, H, W] map.
std::array<double, 2> Centroid(const torch::Tensor& map) {
  const torch::Tensor m = map.squeeze();
  const torch::Tensor rows = torch::arange(m.size(0), torch::kFloat).unsqueeze(1);
  const torch::Tensor cols = torch::arange(m.size(1), torch::kFloat).unsqueeze(0);
  const double total = m.sum().item<double>();
  return {(m * rows).sum().item<double>() / total, (m * cols).sum().item<double>() / total};
}

class WorldModelWarp : public ::testing::Test {
 protected:
  WorldModelWarp() : cfg_(Smoke()), ego_(cfg_.sim(), cfg_.map()) {}

  // Warps a map with one pixel set at (x, y) metres and returns the centroid, the peak and the
  // expected position from the sim's kinematics.
  void Check(sim::Velocity current, sim::Velocity command, double x, double y) {
    const config::MapConfig& map = cfg_.map();
    const std::array<double, 2> at = PixelOf(map, x, y);
    torch::Tensor input = torch::zeros({1, 1, map.rows(), map.cols()});
    input[0][0][static_cast<int64_t>(at[0])][static_cast<int64_t>(at[1])] = 1.0f;
    const Motion m = MakeMotion(cfg_.sim(), current, command);
    const EgoBatch ego = ego_.Compute(m.velocity, torch::tensor({{0.5f, 0.5f}}), m.action);
    const torch::Tensor out = EgoMotion::Warp(input, ego.theta, false);

    const sim::VelocityLimits limits = sim::LimitsFromConfig(cfg_.sim());
    const sim::Pose2 delta =
        sim::IntegrateUnicycle({}, sim::ApplyLimits(current, command, limits), cfg_.sim().step_s());
    // The pixel centre's metric position moved into the next frame.
    const double cx = (map.rows() - std::floor(at[0]) - 0.5) * map.resolution_m();
    const double cy = (map.cols() / 2.0 - std::floor(at[1]) - 0.5) * map.resolution_m();
    const sim::Vec2 p = sim::ToLocal(delta, {cx, cy});
    const std::array<double, 2> want = PixelOf(map, p.x, p.y);
    const std::array<double, 2> got = Centroid(out);
    EXPECT_NEAR(got[0], want[0], 0.25) << "row";
    EXPECT_NEAR(got[1], want[1], 0.25) << "col";
    const int64_t peak = out.flatten().argmax().item<int64_t>();
    EXPECT_LE(std::abs(peak / map.cols() - want[0]), 1.0);
    EXPECT_LE(std::abs(peak % map.cols() - want[1]), 1.0);
  }

  config::Config cfg_;
  EgoMotion ego_;
};

TEST_F(WorldModelWarp, StraightMotionMovesAPixelDownByVDtOverResolution) {
  const config::MapConfig& map = cfg_.map();
  for (const double v : {0.5, 1.0}) {
    const std::array<double, 2> at = PixelOf(map, 2.0, 0.0);
    const int64_t r = static_cast<int64_t>(at[0]);
    const int64_t c = static_cast<int64_t>(at[1]);
    torch::Tensor input = torch::zeros({1, 1, map.rows(), map.cols()});
    input[0][0][r][c] = 1.0f;
    const Motion m = MakeMotion(cfg_.sim(), {v, 0.0}, {v, 0.0});
    const EgoBatch ego = ego_.Compute(m.velocity, torch::tensor({{0.5f, 0.5f}}), m.action);
    const torch::Tensor out = EgoMotion::Warp(input, ego.theta, false);
    const int64_t shift = std::lround(v * cfg_.sim().step_s() / map.resolution_m());
    EXPECT_NEAR(out[0][0][r + shift][c].item<float>(), 1.0f, 1e-4) << "v = " << v;
    EXPECT_NEAR(out.sum().item<float>(), 1.0f, 1e-4);
    const torch::Tensor nearest = EgoMotion::Warp(input, ego.theta, true);
    EXPECT_EQ(nearest[0][0][r + shift][c].item<float>(), 1.0f);
  }
}

TEST_F(WorldModelWarp, FractionalMotionKeepsTheCentroidOnTheKinematicPosition) {
  Check({0.75, 0.0}, {0.75, 0.0}, 2.0, 0.3);
  Check({0.3, 0.0}, {0.9, 0.0}, 1.0, -1.0);  // the velocity limit allows 0.35 m/s
}

TEST_F(WorldModelWarp, TurningRotatesAboutTheRobotPosition) {
  // Turning left in place: a point ahead moves right (to larger columns), same distance.
  Check({0.0, 1.0}, {0.0, 1.0}, 2.0, 0.0);
  Check({0.0, -1.5}, {0.0, -1.5}, 3.0, 1.0);
  const config::MapConfig& map = cfg_.map();
  torch::Tensor input = torch::zeros({1, 1, map.rows(), map.cols()});
  const std::array<double, 2> at = PixelOf(map, 2.0, 0.0);
  input[0][0][static_cast<int64_t>(at[0])][static_cast<int64_t>(at[1])] = 1.0f;
  const Motion m = MakeMotion(cfg_.sim(), {0.0, 1.0}, {0.0, 1.0});
  const EgoBatch ego = ego_.Compute(m.velocity, torch::tensor({{0.5f, 0.5f}}), m.action);
  const std::array<double, 2> got = Centroid(EgoMotion::Warp(input, ego.theta, false));
  EXPECT_GT(got[1], std::floor(at[1]) + 2.0);  // 2 m · 0.1 rad = 4 px to the right
  const double radius = std::hypot(map.rows() - got[0] - 0.5, map.cols() / 2.0 - got[1] - 0.5);
  EXPECT_NEAR(radius * map.resolution_m(), 2.025, 0.05);
}

TEST_F(WorldModelWarp, ArcMotionMatchesTheKinematicsEverywhere) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> v(0.0, 1.0), w(-1.5, 1.5), x(0.5, 3.5), y(-3.5, 3.5);
  for (int i = 0; i < 10; ++i) {
    const sim::Velocity current{v(rng), w(rng)};
    Check(current, current, x(rng), y(rng));
  }
}

// The map of static obstacles `map0` (frame 0, [rows, cols]) as seen from `pose` (in frame 0),
// cell by cell from the pixel convention of sim/encoders.h; a cell whose centre does not land on
// a pixel centre of frame 0 (within 1e-3 px) takes the nearest one, and -1 marks such a cell.
torch::Tensor SeenFrom(const torch::Tensor& map0, const config::MapConfig& map,
                       const sim::Pose2& pose, bool* all_on_centres) {
  const int64_t rows = map.rows();
  const int64_t cols = map.cols();
  const double res = map.resolution_m();
  torch::Tensor out = torch::zeros({rows, cols}, torch::kUInt8);
  *all_on_centres = true;
  for (int64_t r = 0; r < rows; ++r) {
    for (int64_t c = 0; c < cols; ++c) {
      const sim::Vec2 local{(rows - r - 0.5) * res, (cols / 2.0 - c - 0.5) * res};
      const sim::Vec2 p = sim::ToWorld(pose, local);
      const double r0 = rows - 0.5 - p.x / res;
      const double c0 = cols / 2.0 - 0.5 - p.y / res;
      const int64_t ri = std::lround(r0);
      const int64_t ci = std::lround(c0);
      if (std::abs(r0 - ri) > 1e-3 || std::abs(c0 - ci) > 1e-3) *all_on_centres = false;
      if (ri >= 0 && ri < rows && ci >= 0 && ci < cols) out[r][c] = map0[ri][ci];
    }
  }
  return out;
}

TEST(KinematicCopy, MovesAStaticMapExactlyUnderATranslatedAndRotatedRobot) {
  // Step 1 drives 8 px straight ahead; steps 2 and 3 turn 45 degrees each on a 10 px radius,
  // so after step 3 the robot has moved (18, 10) px and turned 90 degrees: every pixel centre
  // lands on a pixel centre, and only one warp by the composed motion copies it exactly (two
  // nearest warps would round at the 45 degree pose in between).
  config::Config cfg = Smoke();
  config::SimConfig& sim = *cfg.mutable_sim();
  sim.set_step_s(M_PI / 6.0);
  sim.set_max_v(2.0);
  sim.set_max_w(1.5);
  sim.set_max_dv(10.0);
  sim.set_max_dw(10.0);
  config::MapConfig& map = *cfg.mutable_map();
  map.set_rows(24);
  map.set_cols(32);
  map.set_resolution_m(0.1);
  const EgoMotion ego(sim, map);
  const sim::Velocity straight{0.8 / sim.step_s(), 0.0};
  const sim::Velocity turn{1.5, 1.5};
  const Motion first = MakeMotion(sim, straight, straight);
  const Motion turning = MakeMotion(sim, turn, turn);
  const torch::Tensor actions = torch::stack({first.action, turning.action, turning.action}, 1);

  torch::manual_seed(3);
  const torch::Tensor map0 = torch::rand({map.rows(), map.cols()}).lt(0.15).to(torch::kUInt8);
  const torch::Tensor copy =
      ego.KinematicCopy(map0.unsqueeze(0), first.velocity, torch::tensor({{0.5f, 0.5f}}), actions);
  ASSERT_EQ(copy.sizes(), (std::vector<int64_t>{1, 3, map.rows(), map.cols()}));
  ASSERT_EQ(copy.scalar_type(), torch::kUInt8);

  sim::Pose2 pose;
  const sim::Velocity velocities[] = {straight, turn, turn};
  for (int64_t t = 0; t < 3; ++t) {
    pose = sim::IntegrateUnicycle(pose, velocities[t], sim.step_s());
    bool on_centres = false;
    const torch::Tensor want = SeenFrom(map0, map, pose, &on_centres);
    const torch::Tensor got = copy[0][t];
    const int64_t wrong = got.ne(want).sum().item<int64_t>();
    if (t == 1) {
      // At 45 degrees cell centres fall between pixels; nearest sampling in float and the
      // rounding here in double may pick different neighbours only where a centre lies within
      // float error of a pixel boundary.
      EXPECT_FALSE(on_centres);
      EXPECT_LE(wrong, 3) << "step 2";
      continue;
    }
    EXPECT_TRUE(on_centres) << "step " << t + 1 << " should map pixels onto pixels";
    EXPECT_EQ(wrong, 0) << "step " << t + 1;
    EXPECT_GT(want.sum().item<int64_t>(), 20) << "step " << t + 1 << " sees too few obstacles";
  }
  EXPECT_NEAR(pose.x, 1.8, 1e-9);
  EXPECT_NEAR(pose.y, 1.0, 1e-9);
  EXPECT_NEAR(pose.yaw, M_PI / 2.0, 1e-9);
}

TEST(KinematicCopy, RejectsActionsOfAnotherBatch) {
  const config::Config cfg = Smoke();
  const EgoMotion ego(cfg.sim(), cfg.map());
  const torch::Tensor maps = torch::zeros({2, cfg.map().rows(), cfg.map().cols()});
  EXPECT_THROW(
      ego.KinematicCopy(maps, torch::zeros({2, 2}), torch::zeros({2, 2}), torch::zeros({3, 1, 2})),
      std::invalid_argument);
}

TEST(MapMetrics, CountsOccupiedCellsAndTheMovingOnes) {
  // Step 1: predicted occupied (>= 0.5) at (0,0) and (1,0), truly occupied at (0,0) and (1,1);
  // the copy has only (0,0), so (1,1) is the one moving cell. Step 2: nothing anywhere.
  const torch::Tensor predicted =
      torch::tensor({0.9f, 0.2f, 0.6f, 0.3f, 0.1f, 0.1f, 0.1f, 0.1f}).view({1, 2, 2, 2});
  const torch::Tensor truth =
      torch::tensor({1, 0, 0, 1, 0, 0, 0, 0}, torch::kUInt8).view({1, 2, 2, 2});
  const torch::Tensor copy =
      torch::tensor({1, 0, 0, 0, 0, 0, 0, 0}, torch::kUInt8).view({1, 2, 2, 2});
  const std::vector<MapMetrics> m = StepwiseMapMetrics(predicted, truth, copy);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_NEAR(m[0].mse, (0.01 + 0.04 + 0.36 + 0.49) / 4.0, 1e-6);
  EXPECT_DOUBLE_EQ(m[0].precision, 0.5);
  EXPECT_DOUBLE_EQ(m[0].recall, 0.5);
  EXPECT_DOUBLE_EQ(m[0].iou, 1.0 / 3.0);
  EXPECT_NEAR(m[0].moving_mse, 0.49, 1e-6);
  EXPECT_DOUBLE_EQ(m[0].moving_fraction, 0.25);
  EXPECT_NEAR(m[1].mse, 0.01, 1e-6);
  EXPECT_TRUE(std::isnan(m[1].precision));
  EXPECT_TRUE(std::isnan(m[1].recall));
  EXPECT_TRUE(std::isnan(m[1].iou));
  EXPECT_TRUE(std::isnan(m[1].moving_mse));
  EXPECT_DOUBLE_EQ(m[1].moving_fraction, 0.0);
  EXPECT_THROW(StepwiseMapMetrics(predicted, truth.select(1, 0), copy), std::invalid_argument);
}

// Ranges from pose `pose` to the world wall x = wall_x for every beam (range_max: no return).
sim::Scan WallScan(const config::LaserConfig& laser, const sim::Pose2& pose, double wall_x) {
  sim::Scan scan;
  for (const double a : sim::BeamAngles(laser)) {
    const double c = std::cos(pose.yaw + a);
    const double r = c > 1e-6 ? (wall_x - pose.x) / c : 1e9;
    scan.push_back(static_cast<float>(r < laser.range_max_m() ? r : laser.range_max_m()));
  }
  return scan;
}

TEST_F(WorldModelWarp, WarpedMapAgreesWithTheEncoderInTheNextFrame) {
  config::MapConfig map = cfg_.map();
  map.set_frames(1);
  config::LaserConfig laser = cfg_.laser();
  laser.set_beams(720);
  const sim::ObstacleMapEncoder encoder(map, laser);
  const int64_t rows = map.rows();
  const int64_t cols = map.cols();
  for (const sim::Velocity vel :
       {sim::Velocity{1.0, 0.0}, sim::Velocity{0.6, 1.2}, sim::Velocity{0.2, -1.4}}) {
    const sim::Pose2 next = sim::IntegrateUnicycle({}, vel, cfg_.sim().step_s());
    const sim::ScanFrame now{WallScan(laser, {}, 2.5), {}};
    const sim::ScanFrame later{WallScan(laser, next, 2.5), next};
    torch::Tensor a = torch::zeros({1, 1, rows, cols}, torch::kUInt8);
    torch::Tensor b = torch::zeros({1, 1, rows, cols}, torch::kUInt8);
    encoder.EncodeBinary({&now}, a.data_ptr<uint8_t>());
    encoder.EncodeBinary({&later}, b.data_ptr<uint8_t>());
    const Motion m = MakeMotion(cfg_.sim(), vel, vel);
    const EgoBatch ego = ego_.Compute(m.velocity, torch::tensor({{0.5f, 0.5f}}), m.action);
    const torch::Tensor warped = EgoMotion::Warp(a.to(torch::kFloat), ego.theta, true).ge(0.5);
    // Every pixel of the encoder's next map has a warped pixel within one pixel, and vice versa.
    const auto near = [](const torch::Tensor& t) {
      return torch::max_pool2d(t.to(torch::kFloat), 3, 1, 1).ge(0.5);
    };
    const torch::Tensor want = b.ge(1);
    const double missed = (want & ~near(warped)).sum().item<double>();
    const double extra = (warped & ~near(want)).sum().item<double>();
    EXPECT_GT(want.sum().item<double>(), 100.0);
    EXPECT_LE(missed, 0.01 * want.sum().item<double>()) << vel.v << " " << vel.w;
    EXPECT_LE(extra, 0.01 * want.sum().item<double>()) << vel.v << " " << vel.w;
  }
}

WorldModelOptions SmallOptions(const config::Config& cfg) {
  WorldModelOptions o = WorldModelOptions::FromConfig(cfg);
  o.encoder_channels = {8, 16, 16};
  o.convlstm_channels = 16;
  o.embed = 8;
  o.reward_hidden = 16;
  return o;
}

// A batch of b inputs at the smoke sizes (10 × 80 × 160) with 5 % of the pixels set.
WorldModelInput RandomInput(int64_t b) {
  return {torch::rand({b, 10, 80, 160}).lt(0.05).to(torch::kUInt8), torch::rand({b, 2}),
          torch::rand({b, 2}), torch::rand({b, 2}) * 2 - 1};
}

// Runs `model` on `in` and checks the output shapes and that both maps lie in [0, 1].
WorldModelOutput ForwardAndCheckShapes(WorldModel& model, const WorldModelInput& in) {
  const int64_t b = in.action.size(0);
  const WorldModelOutput out = model->forward(in);
  EXPECT_EQ(out.next_map.sizes(), (std::vector<int64_t>{b, 1, 80, 160}));
  EXPECT_EQ(out.current_map.sizes(), (std::vector<int64_t>{b, 1, 80, 160}));
  EXPECT_EQ(out.reward.sizes(), (std::vector<int64_t>{b}));
  for (const torch::Tensor& map : {out.next_map, out.current_map}) {
    EXPECT_GE(map.min().item<float>(), 0.0f);
    EXPECT_LE(map.max().item<float>(), 1.0f);
  }
  return out;
}

// Stable, registered parameter names for tensor bundles: each of `names` is one of model's.
void ExpectParametersNamed(WorldModel& model, std::initializer_list<const char*> names) {
  const auto params = model->named_parameters();
  for (const char* name : names) EXPECT_NE(params.find(name), nullptr) << name;
}

// The number of scalars in model's parameters.
double ParameterCount(WorldModel& model) {
  double n = 0;
  for (const auto& p : model->parameters()) n += static_cast<double>(p.numel());
  return n;
}

TEST(WorldModel, OutputShapesAndRanges) {
  torch::set_num_threads(1);
  torch::manual_seed(1);
  const config::Config cfg = Smoke();
  WorldModel model(SmallOptions(cfg), cfg);
  const int64_t b = 3;
  const WorldModelInput in = RandomInput(b);
  const WorldModelOutput out = ForwardAndCheckShapes(model, in);
  const WorldModelLoss loss =
      model->Loss(out, torch::zeros({b, 80, 160}, torch::kUInt8), torch::zeros({b}));
  EXPECT_EQ(loss.total.dim(), 0);
  EXPECT_NEAR(loss.total.item<double>(),
              30.0 * loss.map.item<double>() + 5.0 * loss.reward.item<double>(), 1e-3);
  EXPECT_THROW(model->forward({in.stack.narrow(1, 0, 9), in.velocity, in.goal, in.action}),
               std::invalid_argument);

  ExpectParametersNamed(model,
                        {"net.motion_encoder.convs.0.weight", "net.content_encoder.convs.2.bias",
                         "net.convlstm.input_conv.weight", "net.convlstm.hidden_conv.weight",
                         "net.embed.weight", "net.decoder.0.weight", "net.decoder.2.weight",
                         "net.output_conv.weight", "net.copy_gain", "net.reward_head.2.bias"});
}

TEST(WorldModel, DefaultArchitectureFlops) {
  const config::Config cfg = Smoke();
  WorldModel model(WorldModelOptions::FromConfig(cfg), cfg);
  const double gflop = model->FlopsPerSample() / 1e9;
  std::printf("world model forward: %.3f GFLOP per sample, %.3f M parameters\n", gflop,
              ParameterCount(model) / 1e6);
  EXPECT_LT(gflop, 3.66 / 2);  // at least 2x leaner than the seed's model
}

// The seed's network at the seed's sizes (G 16, ConvLSTM 64) is the network DESIGN §7 measured:
// 3.66 GFLOP per sample forward (the seed also runs the ConvLSTM's hidden conv on the zero first
// state, which this one skips) and 0.97 M parameters in use.
TEST(WorldModel, SeedArchitectureHasTheSeedsSize) {
  config::Config cfg = Smoke();
  cfg.mutable_world_model()->set_architecture(config::SEED);
  WorldModel model(WorldModelOptions::FromConfig(cfg), cfg);
  const double zero_state_conv = 2.0 * 64 * 256 * 9 * (10 * 20) / 1e9;
  const double gflop = model->FlopsPerSample() / 1e9;
  const double params = ParameterCount(model);
  std::printf("seed world model forward: %.3f GFLOP per sample, %.4f M parameters\n", gflop,
              params / 1e6);
  EXPECT_NEAR(gflop + zero_state_conv, 3.66, 0.02);
  EXPECT_NEAR(params / 1e6, 0.97, 0.01);
}

WorldModelOptions SmallSeedOptions(const config::Config& cfg) {
  WorldModelOptions o = WorldModelOptions::FromConfig(cfg);
  o.architecture = config::SEED;
  o.encoder_channels = {4, 8, 16};
  o.convlstm_channels = 16;
  return o;
}

TEST(WorldModel, SeedNetworkShapesRangesAndGradientsReachEveryParameter) {
  torch::set_num_threads(1);
  torch::manual_seed(4);
  const config::Config cfg = Smoke();
  WorldModel model(SmallSeedOptions(cfg), cfg);
  const int64_t b = 3;
  const WorldModelOutput out = ForwardAndCheckShapes(model, RandomInput(b));
  model->Loss(out, torch::ones({b, 80, 160}, torch::kUInt8), torch::ones({b})).total.backward();
  for (const auto& p : model->named_parameters()) {
    ASSERT_TRUE(p.value().grad().defined()) << p.key();
    EXPECT_GT(p.value().grad().abs().sum().item<double>(), 0.0) << p.key();
  }
  ExpectParametersNamed(
      model, {"net.motion_mask.4.weight", "net.lstm_hidden.weight", "net.content_levels.2.4.bias",
              "net.combine.4.weight", "net.skips.0.2.weight", "net.decoder_levels.0.2.weight",
              "net.reward_out.4.bias"});
  config::Config odd = cfg;
  odd.mutable_world_model()->set_architecture(config::SEED);
  odd.mutable_map()->set_rows(84);  // not divisible by 2^3
  EXPECT_THROW(WorldModel(WorldModelOptions::FromConfig(odd), odd), std::invalid_argument);
}

// Transitions of every agent recorded from the smoke sim with a noisy goal seeker, on a
// 40 x 80 map at 0.1 m/px (the same 4 m x 8 m area, a quarter of the pixels: test speed).
TransitionDataset Record(const config::Config& cfg, int64_t count) {
  const sim::VelocityLimits limits = sim::LimitsFromConfig(cfg.sim());
  const sim::ObstacleMapEncoder encoder(cfg.map(), cfg.laser());
  const int64_t frames = cfg.map().frames();
  const int64_t rows = cfg.map().rows();
  const int64_t cols = cfg.map().cols();
  TransitionDataset d;
  d.stack = torch::zeros({count, frames, rows, cols}, torch::kUInt8);
  d.next_map = torch::zeros({count, rows, cols}, torch::kUInt8);
  d.velocity = torch::zeros({count, 2});
  d.goal = torch::zeros({count, 2});
  d.action = torch::zeros({count, 2});
  d.reward = torch::zeros({count});
  std::vector<uint8_t> next(static_cast<std::size_t>(frames * rows * cols));
  sim::CrowdEnv env(cfg, 21);
  std::mt19937_64 rng(4);
  std::normal_distribution<double> noise(0.0, 0.3);
  int64_t n = 0;
  while (n < count) {
    env.Reset();
    for (int step = 0; step < 30 && !env.done() && n < count; ++step) {
      const std::size_t agents = env.num_agents();
      std::vector<sim::Velocity> commands(agents);
      std::vector<int64_t> slot(agents, -1);
      for (std::size_t i = 0; i < agents && n < count; ++i) {
        const sim::AgentObservation& obs = env.observation(i);
        if (env.world().agents()[i].status != sim::AgentStatus::kRunning) continue;
        sim::Velocity c = sim::GoalSeekingCommand(obs, cfg.laser(), limits);
        c.v = std::clamp(c.v + noise(rng), 0.0, limits.max_v);
        c.w = std::clamp(c.w + noise(rng), -limits.max_w, limits.max_w);
        commands[i] = c;
        slot[i] = n++;
        encoder.EncodeBinary(env.Window(i), d.stack[slot[i]].data_ptr<uint8_t>());
        const std::array<float, 2> v = sim::NormalizeVelocity(obs.velocity, limits);
        const std::array<float, 2> g = sim::NormalizeGoal(obs.goal_local);
        d.velocity[slot[i]] = torch::tensor({v[0], v[1]});
        d.goal[slot[i]] = torch::tensor({g[0], g[1]});
        d.action[slot[i]] = torch::tensor({static_cast<float>(2.0 * c.v / limits.max_v - 1.0),
                                           static_cast<float>(c.w / limits.max_w)});
      }
      const std::vector<sim::AgentStep>& steps = env.Step(commands);
      for (std::size_t i = 0; i < agents; ++i) {
        if (slot[i] < 0) continue;
        d.reward[slot[i]] = static_cast<float>(steps[i].reward.total());
        encoder.EncodeBinary(env.Window(i), next.data());
        std::memcpy(d.next_map[slot[i]].data_ptr<uint8_t>(),
                    next.data() + (frames - 1) * rows * cols, rows * cols);
      }
    }
  }
  return d;
}

// 1-step next-map MSE of `model` on `data` before and after `epochs` passes of Adam (batch 16).
struct OverfitResult {
  double initial = 0;
  double trained = 0;
};

OverfitResult Overfit(WorldModel& model, const TransitionDataset& data, int epochs, double lr) {
  const torch::Tensor target = data.next_map.to(torch::kFloat).unsqueeze(1);
  torch::optim::Adam adam(model->parameters(), torch::optim::AdamOptions(lr));
  const WorldModelInput in{data.stack, data.velocity, data.goal, data.action};
  const auto mse = [&] {
    torch::NoGradGuard no_grad;
    return torch::mse_loss(model->forward(in).next_map, target).item<double>();
  };
  const double initial = mse();
  std::mt19937_64 rng(9);
  std::vector<int64_t> order(data.size());
  std::iota(order.begin(), order.end(), 0);
  for (int epoch = 0; epoch < epochs; ++epoch) {
    std::shuffle(order.begin(), order.end(), rng);
    for (std::size_t s = 0; s + 16 <= order.size(); s += 16) {
      const TransitionDataset batch = data.Select(
          torch::tensor(std::vector<int64_t>(order.begin() + s, order.begin() + s + 16)));
      adam.zero_grad();
      const WorldModelOutput out =
          model->forward({batch.stack, batch.velocity, batch.goal, batch.action});
      model->Loss(out, batch.next_map, batch.reward).total.backward();
      adam.step();
    }
  }
  return {initial, mse()};
}

// A 40 x 80 map at 0.1 m/px (the same 4 m x 8 m area, a quarter of the pixels: test speed).
config::Config SmallMapSmoke() {
  config::Config cfg = Smoke();
  cfg.mutable_map()->set_rows(40);
  cfg.mutable_map()->set_cols(80);
  cfg.mutable_map()->set_resolution_m(0.1);
  return cfg;
}

TEST(WorldModel, OverfitsASmallRecordedDataset) {
  torch::set_num_threads(1);
  torch::manual_seed(3);
  const config::Config cfg = SmallMapSmoke();
  const TransitionDataset data = Record(cfg, 48);
  const torch::Tensor target = data.next_map.to(torch::kFloat).unsqueeze(1);
  WorldModel model(SmallOptions(cfg), cfg);
  const auto [initial, trained] = Overfit(model, data, 30, 1e-2);
  // Baselines: the newest map as it is, and the newest map moved by the computed ego motion.
  const torch::Tensor newest =
      data.stack.select(1, cfg.map().frames() - 1).to(torch::kFloat).unsqueeze(1);
  const double copy = torch::mse_loss(newest, target).item<double>();
  const EgoBatch ego = model->ego_motion().Compute(data.velocity, data.goal, data.action);
  const double warped_copy =
      torch::mse_loss(EgoMotion::Warp(newest, ego.theta, true), target).item<double>();
  std::printf("1-step map MSE: initial %.4f, trained %.4f, copy %.4f, warped copy %.4f\n", initial,
              trained, copy, warped_copy);
  // The untrained model already copies the newest map (copy_gain); training must improve on it
  // and on both copy baselines.
  EXPECT_LT(trained, 0.005);
  EXPECT_LT(trained, 0.9 * initial);
  EXPECT_LT(trained, 0.7 * copy);
  EXPECT_LT(trained, warped_copy);
}

// The seed's network has no copy path: it starts from grey maps and must learn the scene. A
// network that learns only that most cells are free (the empty map, about 3 % of the cells
// occupied here) must not pass: the trained maps must beat the empty map clearly and mark the
// occupied cells where they are.
TEST(WorldModel, SeedNetworkOverfitsASmallRecordedDataset) {
  torch::set_num_threads(1);
  torch::manual_seed(5);
  const config::Config cfg = SmallMapSmoke();
  const TransitionDataset data = Record(cfg, 48);
  const torch::Tensor target = data.next_map.to(torch::kFloat).unsqueeze(1);
  WorldModel model(SmallSeedOptions(cfg), cfg);
  const auto [initial, trained] = Overfit(model, data, 12, 6e-3);
  const double copy =
      torch::mse_loss(data.stack.select(1, cfg.map().frames() - 1).to(torch::kFloat).unsqueeze(1),
                      target)
          .item<double>();
  const double empty = torch::mse_loss(torch::zeros_like(target), target).item<double>();
  torch::Tensor predicted;
  {
    torch::NoGradGuard no_grad;
    predicted = model->forward({data.stack, data.velocity, data.goal, data.action}).next_map > 0.5;
  }
  const torch::Tensor occupied = target > 0.5;
  const double overlap = (predicted & occupied).sum().item<double>();
  const double either = (predicted | occupied).sum().item<double>();
  const double iou = either > 0 ? overlap / either : 0.0;
  std::printf(
      "seed network 1-step map MSE: initial %.4f, trained %.4f, copy %.4f, empty map %.4f; "
      "occupied cells: %.0f predicted, %.0f true, IoU %.3f\n",
      initial, trained, copy, empty, predicted.sum().item<double>(), occupied.sum().item<double>(),
      iou);
  EXPECT_LT(trained, 0.2 * initial);
  EXPECT_LT(trained, copy);
  EXPECT_LT(trained, 0.5 * empty) << "no better than predicting every cell free";
  EXPECT_GT(iou, 0.5) << "the predicted occupied cells are not where the occupied cells are";
}

}  // namespace
}  // namespace socnav::modelserver
