#pragma once
// DDS Security identities for a test, made by the project's own deploy/security/make-identities.sh.

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "tests/support/scratch_dir.h"

namespace socnav::test_support {

// A fresh identities directory socnav_<scope>_<name>/ids (the script's log beside it); the test
// fails when the script does.
inline std::string MakeIdentities(const std::string& scope, const std::string& name) {
  const std::string dir = FreshDir(scope, name).string();
  const std::string command = std::string("bash ") + SOCNAV_SOURCE_DIR +
                              "/deploy/security/make-identities.sh " + dir + "/ids >" + dir +
                              "/ids.log 2>&1";
  EXPECT_EQ(std::system(command.c_str()), 0) << "see " << dir << "/ids.log";
  return dir + "/ids";
}

}  // namespace socnav::test_support
