#pragma once
// The step batches a replay's segment log holds, read offline (the replay stopped or killed).

#include <string>
#include <string_view>
#include <vector>

#include "replay/log_codec.h"
#include "replay/segment_log.h"

namespace socnav::test_support {

// Every step batch in the segment log in `directory`, in log order; `report` gets what
// recovery found (corrupt records, a torn tail).
inline std::vector<replay::StepBatch> ReadStoredBatches(const std::string& directory,
                                                        replay::RecoveryReport* report) {
  std::vector<replay::StepBatch> batches;
  replay::SegmentLogOptions options;
  options.directory = directory;
  options.fsync = false;
  replay::SegmentLog::Open(
      options,
      [&](const replay::LogPosition&, std::string_view payload) {
        if (replay::PeekPayloadKind(payload) == replay::PayloadKind::kStepBatch) {
          batches.push_back(replay::DecodeStepBatch(payload));
        }
      },
      report);
  return batches;
}

}  // namespace socnav::test_support
