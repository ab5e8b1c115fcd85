#include "replay/sample_wire.h"

#include <algorithm>
#include <array>
#include <utility>

namespace socnav::replay {
namespace {

template <std::size_t N>
void CopyTo(const std::array<float, N>& in, float (&out)[N]) {
  std::copy(in.begin(), in.end(), out);
}

template <std::size_t N>
std::array<float, N> FromArray(const float (&in)[N]) {
  std::array<float, N> out{};
  std::copy(in, in + N, out.begin());
  return out;
}

}  // namespace

void BorrowToWire(const TransitionSample& sample, std::vector<wire::ScanFrame>* frames,
                  wire::SampledTransition* out) {
  frames->resize(sample.frames.size());
  for (std::size_t i = 0; i < sample.frames.size(); ++i) {
    const SampleFrame& in = sample.frames[i];
    wire::ScanFrame& f = (*frames)[i];
    common::dds::BorrowSequence(&f.scan_mm, const_cast<uint16_t*>(in.scan_mm.data()),
                                in.scan_mm.size());
    CopyTo(in.pose, f.pose);
  }
  common::dds::BorrowSequence(&out->frames, frames->data(), frames->size());
  CopyTo(sample.obs_velocity, out->obs_velocity);
  CopyTo(sample.obs_goal, out->obs_goal);
  CopyTo(sample.next_velocity, out->next_velocity);
  CopyTo(sample.next_goal, out->next_goal);
  CopyTo(sample.action, out->action);
  out->reward = sample.reward;
  out->terminal = sample.terminal;
  out->truncated = sample.truncated;
  out->policy_version = sample.policy_version;
  out->key = sample.key;
}

TransitionSample FromWire(const wire::SampledTransition& in) {
  TransitionSample s;
  s.frames.resize(in.frames._length);
  for (uint32_t i = 0; i < in.frames._length; ++i) {
    const wire::ScanFrame& f = in.frames._buffer[i];
    s.frames[i].scan_mm.assign(f.scan_mm._buffer, f.scan_mm._buffer + f.scan_mm._length);
    s.frames[i].pose = FromArray(f.pose);
  }
  s.obs_velocity = FromArray(in.obs_velocity);
  s.obs_goal = FromArray(in.obs_goal);
  s.next_velocity = FromArray(in.next_velocity);
  s.next_goal = FromArray(in.next_goal);
  s.action = FromArray(in.action);
  s.reward = in.reward;
  s.terminal = in.terminal;
  s.truncated = in.truncated;
  s.policy_version = in.policy_version;
  s.key = in.key;
  return s;
}

SampleBatch SampleBatchFromWire(const wire::SampleReply& in, std::string table) {
  SampleBatch out;
  out.correlation_id = in.header.correlation_id;
  out.table = std::move(table);
  out.transitions.reserve(in.items._length);
  for (uint32_t i = 0; i < in.items._length; ++i) {
    out.transitions.push_back(FromWire(in.items._buffer[i]));
  }
  out.imagined.reserve(in.imagined._length);
  for (uint32_t i = 0; i < in.imagined._length; ++i) {
    const wire::ImaginedTransition& m = in.imagined._buffer[i];
    out.imagined.push_back(
        ImaginedItem{std::string(reinterpret_cast<const char*>(m.data._buffer), m.data._length),
                     m.model_version, m.policy_version});
  }
  out.error = in.error ? in.error : "";
  out.env_inserts = in.env_inserts;
  return out;
}

}  // namespace socnav::replay
