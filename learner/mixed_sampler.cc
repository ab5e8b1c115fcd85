#include "learner/mixed_sampler.h"

#include <algorithm>
#include <thread>
#include <utility>

#include "common/names.h"
#include "learner/batch_split.h"

namespace socnav::learner {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// Moves the first `n` items of `pool` to `out`.
template <typename T>
void Take(std::deque<T>* pool, std::size_t n, std::vector<T>* out) {
  for (std::size_t i = 0; i < n; ++i) {
    out->push_back(std::move(pool->front()));
    pool->pop_front();
  }
}

}  // namespace

MixedSampler::MixedSampler(const config::Config& cfg, ReplySource source,
                           MixedSamplerOptions options)
    : batch_size_(cfg.td3().batch_size()),
      real_ratio_(cfg.mbpo().real_ratio()),
      shape_{cfg.map().frames(), cfg.map().rows(), cfg.map().cols()},
      source_(std::move(source)),
      options_(options) {}

uint32_t MixedSampler::env_request_size() const {
  const uint32_t real = SplitBatch(real_ratio_, batch_size_, true).real;
  return real > 0 ? real : batch_size_;
}

uint32_t MixedSampler::model_request_size() const {
  return SplitBatch(real_ratio_, batch_size_, true).imagined;
}

bool MixedSampler::FillImagined(std::size_t n, MixedDraw* draw) {
  while (imagined_pool_.size() < n) {
    const Clock::time_point start = Clock::now();
    std::optional<replay::SampleBatch> reply = source_(common::kModelTable, options_.model_timeout);
    draw->wait_ms += MsSince(start);
    if (!reply || !reply->error.empty()) return false;
    draw->env_inserts = std::max(draw->env_inserts, reply->env_inserts);
    if (reply->imagined.empty()) return false;
    for (const replay::ImaginedItem& item : reply->imagined) {
      try {
        imagined_pool_.push_back(replay::DecodeImagined(shape_, item.data));
      } catch (const replay::ImaginedCodecError&) {
        ++counters_.imagined_dropped;
      }
    }
  }
  return true;
}

std::optional<MixedDraw> MixedSampler::Draw(const std::function<bool()>& stop) {
  MixedDraw draw;
  MixCounts counts = SplitBatch(real_ratio_, batch_size_, true);
  while (counts.imagined > 0 && !FillImagined(counts.imagined, &draw)) {
    if (!options_.wait_for_model) {
      ++counters_.model_unavailable;
      counts = SplitBatch(real_ratio_, batch_size_, false);
      break;
    }
    ++counters_.model_waits;
    if (stop()) return std::nullopt;
    std::this_thread::sleep_for(options_.env_poll);
  }
  while (real_pool_.size() < counts.real) {
    if (stop()) return std::nullopt;
    const Clock::time_point start = Clock::now();
    std::optional<replay::SampleBatch> reply = source_(common::kEnvTable, options_.env_poll);
    if (reply && !reply->error.empty()) {
      ++counters_.env_errors;
      std::this_thread::sleep_for(options_.env_poll);
    }
    draw.wait_ms += MsSince(start);
    if (!reply || !reply->error.empty()) continue;
    draw.env_inserts = std::max(draw.env_inserts, reply->env_inserts);
    for (replay::TransitionSample& s : reply->transitions) real_pool_.push_back(std::move(s));
  }
  Take(&imagined_pool_, counts.imagined, &draw.imagined);
  Take(&real_pool_, counts.real, &draw.real);
  counters_.real_used += draw.real.size();
  counters_.imagined_used += draw.imagined.size();
  return draw;
}

}  // namespace socnav::learner
