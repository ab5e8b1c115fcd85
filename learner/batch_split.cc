#include "learner/batch_split.h"

#include "common/schedule.h"

namespace socnav::learner {

MixCounts SplitBatch(double real_ratio, uint32_t batch_size, bool model_ready) {
  if (!model_ready) return {batch_size, 0};
  const uint32_t real = common::RealItemsPerUpdate(real_ratio, batch_size);
  return {real, batch_size - real};
}

}  // namespace socnav::learner
