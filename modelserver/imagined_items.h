#pragma once
// Imagined transitions (rollout.h) as the replay's "model" table items: one EncodeImagined blob
// per transition with the model and policy versions that made it.

#include <cstdint>
#include <vector>

#include "idl/config.pb.h"
#include "modelserver/rollout.h"
#include "replay/imagined_codec.h"
#include "replay/model_table.h"

namespace socnav::modelserver {

// The stack shape of cfg.map (frames, rows, cols), shared by every item of a run.
replay::StackShape StackShapeOf(const config::Config& cfg);

// One item per row of `t` in row order; throws replay::ImaginedCodecError when `t`'s stacks are
// not of `shape` or a number is not finite.
std::vector<replay::ImaginedItem> ToImaginedItems(const ImaginedTransitions& t,
                                                  const replay::StackShape& shape,
                                                  uint64_t model_version, uint64_t policy_version);

}  // namespace socnav::modelserver
