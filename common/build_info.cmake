# Writes OUT (common/build_info_values.h in the build folder) with the source's git commit, run at
# every build (common/CMakeLists.txt) so that the commit is the one built, not the one configured;
# the file is rewritten only when a value changed, so an unchanged commit relinks nothing.
# Inputs: SOURCE_DIR, OUT, VERSION, PRESET.
execute_process(COMMAND git -C "${SOURCE_DIR}" rev-parse --short=12 HEAD
                OUTPUT_VARIABLE commit OUTPUT_STRIP_TRAILING_WHITESPACE
                RESULT_VARIABLE no_git ERROR_QUIET)
if(no_git)
  set(commit "unknown")
else()
  execute_process(COMMAND git -C "${SOURCE_DIR}" diff --quiet HEAD --
                  RESULT_VARIABLE dirty ERROR_QUIET)
  if(dirty)
    string(APPEND commit "-dirty")
  endif()
endif()
set(text "#pragma once
// Written by common/build_info.cmake at build time; do not edit.
namespace socnav::common::build_values {
inline constexpr char kCommit[] = \"${commit}\";
inline constexpr char kPreset[] = \"${PRESET}\";
inline constexpr char kVersion[] = \"${VERSION}\";
}  // namespace socnav::common::build_values
")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()
