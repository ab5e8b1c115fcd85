#pragma once
// The cluster config of multi-process tests: deploy/configs/smoke.textproto (the world) plus
// network, model and schedule sizes small enough that every process of Algorithm 1 runs in seconds
// on two cores under AddressSanitizer.

#include <fstream>
#include <sstream>
#include <string>

namespace socnav::test_support {

// The smoke preset's text followed by the cluster's small settings
// (tests/support/smoke_cluster.textproto).
inline std::string SmokeClusterConfigText(const std::string& source_dir) {
  std::stringstream text;
  for (const char* file :
       {"/deploy/configs/smoke.textproto", "/tests/support/smoke_cluster.textproto"}) {
    std::ifstream in(source_dir + file);
    text << in.rdbuf() << "\n";
  }
  return text.str();
}

}  // namespace socnav::test_support
