#include "learner/batch_split.h"

#include <algorithm>
#include <cmath>

namespace socnav::learner {

MixCounts SplitBatch(double real_ratio, uint32_t batch_size, bool model_ready) {
  if (!model_ready) return {batch_size, 0};
  const double clamped = std::clamp(real_ratio, 0.0, 1.0);
  const auto real = static_cast<uint32_t>(std::lround(clamped * batch_size));
  return {real, batch_size - real};
}

}  // namespace socnav::learner
