#include "common/dds/wire_codec.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "common/dds/sequence.h"

namespace socnav::common::dds {
namespace {

// Writes `in` as step `step` of a column of width N.
template <std::size_t N>
void Put(const std::array<float, N>& in, std::size_t step, std::vector<float>* out) {
  std::copy(in.begin(), in.end(), out->begin() + N * step);
}

template <std::size_t N>
void CopyFrom(const float* in, std::array<float, N>* out) {
  std::copy(in, in + N, out->begin());
}

// A column and how many elements it holds per step.
struct Column {
  const char* name;
  uint32_t length;
  uint32_t width;
};

// The first column whose length is not steps x width, as a "column_length" reason.
std::optional<std::string> ColumnError(const wire::TransitionBatch& b) {
  const uint32_t n = StepCount(b);
  const Column columns[] = {
      {"world", b.world._length, 1},
      {"agent", b.agent._length, 1},
      {"episode", b.episode._length, 1},
      {"pose", b.pose._length, 3},
      {"velocity", b.velocity._length, 2},
      {"goal_local", b.goal_local._length, 2},
      {"action", b.action._length, 2},
      {"reward", b.reward._length, 1},
      {"terminal", b.terminal._length, 1},
      {"truncated", b.truncated._length, 1},
      {"policy_version", b.policy_version._length, 1},
  };
  for (const Column& c : columns) {
    if (uint64_t{c.length} != uint64_t{n} * c.width) {
      return fmt::format("column_length: {} has {} elements, expected {} ({} steps x {})", c.name,
                         c.length, uint64_t{n} * c.width, n, c.width);
    }
  }
  return std::nullopt;
}

// The first non-finite element of `column` (width per step), as a "non_finite" reason.
std::optional<std::string> NonFinite(const char* name, const dds_sequence_float& column,
                                     uint32_t width) {
  for (uint32_t i = 0; i < column._length; ++i) {
    if (!std::isfinite(column._buffer[i])) {
      return fmt::format("non_finite: {} (step {})", name, i / width);
    }
  }
  return std::nullopt;
}

}  // namespace

const wire::TransitionBatch& BatchEncoder::Encode(uint32_t actor, uint64_t sequence_number,
                                                  const std::vector<common::StepRecord>& steps) {
  // Columns are resized (a no-op for a batch as long as the last) and written by index, and
  // scans copied whole: about half the cost of appending element by element.
  const std::size_t n = steps.size();
  std::size_t ranges = 0;
  for (const common::StepRecord& s : steps) ranges += s.scan_mm.size();
  for (auto* v : {&world_, &agent_, &step_}) v->resize(n);
  for (auto* v : {&episode_, &policy_version_}) v->resize(n);
  reward_.resize(n);
  for (auto* v : {&terminal_, &truncated_}) v->resize(n);
  pose_.resize(3 * n);
  for (auto* v : {&velocity_, &goal_local_, &action_}) v->resize(2 * n);
  scan_mm_.resize(ranges);
  uint16_t* scan = scan_mm_.data();
  for (std::size_t i = 0; i < n; ++i) {
    const common::StepRecord& s = steps[i];
    world_[i] = s.world;
    agent_[i] = s.agent;
    episode_[i] = s.episode;
    step_[i] = s.step;
    Put(s.pose, i, &pose_);
    Put(s.velocity, i, &velocity_);
    Put(s.goal_local, i, &goal_local_);
    Put(s.action, i, &action_);
    reward_[i] = s.reward;
    terminal_[i] = s.terminal ? 1 : 0;
    truncated_[i] = s.truncated ? 1 : 0;
    policy_version_[i] = s.policy_version;
    scan = std::copy(s.scan_mm.begin(), s.scan_mm.end(), scan);
  }
  batch_.actor = actor;
  batch_.sequence_number = sequence_number;
  batch_.beams = steps.empty() ? 0 : static_cast<uint32_t>(steps.front().scan_mm.size());
  BorrowSequence(&batch_.world, world_);
  BorrowSequence(&batch_.agent, agent_);
  BorrowSequence(&batch_.episode, episode_);
  BorrowSequence(&batch_.step, step_);
  BorrowSequence(&batch_.pose, pose_);
  BorrowSequence(&batch_.velocity, velocity_);
  BorrowSequence(&batch_.goal_local, goal_local_);
  BorrowSequence(&batch_.action, action_);
  BorrowSequence(&batch_.reward, reward_);
  BorrowSequence(&batch_.terminal, terminal_);
  BorrowSequence(&batch_.truncated, truncated_);
  BorrowSequence(&batch_.policy_version, policy_version_);
  BorrowSequence(&batch_.scan_mm, scan_mm_);
  return batch_;
}

uint32_t StepCount(const wire::TransitionBatch& batch) { return batch.step._length; }

std::function<bool(uint64_t)> PolicyVersionAtMost(uint64_t max) {
  return [max](uint64_t version) { return version <= max; };
}

std::optional<std::string> ValidateBatch(const wire::TransitionBatch& batch,
                                         const StepLimits& limits) {
  if (batch.sequence_number == 0) return std::string("sequence: 0 (numbers start at 1)");
  const uint32_t n = StepCount(batch);
  if (n == 0) return std::string("empty: no steps");
  if (auto reason = ColumnError(batch)) return reason;
  if (batch.beams != limits.beams) {
    return fmt::format("scan_length: {} ranges per scan, expected {} beams", batch.beams,
                       limits.beams);
  }
  if (uint64_t{batch.scan_mm._length} != uint64_t{n} * batch.beams) {
    return fmt::format("scan_total: {} ranges for {} steps of {} beams (expected {})",
                       batch.scan_mm._length, n, batch.beams, uint64_t{n} * batch.beams);
  }
  const std::pair<const char*, const dds_sequence_float*> floats[] = {
      {"reward", &batch.reward},         {"pose", &batch.pose},     {"velocity", &batch.velocity},
      {"goal_local", &batch.goal_local}, {"action", &batch.action},
  };
  for (const auto& [name, column] : floats) {
    if (auto reason = NonFinite(name, *column, column->_length / n)) return reason;
  }
  for (uint32_t i = 0; i < batch.action._length; ++i) {
    const float a = batch.action._buffer[i];
    if (a < -1.0f || a > 1.0f) {
      return fmt::format("action_range: {} outside [-1, 1] (step {})", a, i / 2);
    }
  }
  if (limits.known_policy_version) {
    for (uint32_t i = 0; i < n; ++i) {
      const uint64_t version = batch.policy_version._buffer[i];
      if (!limits.known_policy_version(version)) {
        return fmt::format("policy_version: {} is unknown (step {})", version, i);
      }
    }
  }
  return std::nullopt;
}

std::string ReasonKind(const std::string& reason) { return reason.substr(0, reason.find(':')); }

void DecodeBatch(const wire::TransitionBatch& batch, std::vector<common::StepRecord>* out) {
  if (auto reason = ColumnError(batch)) throw std::invalid_argument("DecodeBatch: " + *reason);
  const uint32_t n = StepCount(batch);
  const uint32_t beams = batch.beams;
  if (uint64_t{batch.scan_mm._length} != uint64_t{n} * beams) {
    throw std::invalid_argument(fmt::format("DecodeBatch: {} ranges for {} steps of {} beams",
                                            batch.scan_mm._length, n, beams));
  }
  out->resize(n);
  for (uint32_t i = 0; i < n; ++i) {
    common::StepRecord& r = (*out)[i];
    r.actor = batch.actor;
    r.world = batch.world._buffer[i];
    r.agent = batch.agent._buffer[i];
    r.episode = batch.episode._buffer[i];
    r.step = batch.step._buffer[i];
    const uint16_t* scan = batch.scan_mm._buffer + std::size_t{i} * beams;
    r.scan_mm.assign(scan, scan + beams);
    CopyFrom(batch.pose._buffer + 3 * i, &r.pose);
    CopyFrom(batch.velocity._buffer + 2 * i, &r.velocity);
    CopyFrom(batch.goal_local._buffer + 2 * i, &r.goal_local);
    CopyFrom(batch.action._buffer + 2 * i, &r.action);
    r.reward = batch.reward._buffer[i];
    r.terminal = batch.terminal._buffer[i];
    r.truncated = batch.truncated._buffer[i];
    r.policy_version = batch.policy_version._buffer[i];
  }
}

}  // namespace socnav::common::dds
