#pragma once
// Named QoS profiles, one per kind of traffic (DESIGN.md §3, NOTES-dds.md). Readers and writers
// of one topic use the same profile.

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

namespace socnav::common::dds {

// An owned dds_qos_t.
class Qos {
 public:
  // An empty QoS (every policy at its default).
  Qos();
  const dds_qos_t* get() const { return qos_.get(); }
  dds_qos_t* get() { return qos_.get(); }

 private:
  struct Deleter {
    void operator()(dds_qos_t* q) const { dds_delete_qos(q); }
  };
  std::unique_ptr<dds_qos_t, Deleter> qos_;
};

namespace qos {

// Actor -> replay transitions: RELIABLE, KEEP_ALL, at most `max_samples` batches queued in a
// reader (1024 x ~25 KB: ~26 MB). A full reader stops acknowledging, the writer's cache fills
// and dds_write blocks (back-pressure) up to `max_blocking`, then fails with
// DDS_RETCODE_TIMEOUT. Size the limit so a keeping-up reader never fills: a writer blocked on a
// full reader in its own process retries only every 10 ms (Cyclone 0.10), a remote one waits
// for retransmits.
Qos Transitions(int32_t max_samples = 1024,
                std::chrono::nanoseconds max_blocking = std::chrono::seconds(1));

// Modelserver -> replay imagined batches: as Transitions (RELIABLE, KEEP_ALL, back-pressure once
// `max_samples` batches wait in the replay's reader), with a lower default because one batch of
// 32 items at the default map size is about 1 MB (64 queued: ~64 MB).
Qos Imagined(int32_t max_samples = 64,
             std::chrono::nanoseconds max_blocking = std::chrono::seconds(1));

// Policy weights: RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 per policy id, so a late joiner gets
// the newest version at once and versions superseded in flight are dropped.
Qos Weights();

// Stats (1 Hz, ~1 KB): RELIABLE, VOLATILE, KEEP_LAST 1 per process. Reliable because it costs
// nothing at this rate and a monitor on a lossy link still sees every process; keep-last 1 so
// only the newest line matters and a stalled monitor can never throttle a sender.
Qos Stats();

// Episode results: RELIABLE, VOLATILE, KEEP_LAST 1024 (keyless). Rare and small; the depth only
// drops results for a monitor that fell more than 1024 episodes behind, never blocks an actor.
Qos EpisodeResults();

// Request/reply in one partition (see ClientPartition): RELIABLE, VOLATILE, KEEP_ALL, so no
// request or reply of the k in flight is lost; writes block at most `max_blocking`.
Qos RequestReply(const std::string& partition,
                 std::chrono::nanoseconds max_blocking = std::chrono::seconds(1));

// Durable-store watermarks: RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 per actor, so an actor that
// (re)starts learns at once what the replay already stored.
Qos Watermarks();

// ROS 2's SensorDataQoS (laser scans, odometry): BEST_EFFORT, VOLATILE, KEEP_LAST 5, XCDR1 (what
// rmw_cyclonedds_cpp speaks). A best-effort reader matches reliable and best-effort writers.
Qos Ros2SensorData();

// ROS 2's reliable QoS of depth `depth` (the default QoS at 10: velocity commands; 1: goals):
// RELIABLE, VOLATILE, KEEP_LAST `depth`, XCDR1.
Qos Ros2Reliable(int32_t depth);

// The partition of client `client_id`'s requests and replies ("socnav.rr.<client_id>").
std::string ClientPartition(const std::string& client_id);

// The partition pattern a server reads every client's requests with.
inline constexpr char kAllClientsPartition[] = "socnav.rr.*";

}  // namespace qos
}  // namespace socnav::common::dds
