#pragma once
// The sample_reply target's input: a SampleReply as the replay client receives it
// (sample_reply_fuzz.cc reads it, make_corpus.cc writes valid ones), and the client it is
// checked for. Layout, in reading order: up to 3 transitions, each up to kReplyFrames + 2
// frames (a scan: a bool for kReplyBeams ranges, else a length in [0, 12]; its uint16 ranges;
// 3 pose floats), then obs and next velocity and goal, action, reward (floats: a bool for
// [-2, 2], else any float), terminal, truncated, policy version and key; then up to 2 imagined
// items (bytes as a random-length string of at most twice the encoded size, model and policy
// versions); then the error (a random-length string of at most 16) and the env insert count.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <string>
#include <vector>

#include "common/dds/sequence.h"
#include "common/dds/wire_types.h"
#include "idl/config.pb.h"
#include "replay/imagined_codec.h"
#include "replay/sample_batch.h"
#include "tests/fuzz/fdp_io.h"

namespace socnav::fuzz {

inline constexpr uint32_t kReplyBeams = 8;
inline constexpr uint32_t kReplyFrames = 2;
inline constexpr replay::StackShape kReplyShape{kReplyFrames, 16, 16};

// The client's config: a small laser and map.
struct ReplyClient {
  config::Config cfg;
  replay::SampleLimits limits;
  ReplyClient() {
    cfg.mutable_laser()->set_beams(kReplyBeams);
    cfg.mutable_map()->set_frames(kReplyFrames);
    cfg.mutable_map()->set_rows(16);
    cfg.mutable_map()->set_cols(16);
    limits.beams = kReplyBeams;
    limits.frames = kReplyFrames;
    limits.shape = kReplyShape;
  }
};

// The reply's fields, owning their storage.
struct ReplyInput {
  struct Frame {
    std::vector<uint16_t> scan_mm;
    float pose[3]{};
  };
  struct Transition {
    std::vector<Frame> frames;
    float obs_velocity[2]{};
    float obs_goal[2]{};
    float next_velocity[2]{};
    float next_goal[2]{};
    float action[2]{};
    float reward = 0.0f;
    bool terminal = false;
    bool truncated = false;
    uint64_t policy_version = 0;
    uint64_t key = 0;
  };
  struct Imagined {
    std::string data;
    uint64_t model_version = 0;
    uint64_t policy_version = 0;
  };
  std::vector<Transition> items;
  std::vector<Imagined> imagined;
  std::string error;
  uint64_t env_inserts = 0;
};

template <class IO, std::size_t N>
void VisitValues(IO& io, float (&values)[N]) {
  for (float& v : values) VisitMostlyBoundedFloat(io, v);
}

template <class IO>
void Visit(IO& io, ReplyInput& r) {
  std::size_t items = r.items.size();
  io.Int(items, 0, 3);
  r.items.resize(items);
  for (ReplyInput::Transition& t : r.items) {
    std::size_t frames = t.frames.size();
    io.Int(frames, 0, kReplyFrames + 2);
    t.frames.resize(frames);
    for (ReplyInput::Frame& f : t.frames) {
      bool full = f.scan_mm.size() == kReplyBeams;
      io.Bool(full);
      std::size_t beams = full ? kReplyBeams : f.scan_mm.size();
      if (!full) io.Int(beams, 0, 12);
      f.scan_mm.resize(beams);
      for (uint16_t& mm : f.scan_mm) io.Int(mm);
      VisitValues(io, f.pose);
    }
    VisitValues(io, t.obs_velocity);
    VisitValues(io, t.obs_goal);
    VisitValues(io, t.next_velocity);
    VisitValues(io, t.next_goal);
    VisitValues(io, t.action);
    VisitMostlyBoundedFloat(io, t.reward);
    io.Bool(t.terminal);
    io.Bool(t.truncated);
    io.Int(t.policy_version);
    io.Int(t.key);
  }
  std::size_t imagined = r.imagined.size();
  io.Int(imagined, 0, 2);
  r.imagined.resize(imagined);
  const std::size_t max_bytes = 2 * replay::EncodedImaginedSize(kReplyShape);
  for (ReplyInput::Imagined& m : r.imagined) {
    io.String(m.data, max_bytes);
    io.Int(m.model_version);
    io.Int(m.policy_version);
  }
  io.String(r.error, 16);
  io.Int(r.env_inserts);
}

// The wire reply over `r`'s storage (valid while `r` and this object are unchanged).
class WireReply {
 public:
  explicit WireReply(ReplyInput& r) : frames_(r.items.size()), items_(r.items.size()) {
    namespace dds = socnav::common::dds;
    for (std::size_t i = 0; i < r.items.size(); ++i) {
      ReplyInput::Transition& in = r.items[i];
      frames_[i].resize(in.frames.size());
      for (std::size_t f = 0; f < in.frames.size(); ++f) {
        dds::BorrowSequence(&frames_[i][f].scan_mm, in.frames[f].scan_mm);
        std::copy(std::begin(in.frames[f].pose), std::end(in.frames[f].pose), frames_[i][f].pose);
      }
      wire::SampledTransition& t = items_[i];
      dds::BorrowSequence(&t.frames, frames_[i]);
      std::copy(std::begin(in.obs_velocity), std::end(in.obs_velocity), t.obs_velocity);
      std::copy(std::begin(in.obs_goal), std::end(in.obs_goal), t.obs_goal);
      std::copy(std::begin(in.next_velocity), std::end(in.next_velocity), t.next_velocity);
      std::copy(std::begin(in.next_goal), std::end(in.next_goal), t.next_goal);
      std::copy(std::begin(in.action), std::end(in.action), t.action);
      t.reward = in.reward;
      t.terminal = in.terminal;
      t.truncated = in.truncated;
      t.policy_version = in.policy_version;
      t.key = in.key;
    }
    models_.resize(r.imagined.size());
    for (std::size_t i = 0; i < r.imagined.size(); ++i) {
      dds::BorrowSequence(&models_[i].data, reinterpret_cast<uint8_t*>(r.imagined[i].data.data()),
                          r.imagined[i].data.size());
      models_[i].model_version = r.imagined[i].model_version;
      models_[i].policy_version = r.imagined[i].policy_version;
    }
    dds::BorrowSequence(&reply_.items, items_);
    dds::BorrowSequence(&reply_.imagined, models_);
    reply_.error = r.error.data();
    reply_.env_inserts = r.env_inserts;
  }
  WireReply(const WireReply&) = delete;
  WireReply& operator=(const WireReply&) = delete;

  const wire::SampleReply& reply() const { return reply_; }

 private:
  std::vector<std::vector<wire::ScanFrame>> frames_;
  std::vector<wire::SampledTransition> items_{};
  std::vector<wire::ImaginedTransition> models_{};
  wire::SampleReply reply_{};
};

}  // namespace socnav::fuzz
