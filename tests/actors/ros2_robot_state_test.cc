// The ROS 2 driver's DDS-free parts: Ros2RobotState (goal, arrival, stale data, velocity limits)
// and the checks of robot.ros2 (goal pair, ROS_DOMAIN_ID, topic names, a shared secure domain),
// with ROS 2's topic-name mapping.

#include "actors/ros2_robot_state.h"

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include "actors/ros2_driver_config.h"
#include "common/dds/ros2_topics.h"
#include "sim/geometry.h"
#include "sim/kinematics.h"
#include "tests/actors/actor_test_util.h"

namespace socnav::actors {
namespace {

using Clock = Ros2RobotState::Clock;
using std::chrono::milliseconds;

// The smoke config at 10 Hz (one sim step per tick), stale after 0.5 s, heading for (5, 0).
config::Config Ros2Config() {
  config::Config cfg = testing::SmallConfig();
  cfg.mutable_robot()->set_rate_hz(10.0);
  cfg.mutable_sim()->set_step_s(0.1);
  cfg.mutable_robot()->mutable_ros2()->set_stale_after_s(0.5);
  cfg.mutable_robot()->mutable_ros2()->set_goal_x_m(5.0);
  cfg.mutable_robot()->mutable_ros2()->set_goal_y_m(0.0);
  return cfg;
}

// Everything the default logger writes while this lives.
class LogCapture {
 public:
  LogCapture()
      : previous_(spdlog::default_logger()),
        logger_(std::make_shared<spdlog::logger>(
            "capture", std::make_shared<spdlog::sinks::ostream_sink_mt>(text_))) {
    spdlog::set_default_logger(logger_);
  }
  ~LogCapture() { spdlog::set_default_logger(previous_); }
  // How often `line` was logged.
  int Count(const std::string& line) const {
    const std::string all = text_.str();
    int n = 0;
    for (auto at = all.find(line); at != std::string::npos; at = all.find(line, at + 1)) ++n;
    return n;
  }

 private:
  std::ostringstream text_;
  std::shared_ptr<spdlog::logger> previous_;
  std::shared_ptr<spdlog::logger> logger_;
};

bool IsZero(const sim::Velocity& v) { return v.v == 0.0 && v.w == 0.0; }

TEST(Ros2RobotState, DrivesTowardsTheGoalAndStandsOnceThere) {
  const config::Config cfg = Ros2Config();
  const Clock::time_point t0 = Clock::now();
  Ros2RobotState state(cfg, t0);
  ASSERT_TRUE(state.has_goal());
  RobotSensors s = state.Sensors();
  EXPECT_EQ(s.scan, sim::Scan(90, 4.0f)) << "nothing seen before the first scan";

  state.OnScan(sim::Scan(90, 2.0f), t0);
  const sim::Pose2 pose{1.0, 1.0, M_PI / 2};
  state.OnOdometry(pose, {0.3, 0.1}, t0);
  s = state.Sensors();
  EXPECT_EQ(s.scan, sim::Scan(90, 2.0f));
  EXPECT_DOUBLE_EQ(s.odom.yaw, pose.yaw);
  EXPECT_DOUBLE_EQ(s.velocity.v, 0.3);
  const sim::Vec2 local = sim::ToLocal(pose, {5.0, 0.0});
  EXPECT_NEAR(s.goal_local.x, local.x, 1e-12);
  EXPECT_NEAR(s.goal_local.y, local.y, 1e-12);  // (5, 0) is behind-right of (1, 1) facing +y
  EXPECT_FALSE(state.Arrived());
  EXPECT_FALSE(IsZero(state.Command({0.5, 0.0}, t0 + milliseconds(100))));

  state.OnOdometry({4.8, 0.1, 0.0}, {0.3, 0.0}, t0 + milliseconds(200));  // 0.22 m from it
  EXPECT_TRUE(state.Arrived());
  EXPECT_TRUE(IsZero(state.Command({0.5, 0.0}, t0 + milliseconds(200))));
  state.ClearGoal();
  EXPECT_FALSE(state.Arrived());
  EXPECT_TRUE(IsZero(state.Command({0.5, 0.0}, t0 + milliseconds(300)))) << "no goal: standing";
  EXPECT_EQ(state.Sensors().goal_local.x, 0.0);
  state.SetGoal({10.0, 0.1});
  EXPECT_FALSE(IsZero(state.Command({0.5, 0.0}, t0 + milliseconds(300))));
}

TEST(Ros2RobotState, WithoutAConfiguredGoalStandsUntilOneIsSet) {
  config::Config cfg = Ros2Config();
  cfg.mutable_robot()->mutable_ros2()->clear_goal_x_m();
  cfg.mutable_robot()->mutable_ros2()->clear_goal_y_m();
  const Clock::time_point t0 = Clock::now();
  Ros2RobotState state(cfg, t0);
  state.OnScan(sim::Scan(90, 2.0f), t0);
  state.OnOdometry({}, {}, t0);
  EXPECT_FALSE(state.has_goal());
  EXPECT_FALSE(state.Arrived());
  EXPECT_TRUE(IsZero(state.Command({1.0, 1.0}, t0)));
  state.SetGoal({0.0, 3.0});
  EXPECT_FALSE(IsZero(state.Command({1.0, 1.0}, t0)));
}

TEST(Ros2RobotState, StaleDataStopTheRobotAndAreLoggedOncePerStalePeriod) {
  const config::Config cfg = Ros2Config();
  const LogCapture log;
  const Clock::time_point t0 = Clock::now();
  Ros2RobotState state(cfg, t0);
  const sim::Velocity go{0.5, 0.0};
  EXPECT_TRUE(IsZero(state.Command(go, t0 + milliseconds(300)))) << "nothing came yet";
  state.OnScan(sim::Scan(90, 2.0f), t0 + milliseconds(350));
  EXPECT_TRUE(IsZero(state.Command(go, t0 + milliseconds(400)))) << "no odometry yet";
  EXPECT_EQ(state.stale_periods(), 0u);
  EXPECT_EQ(log.Count("no fresh"), 0);
  EXPECT_TRUE(IsZero(state.Command(go, t0 + milliseconds(600)))) << "no odometry in 0.5 s";
  EXPECT_EQ(state.stale_periods(), 1u);
  EXPECT_EQ(log.Count("robot: no fresh odometry for 0.6 s: stopping"), 1);
  EXPECT_TRUE(IsZero(state.Command(go, t0 + milliseconds(650))));
  EXPECT_EQ(log.Count("no fresh"), 1) << "once per stale period";

  state.OnScan(sim::Scan(90, 2.0f), t0 + milliseconds(700));
  state.OnOdometry({}, {}, t0 + milliseconds(700));
  EXPECT_FALSE(IsZero(state.Command(go, t0 + milliseconds(700))));
  EXPECT_EQ(log.Count("robot: fresh scan and odometry again: driving on"), 1);
  // Odometry goes on; the scans stop after 0.7 s.
  for (int ms = 800; ms <= 1200; ms += 100) {
    state.OnOdometry({}, {}, t0 + milliseconds(ms));
    EXPECT_FALSE(IsZero(state.Command(go, t0 + milliseconds(ms)))) << ms << " ms";
  }
  for (int ms = 1300; ms <= 2000; ms += 100) {
    state.OnOdometry({}, {}, t0 + milliseconds(ms));
    EXPECT_TRUE(IsZero(state.Command(go, t0 + milliseconds(ms)))) << ms << " ms";
  }
  EXPECT_EQ(state.stale_periods(), 2u);
  EXPECT_EQ(log.Count("robot: no fresh scan for 0.6 s: stopping"), 1) << "once per stale period";

  // Stale odometry with fresh scans stops the robot too.
  state.OnScan(sim::Scan(90, 2.0f), t0 + milliseconds(2100));
  state.OnOdometry({}, {}, t0 + milliseconds(2100));
  EXPECT_FALSE(IsZero(state.Command(go, t0 + milliseconds(2100))));
  state.OnScan(sim::Scan(90, 2.0f), t0 + milliseconds(2700));
  EXPECT_TRUE(IsZero(state.Command(go, t0 + milliseconds(2700))));
  EXPECT_EQ(log.Count("robot: no fresh odometry for 0.6 s: stopping"), 2);
  EXPECT_EQ(state.stale_periods(), 3u);
}

TEST(Ros2RobotState, CommandsStayWithinTheVelocityLimits) {
  config::Config cfg = Ros2Config();
  cfg.mutable_robot()->set_rate_hz(20.0);  // two ticks per 0.1 s sim step
  const sim::VelocityLimits limits = sim::LimitsFromConfig(cfg.sim());
  const Clock::time_point t0 = Clock::now();
  Ros2RobotState state(cfg, t0);
  state.OnScan(sim::Scan(90, 2.0f), t0);
  state.OnOdometry({}, {}, t0);
  sim::Velocity previous;
  bool reached = false;
  for (int tick = 0; tick < 200; ++tick) {
    const sim::Velocity sent = state.Command({5.0, -10.0}, t0);
    EXPECT_LE(sent.v, limits.max_v);
    EXPECT_GE(sent.w, -limits.max_w);
    EXPECT_LE(std::abs(sent.v - previous.v), limits.max_dv / 2 + 1e-12) << "tick " << tick;
    EXPECT_LE(std::abs(sent.w - previous.w), limits.max_dw / 2 + 1e-12) << "tick " << tick;
    reached = sent.v == limits.max_v && sent.w == -limits.max_w;
    previous = sent;
  }
  EXPECT_TRUE(reached) << "v " << previous.v << ", w " << previous.w;
  for (int tick = 0; tick < 200; ++tick) previous = state.Command({-3.0, 0.0}, t0);
  EXPECT_EQ(previous.v, 0.0) << "no reversing: v is within [0, max_v]";
  EXPECT_EQ(previous.w, 0.0);
}

TEST(Ros2DriverConfig, GoalCoordinatesComeTogether) {
  config::Config cfg = testing::SmallConfig();
  EXPECT_NO_THROW(CheckRos2DriverConfig(cfg, config::RobotConfig::SIM, nullptr));
  cfg.mutable_robot()->mutable_ros2()->set_goal_x_m(1.0);
  try {
    CheckRos2DriverConfig(cfg, config::RobotConfig::SIM, nullptr);
    FAIL() << "goal_x_m alone passed";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("robot.ros2.goal_x_m: set without robot.ros2.goal_y_m"),
              std::string::npos)
        << e.what();
  }
  cfg.mutable_robot()->mutable_ros2()->set_goal_y_m(0.0);
  EXPECT_NO_THROW(CheckRos2DriverConfig(cfg, config::RobotConfig::ROS2, nullptr));
  cfg.mutable_robot()->mutable_ros2()->clear_goal_x_m();
  EXPECT_THROW(CheckRos2DriverConfig(cfg, config::RobotConfig::ROS2, nullptr),
               std::invalid_argument);
}

TEST(Ros2DriverConfig, RosDomainIdComesFromTheEnvironmentWhenSetAndValid) {
  config::Config cfg = testing::SmallConfig();
  cfg.mutable_robot()->mutable_ros2()->set_domain_id(42);
  EXPECT_EQ(Ros2DomainId(cfg, nullptr), 42u);
  EXPECT_EQ(Ros2DomainId(cfg, ""), 42u);
  EXPECT_EQ(Ros2DomainId(cfg, "7"), 7u);
  EXPECT_EQ(Ros2DomainId(cfg, "232"), 232u);
  for (const char* bad : {"abc", "-1", "233", " 7", "7 ", "1e2", "99999999999999999999999"}) {
    EXPECT_THROW(Ros2DomainId(cfg, bad), std::invalid_argument) << bad;
    EXPECT_THROW(CheckRos2DriverConfig(cfg, config::RobotConfig::ROS2, bad), std::invalid_argument)
        << bad;
    EXPECT_NO_THROW(CheckRos2DriverConfig(cfg, config::RobotConfig::SIM, bad)) << bad;
  }
  try {
    Ros2DomainId(cfg, "abc");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ROS_DOMAIN_ID=abc: not a ROS 2 domain id"),
              std::string::npos)
        << e.what();
  }
}

TEST(Ros2DriverConfig, RefusesBadTopicNamesAndSocnavsSecureDomain) {
  config::Config cfg = testing::SmallConfig();
  cfg.mutable_robot()->mutable_ros2()->set_scan_topic("scan-front");
  EXPECT_THROW(CheckRos2DriverConfig(cfg, config::RobotConfig::ROS2, nullptr),
               std::invalid_argument);
  EXPECT_NO_THROW(CheckRos2DriverConfig(cfg, config::RobotConfig::SIM, nullptr));
  cfg.mutable_robot()->mutable_ros2()->clear_scan_topic();

  cfg.mutable_dds()->set_domain_id(5);
  cfg.mutable_robot()->mutable_ros2()->set_domain_id(5);
  EXPECT_NO_THROW(CheckRos2DriverConfig(cfg, config::RobotConfig::ROS2, nullptr))
      << "one domain for both is fine without security";
  cfg.mutable_dds()->mutable_security()->set_directory("/some/identities");
  EXPECT_THROW(CheckRos2DriverConfig(cfg, config::RobotConfig::ROS2, nullptr),
               std::invalid_argument);
  EXPECT_THROW(CheckRos2Domain(cfg, 5), std::invalid_argument);
  EXPECT_NO_THROW(CheckRos2Domain(cfg, 6));
  EXPECT_NO_THROW(CheckRos2DriverConfig(cfg, config::RobotConfig::ROS2, "6"));
}

TEST(Ros2TopicName, MapsNamesAsRmwCycloneddsDoes) {
  using common::dds::Ros2TopicName;
  EXPECT_EQ(Ros2TopicName("", "scan"), "rt/scan");
  EXPECT_EQ(Ros2TopicName("/", "cmd_vel"), "rt/cmd_vel");
  EXPECT_EQ(Ros2TopicName("/robot1", "scan"), "rt/robot1/scan");
  EXPECT_EQ(Ros2TopicName("robot1", "odom"), "rt/robot1/odom");
  EXPECT_EQ(Ros2TopicName("/fleet/robot_2", "goal_pose"), "rt/fleet/robot_2/goal_pose");
  EXPECT_EQ(Ros2TopicName("/robot1", "/scan"), "rt/scan") << "absolute names ignore it";
  EXPECT_EQ(Ros2TopicName("/robot1", "front/scan"), "rt/robot1/front/scan");
  for (const char* bad : {"", "~/scan", "scan-front", "front//scan", "scan/", "2scan", "a b"}) {
    EXPECT_THROW(Ros2TopicName("/robot1", bad), std::invalid_argument) << bad;
  }
  EXPECT_THROW(Ros2TopicName("/robot1/", "scan"), std::invalid_argument);
  EXPECT_THROW(Ros2TopicName("/1robot", "scan"), std::invalid_argument);
}

}  // namespace
}  // namespace socnav::actors
