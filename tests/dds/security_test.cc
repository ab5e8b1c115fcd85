// DDS Security by role on loopback (domains 134-137, 139), with identities that
// deploy/security/make-identities.sh makes for each test: only the learner may create a weights
// writer, no role may write another's watermarks, replies, transitions or imagined batches, the
// learner's weights reach an actor but not a participant without security, sample requests in a
// client partition reach the replay, and missing identity files or a domain above 230 are
// refused with the file or the field named. Each role runs in a forked child (one Cyclone
// security configuration per domain per process).

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>

#include "common/dds/cyclone_config.h"
#include "common/dds/dds_error.h"
#include "common/dds/open_domain.h"
#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/reader.h"
#include "common/dds/topic.h"
#include "common/dds/wire_types.h"
#include "common/dds/writer.h"
#include "tests/support/identities.h"

namespace socnav::common::dds {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;

// Child exit codes.
constexpr int kChildOk = 0;
constexpr int kChildFailed = 1;
constexpr int kChildThrew = 2;

std::string MakeIdentities(const std::string& name) {
  return test_support::MakeIdentities("dds_security", name);
}

config::DdsConfig Secured(uint32_t domain, const std::string& dir) {
  config::DdsConfig cfg;
  cfg.set_domain_id(domain);
  cfg.set_receive_buffer_mb(1);
  if (!dir.empty()) cfg.mutable_security()->set_directory(dir);
  return cfg;
}

// Runs `body` in a forked child (killed after 30 s) and returns its exit code, or -1 when it did
// not exit normally. The parent must hold no DDS entity while it forks.
int RunInChild(const std::function<int()>& body) {
  const pid_t pid = fork();
  if (pid == 0) {
    alarm(30);
    int rc = kChildThrew;
    try {
      rc = body();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "child: %s\n", e.what());
    }
    std::fflush(stderr);
    _exit(rc);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Starts `body` in a forked child without waiting; Wait returns its exit code like RunInChild.
class Child {
 public:
  explicit Child(const std::function<int()>& body) {
    pid_ = fork();
    if (pid_ == 0) _exit(RunInChild(body));
  }
  int Wait() {
    int status = 0;
    waitpid(pid_, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

 private:
  pid_t pid_ = -1;
};

wire::PolicyWeights Weights(uint64_t version) {
  wire::PolicyWeights w{};
  w.version = version;
  w.architecture_id = const_cast<char*>("security-test");
  return w;
}

// Writes weights every 100 ms for `duration` as `role`; kChildOk when a reader matched at some
// point.
int WriteWeights(const config::DdsConfig& cfg, const std::string& role, seconds duration) {
  const auto domain = OpenDomain(cfg, role);
  Participant participant(*domain);
  Topic<wire::PolicyWeights> topic(participant);
  Writer<wire::PolicyWeights> writer(participant, topic, qos::Weights());
  const auto end = std::chrono::steady_clock::now() + duration;
  uint64_t version = 1;
  bool matched = false;
  while (std::chrono::steady_clock::now() < end) {
    writer.Write(Weights(version++));
    matched = matched || writer.MatchedReaders() > 0;
    std::this_thread::sleep_for(milliseconds(100));
  }
  return matched ? kChildOk : kChildFailed;
}

// Reads weights as `role` (empty cfg security: none) for up to `duration`; kChildOk when one
// came, kChildFailed when none did.
int ReadWeights(const config::DdsConfig& cfg, const std::string& role, seconds duration) {
  const auto domain = OpenDomain(cfg, role);
  Participant participant(*domain);
  Topic<wire::PolicyWeights> topic(participant);
  Reader<wire::PolicyWeights> reader(participant, topic, qos::Weights());
  Samples<wire::PolicyWeights> samples(4);
  const auto end = std::chrono::steady_clock::now() + duration;
  while (std::chrono::steady_clock::now() < end) {
    if (reader.Take(samples) > 0) {
      for (std::size_t i = 0; i < samples.size(); ++i) {
        if (!samples.valid(i)) continue;
        std::this_thread::sleep_for(seconds(1));  // stay matched while the writer looks
        return kChildOk;
      }
    }
    std::this_thread::sleep_for(milliseconds(20));
  }
  return kChildFailed;
}

TEST(DdsSecurity, OnlyTheLearnerMayCreateAWeightsWriter) {
  const config::DdsConfig cfg = Secured(134, MakeIdentities("writers"));
  for (const std::string role : {"actor", "replay", "modelserver", "robot", "monitor"}) {
    const int rc = RunInChild([&] {
      const auto domain = OpenDomain(cfg, role);
      Participant participant(*domain);
      Topic<wire::PolicyWeights> topic(participant);
      try {
        Writer<wire::PolicyWeights> writer(participant, topic, qos::Weights());
      } catch (const DdsError& e) {
        std::fprintf(stderr, "%s: %s\n", role.c_str(), e.what());
        return kChildOk;
      }
      return kChildFailed;
    });
    EXPECT_EQ(rc, kChildOk) << role << " created a PolicyWeights writer";
  }
  EXPECT_EQ(RunInChild([&] {
              const auto domain = OpenDomain(cfg, "learner");
              Participant participant(*domain);
              Topic<wire::PolicyWeights> topic(participant);
              Writer<wire::PolicyWeights> writer(participant, topic, qos::Weights());
              return kChildOk;
            }),
            kChildOk);
}

// kChildOk when `role` can create a writer of T on its topic, kChildFailed when security refuses.
template <typename T>
int TryWriter(const config::DdsConfig& cfg, const std::string& role, const Qos& qos) {
  const auto domain = OpenDomain(cfg, role);
  Participant participant(*domain);
  try {
    Topic<T> topic(participant);
    Writer<T> writer(participant, topic, qos);
  } catch (const DdsError& e) {
    std::fprintf(stderr, "%s: %s\n", role.c_str(), e.what());
    return kChildFailed;
  }
  return kChildOk;
}

TEST(DdsSecurity, ForgedWatermarksRepliesAndTransitionsCannotBeWritten) {
  const config::DdsConfig cfg = Secured(139, MakeIdentities("forgers"));
  // An actor's identity may not acknowledge batches (watermarks) nor answer sample requests;
  // nobody but actors writes transitions, nobody but the model server imagined batches.
  EXPECT_EQ(RunInChild([&] { return TryWriter<wire::Watermark>(cfg, "actor", qos::Watermarks()); }),
            kChildFailed);
  EXPECT_EQ(RunInChild([&] {
              return TryWriter<wire::SampleReply>(cfg, "actor",
                                                  qos::RequestReply(qos::ClientPartition("x")));
            }),
            kChildFailed);
  EXPECT_EQ(RunInChild([&] {
              return TryWriter<wire::TransitionBatch>(cfg, "learner", qos::Transitions());
            }),
            kChildFailed);
  EXPECT_EQ(
      RunInChild([&] { return TryWriter<wire::ImaginedBatch>(cfg, "learner", qos::Imagined()); }),
      kChildFailed);
  EXPECT_EQ(
      RunInChild([&] { return TryWriter<wire::Watermark>(cfg, "monitor", qos::Watermarks()); }),
      kChildFailed);
  // The roles that own them may.
  EXPECT_EQ(
      RunInChild([&] { return TryWriter<wire::Watermark>(cfg, "replay", qos::Watermarks()); }),
      kChildOk);
  EXPECT_EQ(RunInChild(
                [&] { return TryWriter<wire::TransitionBatch>(cfg, "actor", qos::Transitions()); }),
            kChildOk);
}

TEST(DdsSecurity, WeightsReachAnActorButNotAParticipantWithoutSecurity) {
  const std::string dir = MakeIdentities("weights");
  const config::DdsConfig cfg = Secured(135, dir);
  Child learner([&] { return WriteWeights(cfg, "learner", seconds(8)); });
  Child actor([&] { return ReadWeights(cfg, "actor", seconds(8)); });
  Child outsider([&] { return ReadWeights(Secured(135, ""), "", seconds(6)); });
  EXPECT_EQ(actor.Wait(), kChildOk) << "the actor got no weights";
  EXPECT_EQ(outsider.Wait(), kChildFailed) << "a participant without security got weights";
  EXPECT_EQ(learner.Wait(), kChildOk);
}

TEST(DdsSecurity, SampleRequestsInAClientPartitionReachTheReplay) {
  const config::DdsConfig cfg = Secured(136, MakeIdentities("requests"));
  Child learner([&] {
    const auto domain = OpenDomain(cfg, "learner");
    Participant participant(*domain);
    Topic<wire::SampleRequest> topic(participant);
    Writer<wire::SampleRequest> writer(participant, topic,
                                       qos::RequestReply(qos::ClientPartition("learner")));
    if (!writer.WaitForMatch(1, seconds(10))) return kChildFailed;
    wire::SampleRequest request{};
    request.header.client_id = const_cast<char*>("learner");
    request.header.correlation_id = 7;
    request.table = const_cast<char*>("env");
    request.batch_size = 4;
    writer.Write(request);
    std::this_thread::sleep_for(seconds(2));
    return kChildOk;
  });
  const int replay = RunInChild([&] {
    const auto domain = OpenDomain(cfg, "replay");
    Participant participant(*domain);
    Topic<wire::SampleRequest> topic(participant);
    Reader<wire::SampleRequest> reader(participant, topic,
                                       qos::RequestReply(qos::kAllClientsPartition));
    Samples<wire::SampleRequest> samples(4);
    const auto end = std::chrono::steady_clock::now() + seconds(12);
    while (std::chrono::steady_clock::now() < end) {
      if (reader.Take(samples) > 0 && samples.valid(0)) {
        return samples[0].header.correlation_id == 7 ? kChildOk : kChildFailed;
      }
      std::this_thread::sleep_for(milliseconds(20));
    }
    return kChildFailed;
  });
  EXPECT_EQ(replay, kChildOk) << "the replay got no sample request";
  EXPECT_EQ(learner.Wait(), kChildOk);
}

TEST(DdsSecurity, MissingIdentityFilesAndDomainsAbove230AreRefusedByName) {
  const std::string dir = MakeIdentities("missing");
  std::filesystem::remove(dir + "/robot/key.pem");
  try {
    OpenDomain(Secured(137, dir), "robot");
    FAIL() << "a robot without its key opened a secure domain";
  } catch (const DomainStartupError& e) {
    EXPECT_NE(std::string(e.what()).find("robot/key.pem"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("make-identities.sh"), std::string::npos) << e.what();
  }
  EXPECT_THROW(OptionsFromConfig(Secured(231, dir), "actor"), std::invalid_argument);
  EXPECT_THROW(OptionsFromConfig(Secured(137, dir), ""), std::invalid_argument);
  const CycloneOptions ok = OptionsFromConfig(Secured(137, dir), "actor");
  ASSERT_TRUE(ok.security);
  EXPECT_EQ(ok.security->permissions,
            std::filesystem::absolute(dir + "/actor/permissions.p7s").string());
  const std::string xml = CycloneXml(ok);
  EXPECT_NE(xml.find("<Governance>file:" + ok.security->governance + "</Governance>"),
            std::string::npos)
      << xml;
  config::DdsConfig encrypted = Secured(137, dir);
  encrypted.mutable_security()->set_encrypt_payloads(true);
  EXPECT_NE(OptionsFromConfig(encrypted, "actor").security->governance.find("encrypted"),
            std::string::npos);
}

}  // namespace
}  // namespace socnav::common::dds
