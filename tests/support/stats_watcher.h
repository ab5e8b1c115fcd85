#pragma once
// The newest Stats values of every process of a domain, for tests that watch a running cluster.

#include <chrono>
#include <functional>
#include <map>
#include <string>

#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/reader.h"
#include "common/dds/topic.h"
#include "common/dds/wire_types.h"
#include "tests/support/wait_until.h"

namespace socnav::test_support {

// Per process key: role and the newest values.
struct ProcessStats {
  std::string role;
  std::map<std::string, double> values;
  // The value of `name`, or `fallback` when the process does not publish it.
  double Get(const std::string& name, double fallback = -1.0) const {
    const auto it = values.find(name);
    return it == values.end() ? fallback : it->second;
  }
};
using ClusterStats = std::map<std::string, ProcessStats>;

class StatsWatcher {
 public:
  // Reads Stats on `participant` (which must outlive this).
  explicit StatsWatcher(const common::dds::Participant& participant)
      : topic_(participant), reader_(participant, topic_, common::dds::qos::Stats()) {}

  // Takes what arrived and returns the newest values of every process seen so far.
  const ClusterStats& Poll() {
    for (;;) {
      const auto loan = reader_.TakeLoan(64);
      if (loan.size() == 0) break;
      for (std::size_t i = 0; i < loan.size(); ++i) {
        if (!loan.valid(i)) continue;
        ProcessStats& p = stats_[loan[i].process];
        p.role = loan[i].role;
        for (uint32_t k = 0; k < loan[i].values._length; ++k) {
          p.values[loan[i].values._buffer[k].name] = loan[i].values._buffer[k].value;
        }
      }
    }
    return stats_;
  }

  // Drops what was seen of `process` (e.g. before it restarts under the same key).
  void Forget(const std::string& process) {
    Poll();
    stats_.erase(process);
  }

  // Polls until `done(stats)` holds or `timeout` passes; whether it held.
  bool WaitFor(const std::function<bool(const ClusterStats&)>& done,
               std::chrono::nanoseconds timeout) {
    return WaitUntil([&] { return done(Poll()); }, timeout);
  }

 private:
  common::dds::Topic<wire::Stats> topic_;
  common::dds::Reader<wire::Stats> reader_;
  ClusterStats stats_;
};

}  // namespace socnav::test_support
