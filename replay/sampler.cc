#include "replay/sampler.h"

#include "replay/fifo_sampler.h"
#include "replay/uniform_sampler.h"

namespace socnav::replay {

std::unique_ptr<Sampler> MakeSampler(SamplerKind kind) {
  if (kind == SamplerKind::kFifo) return std::make_unique<FifoSampler>();
  return std::make_unique<UniformSampler>();
}

}  // namespace socnav::replay
