#pragma once
// DDS Security identities and weights keys for a test, made by the project's own scripts
// (deploy/security/make-identities.sh, make-weights-keys.sh).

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

// Makes the weights key pairs in dir/keys with deploy/security/make-weights-keys.sh (its log in
// dir/keys.log; the test fails when the script does); returns dir/keys.
inline std::string MakeWeightsKeys(const std::string& dir) {
  const std::string keys = dir + "/keys";
  const std::string command = std::string("bash ") + SOCNAV_SOURCE_DIR +
                              "/deploy/security/make-weights-keys.sh " + keys + " >" + dir +
                              "/keys.log 2>&1";
  EXPECT_EQ(std::system(command.c_str()), 0) << "see " << dir << "/keys.log";
  return keys;
}

// MakeWeightsKeys(dir) as a config overlay naming them as signing.key_directory, to append to a
// config's text: every process that sends or takes weights needs a key.
inline std::string WeightsKeysOverlay(const std::string& dir) {
  return "\n# socnav-overlay: the test's weights keys\nsigning { key_directory: \"" +
         MakeWeightsKeys(dir) + "\" }\n";
}

}  // namespace socnav::test_support
