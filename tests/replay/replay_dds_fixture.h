#pragma once
// What the in-process DDS tests of socnav-replay share: a loopback domain, a ReplayService with
// its DdsReplayServer, and an actor's batch writer and watermark reader.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "common/config_loader.h"
#include "common/dds/cyclone_config.h"
#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/reader.h"
#include "common/dds/topic.h"
#include "common/dds/wire_codec.h"
#include "common/dds/writer.h"
#include "replay/dds_replay_server.h"
#include "replay/replay_service.h"
#include "tests/support/scratch_dir.h"
#include "tests/support/wait_until.h"

namespace socnav::replay::testing_dds {

using test_support::WaitUntil;

namespace dds = common::dds;

// Loopback options on `domain` with a receive buffer this machine grants.
inline dds::CycloneOptions TestOptions(uint32_t domain) {
  dds::CycloneOptions options;
  options.domain_id = domain;
  options.receive_buffer_bytes =
      std::min<uint64_t>(4ull << 20, dds::GrantableReceiveBuffer(dds::ReadRmemMax()));
  return options;
}

// A replay service (fresh log in `name`) with its server on `domain`, plus an actor's writer
// and watermark reader. `configure` may change the server options and `before_serving` the
// recovered service before the server starts.
class ServerFixture {
 public:
  ServerFixture(uint32_t domain, const std::string& name, const config::Config& cfg,
                const std::function<void(DdsReplayServerOptions*)>& configure = {},
                const std::function<void(ReplayService*)>& before_serving = {})
      : cfg_(cfg),
        domain_(TestOptions(domain)),
        participant_(domain_),
        service_(cfg_),
        batches_topic_(participant_),
        watermarks_topic_(participant_),
        batches_(participant_, batches_topic_, dds::qos::Transitions()),
        watermarks_(participant_, watermarks_topic_, dds::qos::Watermarks()) {
    service_.Recover(test_support::ClearedDir("replay_dds", name));
    if (before_serving) before_serving(&service_);
    DdsReplayServerOptions options;
    options.process = "replay-test";
    options.stats_period = std::chrono::milliseconds(200);
    options.sample_timeout = std::chrono::milliseconds(300);
    if (configure) configure(&options);
    server_ = std::make_unique<DdsReplayServer>(cfg_, &service_, participant_, options);
    EXPECT_TRUE(batches_.WaitForMatch(1, std::chrono::seconds(5)));
  }

  // Stops and deletes the server (its readers and writers go with it), as a crash would.
  void StopServer() { server_.reset(); }

  void Send(uint32_t actor, uint64_t sequence, const std::vector<common::StepRecord>& steps) {
    batches_.Write(encoder_.Encode(actor, sequence, steps));
  }

  // Takes watermarks until `actor`'s reaches `sequence`; false after 10 s.
  bool AwaitWatermark(uint32_t actor, uint64_t sequence) {
    return WaitUntil([&] {
      const auto loan = watermarks_.TakeLoan();
      for (std::size_t i = 0; i < loan.size(); ++i) {
        if (loan.valid(i)) marks_[loan[i].actor] = loan[i].sequence_number;
      }
      return marks_[actor] >= sequence;
    });
  }

  const config::Config& cfg() const { return cfg_; }
  const dds::Participant& participant() const { return participant_; }
  ReplayService& service() { return service_; }
  DdsReplayServer& server() { return *server_; }
  std::map<uint32_t, uint64_t>& marks() { return marks_; }

 private:
  config::Config cfg_;
  dds::Domain domain_;
  dds::Participant participant_;
  ReplayService service_;
  dds::Topic<wire::TransitionBatch> batches_topic_;
  dds::Topic<wire::Watermark> watermarks_topic_;
  dds::Writer<wire::TransitionBatch> batches_;
  dds::Reader<wire::Watermark> watermarks_;
  dds::BatchEncoder encoder_;
  std::map<uint32_t, uint64_t> marks_;
  std::unique_ptr<DdsReplayServer> server_;
};

}  // namespace socnav::replay::testing_dds
