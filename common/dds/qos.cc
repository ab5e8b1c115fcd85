#include "common/dds/qos.h"

namespace socnav::common::dds {

Qos::Qos() : qos_(dds_create_qos()) {}

namespace qos {
namespace {

dds_duration_t Ns(std::chrono::nanoseconds d) { return static_cast<dds_duration_t>(d.count()); }

// Plain CDR (XCDR1) only, as ROS 2's rmw_cyclonedds_cpp writes and reads.
void SetXcdr1(Qos& q) {
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(q.get(), 1, &xcdr1);
}

}  // namespace

Qos Transitions(int32_t max_samples, std::chrono::nanoseconds max_blocking) {
  Qos q;
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, Ns(max_blocking));
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_ALL, 0);
  dds_qset_resource_limits(q.get(), max_samples, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  return q;
}

Qos Imagined(int32_t max_samples, std::chrono::nanoseconds max_blocking) {
  return Transitions(max_samples, max_blocking);
}

Qos Weights() {
  Qos q;
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
  return q;
}

Qos Stats() {
  Qos q;
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
  return q;
}

Qos EpisodeResults() {
  Qos q;
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1024);
  return q;
}

Qos RequestReply(const std::string& partition, std::chrono::nanoseconds max_blocking) {
  Qos q;
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, Ns(max_blocking));
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_ALL, 0);
  dds_qset_partition1(q.get(), partition.c_str());
  return q;
}

Qos Watermarks() {
  Qos q;
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 1);
  return q;
}

Qos Ros2SensorData() {
  Qos q;
  dds_qset_reliability(q.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, 5);
  SetXcdr1(q);
  return q;
}

Qos Ros2Reliable(int32_t depth) {
  Qos q;
  dds_qset_reliability(q.get(), DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, depth);
  SetXcdr1(q);
  return q;
}

std::string ClientPartition(const std::string& client_id) { return "socnav.rr." + client_id; }

}  // namespace qos
}  // namespace socnav::common::dds
