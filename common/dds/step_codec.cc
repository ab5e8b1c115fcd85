#include "common/dds/step_codec.h"

#include <algorithm>
#include <cmath>

#include "fmt/format.h"

namespace socnav::common::dds {
namespace {

template <std::size_t N>
void CopyArray(const float (&in)[N], std::array<float, N>* out) {
  std::copy(in, in + N, out->begin());
}

template <std::size_t N>
bool AllFinite(const float (&v)[N]) {
  return std::all_of(v, v + N, [](float x) { return std::isfinite(x); });
}

}  // namespace

void BorrowToWire(const replay::StepRecord& in, wire::AgentStep* out) {
  out->actor = in.actor;
  out->world = in.world;
  out->agent = in.agent;
  out->episode = in.episode;
  out->step = in.step;
  const auto beams = static_cast<uint32_t>(in.scan_mm.size());
  out->scan_mm._maximum = beams;
  out->scan_mm._length = beams;
  // dds_write only reads the buffer; the cast drops const for the C struct's field type.
  out->scan_mm._buffer = const_cast<uint16_t*>(in.scan_mm.data());
  out->scan_mm._release = false;
  std::copy(in.pose.begin(), in.pose.end(), out->pose);
  std::copy(in.velocity.begin(), in.velocity.end(), out->velocity);
  std::copy(in.goal_local.begin(), in.goal_local.end(), out->goal_local);
  std::copy(in.action.begin(), in.action.end(), out->action);
  out->reward = in.reward;
  out->terminal = in.terminal;
  out->truncated = in.truncated;
  out->policy_version = in.policy_version;
}

void FromWire(const wire::AgentStep& in, replay::StepRecord* out) {
  out->actor = in.actor;
  out->world = in.world;
  out->agent = in.agent;
  out->episode = in.episode;
  out->step = in.step;
  out->scan_mm.assign(in.scan_mm._buffer, in.scan_mm._buffer + in.scan_mm._length);
  CopyArray(in.pose, &out->pose);
  CopyArray(in.velocity, &out->velocity);
  CopyArray(in.goal_local, &out->goal_local);
  CopyArray(in.action, &out->action);
  out->reward = in.reward;
  out->terminal = in.terminal;
  out->truncated = in.truncated;
  out->policy_version = in.policy_version;
}

const wire::TransitionBatch& BatchEncoder::Encode(uint32_t actor, uint64_t sequence_number,
                                                  const std::vector<replay::StepRecord>& steps) {
  steps_.resize(steps.size());
  for (std::size_t i = 0; i < steps.size(); ++i) BorrowToWire(steps[i], &steps_[i]);
  batch_.actor = actor;
  batch_.sequence_number = sequence_number;
  batch_.steps._maximum = static_cast<uint32_t>(steps_.size());
  batch_.steps._length = static_cast<uint32_t>(steps_.size());
  batch_.steps._buffer = steps_.data();
  batch_.steps._release = false;
  return batch_;
}

std::function<bool(uint64_t)> PolicyVersionAtMost(uint64_t max) {
  return [max](uint64_t version) { return version <= max; };
}

std::optional<std::string> ValidateStep(const wire::AgentStep& step, const StepLimits& limits) {
  if (step.scan_mm._length != limits.beams) {
    return fmt::format("scan_length: {} ranges, expected {} beams", step.scan_mm._length,
                       limits.beams);
  }
  if (!std::isfinite(step.reward)) return std::string("non_finite: reward");
  if (!AllFinite(step.pose)) return std::string("non_finite: pose");
  if (!AllFinite(step.velocity)) return std::string("non_finite: velocity");
  if (!AllFinite(step.goal_local)) return std::string("non_finite: goal_local");
  if (!AllFinite(step.action)) return std::string("non_finite: action");
  for (float a : step.action) {
    if (a < -1.0f || a > 1.0f) return fmt::format("action_range: {} outside [-1, 1]", a);
  }
  if (limits.known_policy_version && !limits.known_policy_version(step.policy_version)) {
    return fmt::format("policy_version: {} is unknown", step.policy_version);
  }
  return std::nullopt;
}

std::optional<std::string> ValidateBatch(const wire::TransitionBatch& batch,
                                         const StepLimits& limits) {
  if (batch.sequence_number == 0) return std::string("sequence: 0 (numbers start at 1)");
  if (batch.steps._length == 0) return std::string("empty: no steps");
  for (uint32_t i = 0; i < batch.steps._length; ++i) {
    const wire::AgentStep& step = batch.steps._buffer[i];
    if (step.actor != batch.actor) {
      return fmt::format("actor_mismatch: step {} of actor {} in a batch of actor {}", i,
                         step.actor, batch.actor);
    }
    if (auto reason = ValidateStep(step, limits)) {
      return fmt::format("{} (step {})", *reason, i);
    }
  }
  return std::nullopt;
}

std::string ReasonKind(const std::string& reason) { return reason.substr(0, reason.find(':')); }

}  // namespace socnav::common::dds
