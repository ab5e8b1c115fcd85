#include "replay/selectors/selector.h"

#include "replay/selectors/fifo_selector.h"
#include "replay/selectors/uniform_selector.h"

namespace socnav::replay::selectors {

std::unique_ptr<Selector> MakeSelector(SelectorKind kind) {
  if (kind == SelectorKind::kFifo) return std::make_unique<FifoSelector>();
  return std::make_unique<UniformSelector>();
}

}  // namespace socnav::replay::selectors
