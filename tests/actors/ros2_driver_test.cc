// The ROS 2 driver over DDS against a stand-in ROS 2 robot (a LaserScan of 270 beams over
// -135..135 degrees and Odometry at 20 Hz on rt/scan and rt/odom, twists read on rt/cmd_vel):
// Ros2RobotDriver in this process sharing the test's domain (ROS 2 domain = socnav domain, 194
// and 195), and the socnav-robot process (SOCNAV_ROBOT_BIN) with --driver ROS2 on socnav domain
// 196 and ROS 2 domain 197 (from ROS_DOMAIN_ID), closing the loop: commands at the control rate,
// a weights swap without a missed tick, zero twists once the scans stop; and the topic and type
// names every endpoint shows on the domain (DCPSPublication, DCPSSubscription).

#include "actors/ros2_driver.h"

#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <stdlib.h>
#include <torch/torch.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

#include "common/dds/cyclone_config.h"
#include "common/dds/entity.h"
#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/reader.h"
#include "common/dds/ros2_topics.h"
#include "common/dds/topic.h"
#include "common/dds/writer.h"
#include "common/nn/policy_net.h"
#include "common/weights/policy_weights.h"
#include "sim/geometry.h"
#include "sim/kinematics.h"
#include "tests/actors/actor_test_util.h"
#include "tests/support/child_process.h"
#include "tests/support/identities.h"
#include "tests/support/run_command.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/test_cluster.h"
#include "tests/support/wait_until.h"

namespace socnav::actors {
namespace {

namespace dds = common::dds;
namespace ros2 = wire::ros2;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;
using std::chrono::seconds;
using test_support::WaitUntil;

constexpr double kDeg = M_PI / 180.0;

// `participant`'s GUID (its endpoints' participant_key on the builtin topics).
dds_guid_t Guid(const dds::Participant& participant) {
  dds_guid_t g{};
  dds_get_guid(participant.handle(), &g);
  return g;
}

struct ReceivedTwist {
  Clock::time_point at;
  ros2::Twist twist;
  bool zero() const {
    return twist.linear.x == 0.0 && twist.linear.y == 0.0 && twist.linear.z == 0.0 &&
           twist.angular.x == 0.0 && twist.angular.y == 0.0 && twist.angular.z == 0.0;
  }
};

// A ROS 2 robot as the driver sees it: LaserScan (270 beams from -135 degrees, 1 degree apart,
// 0.1..12 m: 1.5 m within 10 degrees of ahead, NaN at +60 degrees, 3 m elsewhere) and Odometry
// at 20 Hz, its pose integrated from the newest twist read on cmd_vel, which it keeps with
// arrival times; goals on request.
class StandInRobot {
 public:
  static constexpr uint32_t kBeams = 270;

  StandInRobot(const dds::Domain& domain, const std::string& ns, const sim::Pose2& start)
      : participant_(domain),
        scan_topic_(participant_, dds::Ros2TopicName(ns, "scan")),
        odom_topic_(participant_, dds::Ros2TopicName(ns, "odom")),
        goal_topic_(participant_, dds::Ros2TopicName(ns, "goal_pose")),
        cmd_topic_(participant_, dds::Ros2TopicName(ns, "cmd_vel")),
        scan_(participant_, scan_topic_, dds::qos::Ros2SensorData()),
        odom_(participant_, odom_topic_, dds::qos::Ros2SensorData()),
        goal_(participant_, goal_topic_, dds::qos::Ros2Reliable(1)),
        cmd_vel_(participant_, cmd_topic_, dds::qos::Ros2Reliable(10)),
        pose_(start),
        publisher_([this] { Publish(); }),
        listener_([this] { Listen(); }) {}
  ~StandInRobot() {
    stop_ = true;
    publisher_.join();
    listener_.join();
  }

  void set_scans(bool on) { scans_on_ = on; }
  // Publishes a goal at (x, y) once the driver's goal reader is matched.
  void PublishGoal(double x, double y) {
    ASSERT_TRUE(goal_.WaitForMatch(1, seconds(10)));
    ros2::PoseStamped g{};
    g.header.frame_id = const_cast<char*>("map");
    g.pose.position.x = x;
    g.pose.position.y = y;
    g.pose.orientation.w = 1.0;
    goal_.Write(g);
  }
  std::vector<ReceivedTwist> twists() const {
    std::lock_guard<std::mutex> lock(mu_);
    return twists_;
  }
  sim::Pose2 pose() const {
    std::lock_guard<std::mutex> lock(mu_);
    return pose_;
  }
  const dds::Participant& participant() const { return participant_; }

 private:
  void Publish() {
    std::vector<float> ranges(kBeams, 3.0f);
    for (uint32_t i = 125; i <= 145; ++i) ranges[i] = 1.5f;
    ranges[195] = std::numeric_limits<float>::quiet_NaN();
    const auto period = milliseconds(50);
    for (auto next = Clock::now(); !stop_; next += period) {
      std::this_thread::sleep_until(next);
      sim::Pose2 pose;
      sim::Velocity velocity;
      {
        std::lock_guard<std::mutex> lock(mu_);
        velocity = {last_.linear.x, last_.angular.z};
        pose_ = sim::IntegrateUnicycle(pose_, velocity, 0.05);
        pose = pose_;
      }
      if (scans_on_) {
        ros2::LaserScan s{};
        s.header.frame_id = const_cast<char*>("base_scan");
        s.angle_min = static_cast<float>(-135 * kDeg);
        s.angle_max = static_cast<float>(134 * kDeg);
        s.angle_increment = static_cast<float>(1 * kDeg);
        s.scan_time = 0.05f;
        s.range_min = 0.1f;
        s.range_max = 12.0f;
        s.ranges._buffer = ranges.data();
        s.ranges._length = s.ranges._maximum = kBeams;
        scan_.Write(s);
      }
      ros2::Odometry o{};
      o.header.frame_id = const_cast<char*>("odom");
      o.child_frame_id = const_cast<char*>("base_link");
      o.pose.pose.position.x = pose.x;
      o.pose.pose.position.y = pose.y;
      o.pose.pose.orientation.z = std::sin(pose.yaw / 2);
      o.pose.pose.orientation.w = std::cos(pose.yaw / 2);
      o.twist.twist.linear.x = velocity.v;
      o.twist.twist.angular.z = velocity.w;
      odom_.Write(o);
    }
  }

  void Listen() {
    while (!stop_) {
      if (!cmd_vel_.WaitForData(milliseconds(50))) continue;
      const auto loan = cmd_vel_.TakeLoan();
      const Clock::time_point now = Clock::now();
      std::lock_guard<std::mutex> lock(mu_);
      for (std::size_t i = 0; i < loan.size(); ++i) {
        if (!loan.valid(i)) continue;
        twists_.push_back({now, loan[i]});
        last_ = loan[i];
      }
    }
  }

  dds::Participant participant_;
  dds::Topic<ros2::LaserScan> scan_topic_;
  dds::Topic<ros2::Odometry> odom_topic_;
  dds::Topic<ros2::PoseStamped> goal_topic_;
  dds::Topic<ros2::Twist> cmd_topic_;
  dds::Writer<ros2::LaserScan> scan_;
  dds::Writer<ros2::Odometry> odom_;
  dds::Writer<ros2::PoseStamped> goal_;
  dds::Reader<ros2::Twist> cmd_vel_;
  mutable std::mutex mu_;
  sim::Pose2 pose_;
  ros2::Twist last_{};
  std::vector<ReceivedTwist> twists_;
  std::atomic<bool> scans_on_{true};
  std::atomic<bool> stop_{false};
  std::thread publisher_;
  std::thread listener_;
};

// One endpoint as the builtin topics show it.
struct Endpoint {
  std::string type_name;
  dds_guid_t participant{};
  dds_reliability_kind_t reliability = DDS_RELIABILITY_BEST_EFFORT;
  int32_t depth = 0;  // keep-last depth
  std::vector<dds_data_representation_id_t> representations;
};

// Every endpoint of one builtin topic (DDS_BUILTIN_TOPIC_DCPSPUBLICATION or ...SUBSCRIPTION)
// seen on `participant`'s domain, by topic name.
class BuiltinEndpoints {
 public:
  BuiltinEndpoints(const dds::Participant& participant, dds_entity_t builtin_topic)
      : reader_(dds_create_reader(participant.handle(), builtin_topic, nullptr, nullptr)) {
    EXPECT_GT(reader_.handle(), 0);
  }
  // Takes what arrived since the last call and returns every endpoint seen so far.
  const std::multimap<std::string, Endpoint>& Poll() {
    void* buf[64] = {nullptr};
    dds_sample_info_t infos[64];
    const dds_return_t n = dds_take(reader_.handle(), buf, infos, 64, 64);
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const auto* e = static_cast<const dds_builtintopic_endpoint_t*>(buf[i]);
      Endpoint seen;
      seen.type_name = e->type_name;
      seen.participant = e->participant_key;
      dds_history_kind_t history;
      dds_duration_t blocking;
      if (dds_qget_reliability(e->qos, &seen.reliability, &blocking) &&
          dds_qget_history(e->qos, &history, &seen.depth)) {
        uint32_t count = 0;
        dds_data_representation_id_t* values = nullptr;
        if (dds_qget_data_representation(e->qos, &count, &values)) {
          seen.representations.assign(values, values + count);
          dds_free(values);
        }
      }
      seen_.emplace(e->topic_name, std::move(seen));
    }
    if (n > 0) dds_return_loan(reader_.handle(), buf, n);
    return seen_;
  }

 private:
  dds::Entity reader_;
  std::multimap<std::string, Endpoint> seen_;
};

bool SameGuid(const dds_guid_t& a, const dds_guid_t& b) {
  return std::equal(std::begin(a.v), std::end(a.v), std::begin(b.v));
}

// The topic -> type names of the endpoints in `seen` not of participant `except`.
std::map<std::string, std::string> Others(const std::multimap<std::string, Endpoint>& seen,
                                          const dds_guid_t& except) {
  std::map<std::string, std::string> out;
  for (const auto& [topic, e] : seen) {
    if (!SameGuid(e.participant, except)) out[topic] = e.type_name;
  }
  return out;
}

// "topic: type" lines, for failure messages.
std::string Describe(const std::map<std::string, std::string>& names) {
  std::string out;
  for (const auto& [topic, type] : names) out += topic + ": " + type + "\n";
  return out;
}

config::Config DriverConfig() {
  config::Config cfg = testing::SmallConfig();
  cfg.mutable_robot()->set_rate_hz(10.0);
  cfg.mutable_robot()->set_realtime_priority(0);
  cfg.mutable_robot()->set_lock_memory(false);
  cfg.mutable_robot()->mutable_ros2()->set_stale_after_s(0.5);
  cfg.mutable_dds()->set_receive_buffer_mb(2);
  return cfg;
}

TEST(Ros2RobotDriver, ShowsRos2TopicAndTypeNamesAndQos) {
  config::Config cfg = DriverConfig();
  cfg.mutable_robot()->mutable_ros2()->set_node_namespace("/robot1");
  dds::Domain domain(test_support::TestDomainOptions(194));
  dds::Participant observer(domain);
  BuiltinEndpoints publications(observer, DDS_BUILTIN_TOPIC_DCPSPUBLICATION);
  BuiltinEndpoints subscriptions(observer, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION);
  const Ros2RobotDriver driver(cfg, 194, domain);  // the ROS 2 domain is the socnav domain

  const std::map<std::string, std::string> want_subs = {
      {"rt/robot1/scan", "sensor_msgs::msg::dds_::LaserScan_"},
      {"rt/robot1/odom", "nav_msgs::msg::dds_::Odometry_"},
      {"rt/robot1/goal_pose", "geometry_msgs::msg::dds_::PoseStamped_"},
  };
  const std::map<std::string, std::string> want_pubs = {
      {"rt/robot1/cmd_vel", "geometry_msgs::msg::dds_::Twist_"}};
  const dds_guid_t observer_guid = Guid(observer);  // whose builtin readers are subscriptions too
  ASSERT_TRUE(WaitUntil([&] { return Others(subscriptions.Poll(), observer_guid) == want_subs; },
                        seconds(10)))
      << Describe(Others(subscriptions.Poll(), observer_guid));
  ASSERT_TRUE(WaitUntil([&] { return Others(publications.Poll(), observer_guid) == want_pubs; },
                        seconds(10)))
      << Describe(Others(publications.Poll(), observer_guid));

  const auto& subs = subscriptions.Poll();
  const std::vector<dds_data_representation_id_t> xcdr1{DDS_DATA_REPRESENTATION_XCDR1};
  for (const char* topic : {"rt/robot1/scan", "rt/robot1/odom"}) {
    const Endpoint& e = subs.find(topic)->second;
    EXPECT_EQ(e.reliability, DDS_RELIABILITY_BEST_EFFORT) << topic;
    EXPECT_EQ(e.depth, 5) << topic;
    EXPECT_EQ(e.representations, xcdr1) << topic;
  }
  const Endpoint& goal = subs.find("rt/robot1/goal_pose")->second;
  EXPECT_EQ(goal.reliability, DDS_RELIABILITY_RELIABLE);
  EXPECT_EQ(goal.depth, 1);
  const Endpoint& cmd = publications.Poll().find("rt/robot1/cmd_vel")->second;
  EXPECT_EQ(cmd.reliability, DDS_RELIABILITY_RELIABLE);
  EXPECT_EQ(cmd.depth, 10);
  EXPECT_EQ(cmd.representations, xcdr1);
}

TEST(Ros2RobotDriver, ReadsScanOdometryAndGoalAndSendsLimitedTwists) {
  const config::Config cfg = DriverConfig();
  dds::Domain domain(test_support::TestDomainOptions(195));
  const sim::Pose2 start{1.0, 2.0, 0.5};
  StandInRobot robot(domain, "", start);
  Ros2RobotDriver driver(cfg, 195, domain);

  RobotSensors s;
  ASSERT_TRUE(WaitUntil(
      [&] {
        s = driver.Read();
        return s.scan[45] != static_cast<float>(cfg.laser().range_max_m()) && s.odom.x != 0.0;
      },
      seconds(10)));
  // Policy beam 45 points at +1 degree, beam 74 at +59.7 (the NaN beam), beam 0 at -90.
  EXPECT_EQ(s.scan[45], 1.5f);
  EXPECT_EQ(s.scan[74], static_cast<float>(cfg.laser().range_max_m()));
  EXPECT_EQ(s.scan[0], 3.0f);
  EXPECT_NEAR(s.odom.x, start.x, 1e-9);
  EXPECT_NEAR(s.odom.y, start.y, 1e-9);
  EXPECT_NEAR(s.odom.yaw, start.yaw, 1e-9);
  EXPECT_FALSE(driver.state().has_goal());
  driver.Apply({0.5, 0.2});  // no goal yet: standing
  ASSERT_TRUE(WaitUntil([&] { return robot.twists().size() == 1; }, seconds(5)));
  EXPECT_TRUE(robot.twists().back().zero());

  robot.PublishGoal(4.0, 2.0);
  ASSERT_TRUE(WaitUntil(
      [&] {
        s = driver.Read();
        return driver.state().has_goal();
      },
      seconds(5)));
  const sim::Vec2 local = sim::ToLocal(start, {4.0, 2.0});
  EXPECT_NEAR(s.goal_local.x, local.x, 1e-9);
  EXPECT_NEAR(s.goal_local.y, local.y, 1e-9);
  EXPECT_FALSE(driver.EpisodeOver());
  driver.Apply({0.5, 5.0});  // one tick's change from standing: max_dv, max_dw
  ASSERT_TRUE(WaitUntil([&] { return robot.twists().size() == 2; }, seconds(5)));
  const ros2::Twist t = robot.twists().back().twist;
  const sim::VelocityLimits limits = sim::LimitsFromConfig(cfg.sim());
  const double steps_per_tick = 1.0 / (cfg.robot().rate_hz() * cfg.sim().step_s());
  EXPECT_DOUBLE_EQ(t.linear.x, limits.max_dv * steps_per_tick);
  EXPECT_DOUBLE_EQ(t.angular.z, limits.max_dw * steps_per_tick);
  EXPECT_EQ(t.linear.y, 0.0);
  EXPECT_EQ(t.angular.x, 0.0);

  // A goal where the robot is: the episode is over and the robot stands.
  const sim::Pose2 here = robot.pose();
  robot.PublishGoal(here.x + 0.05, here.y);
  ASSERT_TRUE(WaitUntil(
      [&] {
        driver.Read();
        return driver.EpisodeOver();
      },
      seconds(5)));
  driver.Reset();
  EXPECT_FALSE(driver.state().has_goal());
  driver.Apply({0.5, 0.2});
  ASSERT_TRUE(WaitUntil([&] { return robot.twists().size() == 3; }, seconds(5)));
  EXPECT_TRUE(robot.twists().back().zero());
}

// Makes the run's weights keys in a fresh directory socnav_ros2_<name>/ (as deploy/launch.sh
// does), names them in `cfg` (so a publisher made from it signs as the learner) and writes it
// there; returns the config's path.
std::string WriteConfig(config::Config* cfg, const std::string& name) {
  const std::string dir = test_support::FreshDir("ros2", name);
  cfg->mutable_signing()->set_key_directory(test_support::MakeWeightsKeys(dir));
  std::string text;
  google::protobuf::TextFormat::PrintToString(*cfg, &text);
  const std::string path = dir + "/config.textproto";
  std::ofstream(path) << text;
  return path;
}

// The newest value of each robot stat seen so far on `reader`.
void TakeStats(const dds::Reader<wire::Stats>& reader, std::map<std::string, double>* values) {
  const auto loan = reader.TakeLoan();
  for (std::size_t i = 0; i < loan.size(); ++i) {
    if (!loan.valid(i) || std::string(loan[i].role) != "robot") continue;
    for (uint32_t k = 0; k < loan[i].values._length; ++k) {
      (*values)[loan[i].values._buffer[k].name] = loan[i].values._buffer[k].value;
    }
  }
}

// The longest time between consecutive twists within [from, to].
double LongestGapS(const std::vector<ReceivedTwist>& twists, Clock::time_point from,
                   Clock::time_point to) {
  double longest = 0.0;
  for (std::size_t i = 1; i < twists.size(); ++i) {
    if (twists[i - 1].at < from || twists[i].at > to) continue;
    longest =
        std::max(longest, std::chrono::duration<double>(twists[i].at - twists[i - 1].at).count());
  }
  return longest;
}

TEST(SocnavRobotOnRos2, DrivesAStandInRobotSwapsWeightsAndStopsWhenTheScansStop) {
  config::Config cfg = DriverConfig();
  cfg.mutable_robot()->mutable_ros2()->set_domain_id(0);  // ROS_DOMAIN_ID (197) wins
  cfg.mutable_robot()->mutable_ros2()->set_goal_x_m(100.0);
  cfg.mutable_robot()->mutable_ros2()->set_goal_y_m(0.0);
  const double period_s = 1.0 / cfg.robot().rate_hz();
  const double stale_s = cfg.robot().ros2().stale_after_s();
  const std::string path = WriteConfig(&cfg, "process");

  dds::Domain ros_domain(test_support::TestDomainOptions(197));
  StandInRobot robot(ros_domain, "", {});
  BuiltinEndpoints publications(robot.participant(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION);
  dds::Domain domain(test_support::TestDomainOptions(196));
  dds::Participant learner(domain);
  common::weights::WeightsPublisher publisher(cfg, learner);
  dds::Topic<wire::Stats> stats_topic(learner);
  dds::Reader<wire::Stats> stats(learner, stats_topic, dds::qos::Stats());
  torch::manual_seed(1);
  publisher.Publish(common::nn::PolicyActor(cfg), 1);  // transient-local: taken when it joins

  setenv("ROS_DOMAIN_ID", "197", 1);
  test_support::ChildProcess child(
      {SOCNAV_ROBOT_BIN, "--config", path, "--domain", "196", "--driver", "ROS2"}, path + ".log");
  unsetenv("ROS_DOMAIN_ID");
  std::map<std::string, double> values;
  ASSERT_TRUE(WaitUntil(
      [&] {
        TakeStats(stats, &values);
        return values["policy_version"] == 1;
      },
      seconds(90)))
      << child.Log();
  ASSERT_TRUE(WaitUntil(
      [&] {
        const auto t = robot.twists();
        return !t.empty() && !t.back().zero();
      },
      seconds(10)))
      << child.Log();

  // Commands at the control rate.
  const Clock::time_point window_start = Clock::now();
  std::this_thread::sleep_for(seconds(3));
  const Clock::time_point window_end = Clock::now();
  std::vector<ReceivedTwist> twists = robot.twists();
  const auto in_window = std::count_if(twists.begin(), twists.end(), [&](const ReceivedTwist& t) {
    return t.at >= window_start && t.at < window_end;
  });
  const double window_s = std::chrono::duration<double>(window_end - window_start).count();
  EXPECT_NEAR(static_cast<double>(in_window) / window_s, cfg.robot().rate_hz(),
              0.2 * cfg.robot().rate_hz());
  const double window_gap_s = LongestGapS(twists, window_start, window_end);
  EXPECT_LT(window_gap_s, 2.5 * period_s);

  // A swap mid-run: no missed tick, no gap in the commands.
  TakeStats(stats, &values);
  const double missed_before = values["missed_deadlines"];
  const Clock::time_point swap_start = Clock::now();
  torch::manual_seed(2);
  publisher.Publish(common::nn::PolicyActor(cfg), 2);
  ASSERT_TRUE(WaitUntil(
      [&] {
        TakeStats(stats, &values);
        return values["policy_version"] == 2;
      },
      seconds(30)));
  const double ticks_at_swap = values["ticks"];
  ASSERT_TRUE(WaitUntil(
      [&] {
        TakeStats(stats, &values);
        return values["ticks"] > ticks_at_swap;
      },
      seconds(5)));
  EXPECT_EQ(values["swaps"], 2);
  EXPECT_EQ(values["missed_deadlines"], missed_before);
  twists = robot.twists();
  const double swap_gap_s = LongestGapS(twists, swap_start, Clock::now());
  EXPECT_LT(swap_gap_s, 2.5 * period_s);

  // Scans stop: zero twists within stale_after_s and a tick, while odometry goes on.
  ASSERT_FALSE(robot.twists().back().zero());
  robot.set_scans(false);
  const Clock::time_point scans_stopped = Clock::now();
  std::this_thread::sleep_for(milliseconds(static_cast<int>(1000 * (stale_s + 1.0))));
  twists = robot.twists();
  const ReceivedTwist* first_zero = nullptr;
  for (const ReceivedTwist& t : twists) {
    if (t.at >= scans_stopped && t.zero()) {
      first_zero = &t;
      break;
    }
  }
  ASSERT_NE(first_zero, nullptr);
  const double stop_after_s = std::chrono::duration<double>(first_zero->at - scans_stopped).count();
  EXPECT_LE(stop_after_s, stale_s + period_s + 0.1);
  EXPECT_GE(stop_after_s, stale_s - 0.1) << "stopped before the scans were stale";
  std::printf(
      "[ measured ] %.1f commands/s over %.1f s (longest gap %.3f s; %.3f s across the swap); "
      "first zero twist %.3f s after the scans stopped\n",
      static_cast<double>(in_window) / window_s, window_s, window_gap_s, swap_gap_s, stop_after_s);
  for (const ReceivedTwist* t = first_zero; t != twists.data() + twists.size(); ++t) {
    EXPECT_TRUE(t->zero()) << "a command while the scans are stale";
  }
  EXPECT_NE(child.Log().find("robot: no fresh scan for"), std::string::npos) << child.Log();

  // Fresh scans again: driving on.
  robot.set_scans(true);
  const Clock::time_point scans_back = Clock::now();
  ASSERT_TRUE(WaitUntil(
      [&] {
        const auto t = robot.twists();
        return t.back().at > scans_back && !t.back().zero();
      },
      seconds(5)));

  // Only ROS 2 names on the ROS 2 domain: the robot publishes rt/cmd_vel alone.
  const std::map<std::string, std::string> want = {
      {"rt/cmd_vel", "geometry_msgs::msg::dds_::Twist_"}};
  EXPECT_TRUE(WaitUntil(
      [&] { return Others(publications.Poll(), Guid(robot.participant())) == want; }, seconds(5)));

  const int status = child.Stop(SIGTERM);
  EXPECT_EQ(test_support::ExitCode(status), 0) << child.Log();
  ASSERT_TRUE(WaitUntil([&] { return robot.twists().back().zero(); }, seconds(5)))
      << "the driver's last twist stops the robot";
  const std::string log = child.Log();
  EXPECT_NE(log.find("robot: ROS 2 on domain 197: rt/scan and rt/odom in, rt/cmd_vel out"),
            std::string::npos)
      << log;
}

// Runs socnav-robot with `env` and `args` until it exits; its exit code and output.
std::pair<int, std::string> RunRobot(const std::string& env, const std::string& args) {
  const auto [out, status] = test_support::RunCommand(env + " " + SOCNAV_ROBOT_BIN + " " + args);
  return {test_support::ExitCode(status), out};
}

TEST(SocnavRobotOnRos2, ABadRosDomainIdOrAHalfGoalExitsTwoNamingIt) {
  const std::string dir = test_support::FreshDir("ros2", "bad");
  const std::string good = dir + "/good.textproto";
  std::ofstream(good) << "robot { rate_hz: 10 }\n";
  auto [code, out] = RunRobot("ROS_DOMAIN_ID=abc", "--config " + good + " --driver ROS2");
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("socnav-robot: bad config: ROS_DOMAIN_ID=abc: not a ROS 2 domain id"),
            std::string::npos)
      << out;

  const std::string half = dir + "/half.textproto";
  std::ofstream(half) << "robot { ros2 { goal_y_m: 2 } }\n";
  std::tie(code, out) = RunRobot("", "--config " + half);
  EXPECT_EQ(code, 2) << out;
  EXPECT_NE(out.find("robot.ros2.goal_y_m: set without robot.ros2.goal_x_m"), std::string::npos)
      << out;

  std::tie(code, out) = RunRobot("", "--config " + good + " --driver ROS3");
  EXPECT_EQ(code, 2) << out;
}

}  // namespace
}  // namespace socnav::actors
