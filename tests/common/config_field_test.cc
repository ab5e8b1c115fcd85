#include "common/config_field.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "common/config_loader.h"

namespace socnav::common {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

// What FieldText throws for `path` in the config `text` ("" when it throws nothing).
std::string ErrorOf(const std::string& text, const std::string& path) {
  try {
    FieldText(ParseConfig(text, "test.textproto"), path);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigField, UnsetFieldsGiveTheirDefaults) {
  const config::Config cfg = ParseConfig("", "empty");
  EXPECT_EQ(FieldText(cfg, "learner.publish_every"), "50");
  EXPECT_EQ(FieldText(cfg, "dds.receive_buffer_mb"), "8");
  EXPECT_EQ(FieldText(cfg, "sim.num_agents"), "4");
  EXPECT_EQ(FieldText(cfg, "learner.max_env_steps"), "0");
  EXPECT_EQ(FieldText(cfg, "run.name"), "run");
  EXPECT_EQ(FieldText(cfg, "policy.leaky_slope"), "0.01");
  EXPECT_EQ(FieldText(cfg, "policy.sparse_first_layer"), "true");
  EXPECT_EQ(FieldText(cfg, "mbpo.schedule"), "FREE_RUNNING");
  EXPECT_EQ(FieldText(cfg, "dds.interface"), "");
  EXPECT_EQ(FieldText(cfg, "scenario.kinds"), "");
}

TEST(ConfigField, SetFieldsGiveTheirValues) {
  const config::Config cfg = ParseConfig(
      "learner { publish_every: 20 max_env_steps: 5000 }\n"
      "sim { num_agents: 1 step_s: 0.05 }\n"
      "policy { sparse_first_layer: false }\n"
      "td3 { actor_lr: 3.3e-4 }\n",
      "test.textproto");
  EXPECT_EQ(FieldText(cfg, "learner.publish_every"), "20");
  EXPECT_EQ(FieldText(cfg, "learner.max_env_steps"), "5000");
  EXPECT_EQ(FieldText(cfg, "sim.num_agents"), "1");
  EXPECT_EQ(FieldText(cfg, "sim.step_s"), "0.05");
  EXPECT_EQ(FieldText(cfg, "policy.sparse_first_layer"), "false");
  EXPECT_EQ(std::stod(FieldText(cfg, "td3.actor_lr")), 3.3e-4) << "round-trips";
}

TEST(ConfigField, EnumsByValueName) {
  const config::Config cfg =
      ParseConfig("mbpo { schedule: STRICT }\nworld_model { architecture: SEED }\n", "test");
  EXPECT_EQ(FieldText(cfg, "mbpo.schedule"), "STRICT");
  EXPECT_EQ(FieldText(cfg, "world_model.architecture"), "SEED");
}

TEST(ConfigField, RepeatedFieldsJoinedByCommas) {
  const config::Config cfg = ParseConfig(
      "scenario { kinds: [PASSING, TOWARDS] }\npolicy { conv_channels: [4, 8, 16] }\n"
      "dds { peers: [\"10.0.0.1\", \"node-b\"] }\n",
      "test");
  EXPECT_EQ(FieldText(cfg, "scenario.kinds"), "PASSING,TOWARDS");
  EXPECT_EQ(FieldText(cfg, "policy.conv_channels"), "4,8,16");
  EXPECT_EQ(FieldText(cfg, "dds.peers"), "10.0.0.1,node-b");
}

TEST(ConfigField, StringsRawWithoutQuotes) {
  const config::Config cfg =
      ParseConfig("run { name: \"my-run.2\" }\ndds { interface: \"eth0\" }\n", "test");
  EXPECT_EQ(FieldText(cfg, "run.name"), "my-run.2");
  EXPECT_EQ(FieldText(cfg, "dds.interface"), "eth0");
}

TEST(ConfigField, UnknownFieldNamesPathAndPart) {
  EXPECT_THAT(ErrorOf("", "learner.publsh_every"),
              AllOf(HasSubstr("learner.publsh_every"), HasSubstr("'publsh_every'")));
  EXPECT_THAT(ErrorOf("", "lerner.publish_every"),
              AllOf(HasSubstr("lerner.publish_every"), HasSubstr("'lerner'")));
  EXPECT_THAT(ErrorOf("", "run.name.x"), AllOf(HasSubstr("run.name.x"), HasSubstr("'x'")));
  EXPECT_THAT(ErrorOf("", "dds.peers.x"), AllOf(HasSubstr("dds.peers.x"), HasSubstr("'x'")));
  EXPECT_THAT(ErrorOf("", ""), HasSubstr("''"));
}

TEST(ConfigField, MessagePathIsAnError) {
  EXPECT_THAT(ErrorOf("learner { publish_every: 20 }", "learner"),
              AllOf(HasSubstr("learner"), HasSubstr("a message")));
}

TEST(ConfigField, OverlaysAreMerged) {
  const config::Config quickstart =
      LoadConfig(std::string(SOCNAV_SOURCE_DIR) + "/deploy/configs/quickstart.textproto");
  EXPECT_EQ(FieldText(quickstart, "learner.publish_every"), "20");  // the file's value
  EXPECT_EQ(FieldText(quickstart, "run.name"), "quickstart");
  EXPECT_EQ(FieldText(quickstart, "learner.max_env_steps"), "0");  // unset there: the default
  const config::Config merged = ParseConfig(
      "learner { publish_every: 20 }\ndds { receive_buffer_mb: 4 }\n"
      "# socnav-overlay: test\nlearner { publish_every: 7 }\n",
      "test");
  EXPECT_EQ(FieldText(merged, "learner.publish_every"), "7");
  EXPECT_EQ(FieldText(merged, "dds.receive_buffer_mb"), "4");
}

}  // namespace
}  // namespace socnav::common
