// socnav_dds_perf: TransitionBatch throughput between two processes, as ddsperf does for its own
// types, so bench/dds_vs_ddsperf.sh can compare both over the same loopback config.
//   socnav_dds_perf xml --domain D           print the Cyclone XML used (for CYCLONEDDS_URI)
//   socnav_dds_perf sub --domain D -s SECS   count batches for SECS after the first arrives
//   socnav_dds_perf pub --domain D -s SECS   write actor-sized batches as fast as allowed
// --security-dir DIR (identities of deploy/security/make-identities.sh) runs pub as the actor
// role and sub as the replay role under DDS Security, --encrypt with encrypted payloads.
// Both ends use what the actor and the replay use: a batched writer (Sending::kBatched, as
// DdsActor) and a BatchingReader (as DdsReplayServer's ingest).
// sub prints "socnav_dds_perf sub: ... samples/s", then "sample_bytes N" and
// "rate_samples_per_s VALUE".
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <optional>

#include "bench/dds_bench_batch.h"
#include "common/build_info.h"
#include "common/dds/batching_reader.h"
#include "common/dds/cyclone_config.h"
#include "common/dds/participant.h"
#include "common/dds/qos.h"
#include "common/dds/topic.h"
#include "common/dds/wire_codec.h"
#include "common/dds/writer.h"
#include "common/process/malloc_tuning.h"

namespace socnav::bench {
namespace {

namespace dds = common::dds;
using Clock = std::chrono::steady_clock;

int Publish(const dds::CycloneOptions& options, double seconds, uint32_t steps_per_batch) {
  dds::Domain domain(options);
  dds::Participant participant(domain);
  dds::Topic<wire::TransitionBatch> topic(participant);
  dds::Writer<wire::TransitionBatch> writer(participant, topic, dds::qos::Transitions(),
                                            dds::Sending::kBatched);
  if (!writer.WaitForMatch(1, std::chrono::seconds(10))) {
    std::cerr << "socnav_dds_perf pub: no subscriber within 10 s\n";
    return 1;
  }
  const std::vector<common::StepRecord> steps = ActorSteps(steps_per_batch, kBeams);
  dds::BatchEncoder encoder;
  uint64_t sequence = 0;
  uint64_t blocked = 0;
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < end) {
    try {
      writer.Write(encoder.Encode(1, sequence + 1, steps));
      ++sequence;
    } catch (const dds::DdsError& e) {
      if (e.code() != DDS_RETCODE_TIMEOUT) throw;
      ++blocked;
    }
  }
  writer.Flush();
  std::printf("socnav_dds_perf pub: %llu batches, %llu writes timed out\n",
              static_cast<unsigned long long>(sequence), static_cast<unsigned long long>(blocked));
  return 0;
}

int Subscribe(const dds::CycloneOptions& options, double seconds, uint32_t steps_per_batch) {
  dds::Domain domain(options);
  dds::Participant participant(domain);
  dds::Topic<wire::TransitionBatch> topic(participant);
  dds::BatchingReader<wire::TransitionBatch> reader(participant, topic, dds::qos::Transitions());
  if (!reader.WaitForMatch(1, std::chrono::seconds(10))) {
    std::cerr << "socnav_dds_perf sub: no publisher within 10 s\n";
    return 1;
  }
  uint64_t samples = 0;
  uint64_t steps = 0;
  std::optional<Clock::time_point> start;
  const auto give_up = Clock::now() + std::chrono::seconds(10);
  while (!start || Clock::now() < *start + std::chrono::duration<double>(seconds)) {
    if (!start && Clock::now() > give_up) {
      std::cerr << "socnav_dds_perf sub: no data within 10 s\n";
      return 1;
    }
    const dds::Samples<wire::TransitionBatch>& taken = reader.Pop(std::chrono::milliseconds(10));
    if (taken.size() == 0) continue;
    if (!start) start = Clock::now();
    for (std::size_t i = 0; i < taken.size(); ++i) {
      if (!taken.valid(i)) continue;
      ++samples;
      steps += dds::StepCount(taken[i]);
    }
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - *start).count();
  const double bytes = static_cast<double>(samples) * BatchWireBytes(steps_per_batch, kBeams);
  std::printf(
      "socnav_dds_perf sub: %llu samples in %.2f s: %.0f samples/s, %.0f steps/s, %.1f MB/s\n",
      static_cast<unsigned long long>(samples), elapsed, samples / elapsed, steps / elapsed,
      bytes / elapsed / 1e6);
  std::printf("sample_bytes %zu\n", BatchWireBytes(steps_per_batch, kBeams));
  std::printf("rate_samples_per_s %.1f\n", samples / elapsed);
  return 0;
}

}  // namespace
}  // namespace socnav::bench

int main(int argc, char** argv) {
  socnav::common::process::TuneMallocForLargeBuffers();
  namespace dds = socnav::common::dds;
  CLI::App app{"socnav_dds_perf: TransitionBatch throughput between processes"};
  socnav::common::AddVersionFlag(&app, argv[0]);
  app.require_subcommand(1);
  dds::CycloneOptions options;
  socnav::config::DdsSecurityConfig security;
  bool encrypt = false;
  double seconds = 2.0;
  uint32_t steps = socnav::bench::kBatchSteps;
  for (CLI::App* sub :
       {app.add_subcommand("xml", "print the Cyclone XML"),
        app.add_subcommand("pub", "publish batches"), app.add_subcommand("sub", "count batches")}) {
    sub->add_option("--domain", options.domain_id, "DDS domain id")->required();
    sub->add_option("-s,--seconds", seconds, "duration");
    sub->add_option("--steps", steps, "agent-steps per batch");
    sub->add_option("--security-dir", *security.mutable_directory(),
                    "DDS Security identities (pub: actor, sub: replay)");
    sub->add_flag("--encrypt", encrypt, "encrypted payloads (governance-encrypted.p7s)");
  }
  CLI11_PARSE(app, argc, argv);
  options.receive_buffer_bytes = std::min<uint64_t>(
      options.receive_buffer_bytes, dds::GrantableReceiveBuffer(dds::ReadRmemMax()));
  const std::string mode = app.get_subcommands().front()->get_name();
  try {
    if (!security.directory().empty()) {
      security.set_encrypt_payloads(encrypt);
      options.security = dds::SecurityFilesFor(security, mode == "sub" ? "replay" : "actor");
    }
    if (mode == "xml") {
      std::cout << dds::CycloneXml(options) << "\n";
      return 0;
    }
    return mode == "pub" ? socnav::bench::Publish(options, seconds, steps)
                         : socnav::bench::Subscribe(options, seconds, steps);
  } catch (const std::exception& e) {
    std::cerr << "socnav_dds_perf " << mode << ": " << e.what() << "\n";
    return 2;
  }
}
