#include "common/config_loader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

namespace socnav::common {
namespace {

using ::testing::HasSubstr;

std::string ErrorOf(const std::string& text) {
  try {
    ParseConfig(text, "test.textproto");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigLoader, DefaultsAreTheSeedSettings) {
  const config::Config cfg = ParseConfig("", "empty");
  EXPECT_DOUBLE_EQ(cfg.sim().step_s(), 0.1);
  EXPECT_EQ(cfg.laser().beams(), 360u);
  EXPECT_DOUBLE_EQ(cfg.laser().range_min_m(), 0.21);
  EXPECT_EQ(cfg.map().rows(), 80u);
  EXPECT_EQ(cfg.map().cols(), 160u);
  EXPECT_DOUBLE_EQ(cfg.reward().w1(), 7.0);
  EXPECT_DOUBLE_EQ(cfg.reward().r_collision(), -20.0);
}

TEST(ConfigLoader, PresetsLoad) {
  for (const char* name : {"smoke", "quickstart", "lite", "paper"}) {
    const std::string path =
        std::string(SOCNAV_SOURCE_DIR) + "/deploy/configs/" + name + ".textproto";
    EXPECT_NO_THROW(LoadConfig(path)) << path;
  }
  EXPECT_EQ(LoadConfig(std::string(SOCNAV_SOURCE_DIR) + "/deploy/configs/paper.textproto")
                .scenario()
                .kinds_size(),
            4);
  // The harness preset ends every run on the same real-data budget.
  EXPECT_GT(LoadConfig(std::string(SOCNAV_SOURCE_DIR) + "/deploy/configs/lite.textproto")
                .learner()
                .max_env_steps(),
            0u);
}

TEST(ConfigLoader, UnknownFieldNamesLineAndField) {
  const std::string err = ErrorOf("sim {\n  step_s: 0.1\n  num_agnets: 4\n}\n");
  EXPECT_THAT(err, HasSubstr("test.textproto:3:"));
  EXPECT_THAT(err, HasSubstr("num_agnets"));
}

TEST(ConfigLoader, OutOfRangeNamesLineColumnAndField) {
  const std::string err = ErrorOf("laser {\n  beams: 0\n}\n");
  EXPECT_THAT(err, HasSubstr("test.textproto:2:3: laser.beams: 0 is below the minimum 1"));
  EXPECT_THAT(ErrorOf("sim { step_s: 5 }"), HasSubstr("sim.step_s: 5 is above the maximum 1"));
}

TEST(ConfigLoader, WrongTypeIsAParseError) {
  EXPECT_THAT(ErrorOf("sim {\n num_agents: \"four\"\n}"),
              HasSubstr("test.textproto:2:14: num_agents: Expected integer"));
  EXPECT_THAT(ErrorOf("encoder { kind: SONAR }"), HasSubstr("SONAR"));
}

TEST(ConfigLoader, RepeatedFieldsAreRangeCheckedEntryByEntryAndCounted) {
  EXPECT_THAT(ErrorOf("policy {\n conv_channels: 4\n conv_channels: 2000000000\n}"),
              HasSubstr("test.textproto:3:2: policy.conv_channels[1]: 2000000000 is above the "
                        "maximum 1024"));
  EXPECT_THAT(ErrorOf("world_model { encoder_channels: 0 }"),
              HasSubstr("world_model.encoder_channels[0]: 0 is below the minimum 1"));
  std::string channels = "policy {";
  for (int i = 0; i < 9; ++i) channels += " conv_channels: 4";
  EXPECT_THAT(ErrorOf(channels + " }"), HasSubstr("policy.conv_channels: 9 entries, at most 8"));
  std::string peers = "dds {";
  for (int i = 0; i < 257; ++i) peers += " peers: \"10.0.0.1\"";
  EXPECT_THAT(ErrorOf(peers + " }"), HasSubstr("dds.peers: 257 entries, at most 256"));
  std::string kinds = "scenario {";
  for (int i = 0; i < 65; ++i) kinds += " kinds: CROSSING";
  EXPECT_THAT(ErrorOf(kinds + " }"), HasSubstr("scenario.kinds: 65 entries, at most 64"));
  EXPECT_NO_THROW(ParseConfig("policy { conv_channels: [4, 8, 16, 32] }", "ok.textproto"));
}

TEST(ConfigLoader, NonFiniteValuesRejected) {
  EXPECT_THAT(ErrorOf("reward { w1: nan }"), HasSubstr("reward.w1: must be a finite number"));
}

TEST(ConfigLoader, RunNameAndRunFoldersCannotLeaveTheirDirectory) {
  EXPECT_THAT(ErrorOf("run {\n name: \"../elsewhere\"\n}"),
              HasSubstr("test.textproto:2:2: run.name: \"../elsewhere\" must be a plain folder"));
  EXPECT_THAT(ErrorOf("run { name: \"..\" }"), HasSubstr("run.name"));
  EXPECT_THAT(ErrorOf("run { name: \"\" }"), HasSubstr("run.name"));
  EXPECT_THAT(ErrorOf("replay { directory: \"log/../../x\" }"),
              HasSubstr("replay.directory: \"log/../../x\" must name a folder under the run"));
  EXPECT_THAT(ErrorOf("learner { checkpoint_dir: \"../ckpt\" }"),
              HasSubstr("learner.checkpoint_dir"));
  EXPECT_THAT(ErrorOf("modelserver { checkpoint_dir: \"\" }"),
              HasSubstr("modelserver.checkpoint_dir"));
  // Absolute folders are the user's explicit choice; ".." inside a name is just a name.
  EXPECT_EQ(ErrorOf("replay { directory: \"/data/replay\" }\nrun { name: \"a..b\" }"), "");
}

TEST(ConfigLoader, CrossFieldRules) {
  EXPECT_THAT(ErrorOf("laser {\n range_min_m: 2\n range_max_m: 1\n}"),
              HasSubstr("test.textproto:3:2: laser.range_max_m"));
  EXPECT_THAT(ErrorOf("laser { fov_min_deg: 10 fov_max_deg: 10 }"), HasSubstr("laser.fov_max_deg"));
  EXPECT_THAT(ErrorOf("map { dilation_px: 4 }"), HasSubstr("map.dilation_px: 4 must be odd"));
  EXPECT_THAT(ErrorOf("sim { agent_radius_min_m: 0.5 }"), HasSubstr("sim.agent_radius_min_m"));
}

TEST(ConfigLoader, BadPedestrianSettingsAreNamed) {
  EXPECT_THAT(ErrorOf("sim {\n pedestrians {\n  orca { time_horizon_s: 0 }\n }\n}"),
              HasSubstr("test.textproto:3:10: sim.pedestrians.orca.time_horizon_s: 0 is below the "
                        "minimum 0.01"));
  EXPECT_THAT(ErrorOf("sim { pedestrians { social_force { behind_weight: 2 } } }"),
              HasSubstr("sim.pedestrians.social_force.behind_weight: 2 is above the maximum 1"));
  EXPECT_THAT(ErrorOf("sim { pedestrians { count: 257 } }"), HasSubstr("sim.pedestrians.count"));
  EXPECT_THAT(ErrorOf("sim { pedestrians { kind: WALKER } }"), HasSubstr("WALKER"));
  EXPECT_THAT(ErrorOf("sim {\n pedestrians {\n  radius_max_m: 0.2\n }\n}"),
              HasSubstr("test.textproto:3:3: sim.pedestrians.radius_max_m: 0.2 must be at least "
                        "sim.pedestrians.radius_min_m (0.3)"));
  EXPECT_THAT(ErrorOf("sim { pedestrians { preferred_speed_min: 1.5 } }"),
              HasSubstr("sim.pedestrians.preferred_speed_min: 1 must be at least"));
  EXPECT_EQ(ErrorOf("sim { pedestrians { count: 5 kind: SOCIAL_FORCE visible: true } }"), "");
}

TEST(ConfigLoader, StrictScheduleRules) {
  EXPECT_EQ(ErrorOf("mbpo { schedule: STRICT }"), "");
  EXPECT_THAT(ErrorOf("mbpo { schedule: STRICT\n real_ratio: 0.01 }"),
              HasSubstr("test.textproto:2:2: mbpo.real_ratio: 0.01 x td3.batch_size 32 rounds to "
                        "no real item per update"));
  EXPECT_THAT(ErrorOf("mbpo { schedule: STRICT warmup_steps: 2000 }\n"
                      "replay { min_size_to_sample: 500 }"),
              HasSubstr("replay.min_size_to_sample: 500 is below mbpo.warmup_steps 2000"));
  // Model-free (all real) needs no world model before the first update.
  EXPECT_EQ(ErrorOf("mbpo { schedule: STRICT warmup_steps: 2000 real_ratio: 1 }\n"
                    "replay { min_size_to_sample: 500 }"),
            "");
  // FREE_RUNNING keeps its old freedom.
  EXPECT_EQ(
      ErrorOf("mbpo { real_ratio: 0.01 warmup_steps: 2000 } replay { min_size_to_sample: 5 }"), "");
}

TEST(ConfigLoader, AMessageGivenTwiceInOneLayerIsAnError) {
  // Text format itself does not merge a singular message written twice.
  const std::string err = ErrorOf("mbpo { real_ratio: 0.5 }\nmbpo { updates_per_step: 2 }\n");
  EXPECT_THAT(err, HasSubstr("test.textproto:2:6: "));
  EXPECT_THAT(err, HasSubstr("Non-repeated field \"mbpo\" is specified multiple times"));
}

TEST(ConfigLoader, AnOverlayOverridesScalarsMergesMessagesAndReplacesLists) {
  const config::Config cfg = ParseConfig(
      "mbpo { real_ratio: 0.1 warmup_steps: 7 }\n"
      "scenario { kinds: [PASSING, TOWARDS] }\n"
      "# socnav-overlay: a method\n"
      "mbpo { real_ratio: 1 updates_per_step: 20 }\n"
      "encoder { kind: RAW_SCANS }\n"
      "scenario { kinds: [CROSSING] }\n",
      "test.textproto");
  EXPECT_DOUBLE_EQ(cfg.mbpo().real_ratio(), 1.0);
  EXPECT_EQ(cfg.mbpo().warmup_steps(), 7u);  // kept from the base
  EXPECT_EQ(cfg.mbpo().updates_per_step(), 20u);
  EXPECT_EQ(cfg.encoder().kind(), config::RAW_SCANS);
  ASSERT_EQ(cfg.scenario().kinds_size(), 1);
  EXPECT_EQ(cfg.scenario().kinds(0), config::CROSSING);
}

TEST(ConfigLoader, OverlayErrorsNameTheFileLine) {
  EXPECT_THAT(ErrorOf("sim { num_agents: 4 }\n# socnav-overlay\nmbpo { real_ratio: 2 }\n"),
              HasSubstr("test.textproto:3:8: mbpo.real_ratio: 2 is above the maximum 1"));
  EXPECT_THAT(ErrorOf("sim { num_agents: 4 }\n# socnav-overlay\nsim { bogus: 1 }\n"),
              HasSubstr("test.textproto:3:"));
  // Within one overlay a message written twice is an error, as in plain text format.
  const std::string twice =
      ErrorOf("# socnav-overlay\nmbpo { real_ratio: 1 }\nmbpo { real_ratio: 1 }\n");
  EXPECT_THAT(twice, HasSubstr("test.textproto:3:6: "));
  EXPECT_THAT(twice, HasSubstr("Non-repeated field \"mbpo\" is specified multiple times"));
}

TEST(ConfigLoader, MissingFileIsAConfigError) {
  EXPECT_THROW(LoadConfig("/nonexistent/socnav.textproto"), ConfigError);
}

TEST(ConfigLoader, ADirectoryIsAConfigErrorNotTheDefaults) {
  try {
    LoadConfig(SOCNAV_SOURCE_DIR "/deploy/configs");
    FAIL() << "a directory loaded as a config";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
}

TEST(ConfigLoader, RoundTripsThroughText) {
  const config::Config cfg = ParseConfig("sim { num_agents: 6 } run { seed: 42 }", "x");
  const config::Config again = ParseConfig(ConfigToText(cfg), "copy");
  EXPECT_EQ(again.sim().num_agents(), 6u);
  EXPECT_EQ(again.run().seed(), 42u);
}

}  // namespace
}  // namespace socnav::common
