# GoogleTest suites. socnav_add_test(NAME src... LIBS lib...) builds one executable per area and
# registers its tests with ctest; each test runs from the build folder with the source tree in
# SOCNAV_SOURCE_DIR (for presets and fixtures).
include(GoogleTest)

function(socnav_add_test name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE SOCNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

socnav_add_test(socnav_test_config common/config_loader_test.cc LIBS socnav_common)
socnav_add_test(socnav_test_kinematics sim/kinematics_test.cc LIBS socnav_sim_core)

# --- world (Bullet) ---
# --- end world ---

# --- encoders ---
# --- end encoders ---

# --- scenarios, reward, metrics ---
# --- end scenarios, reward, metrics ---

# --- render ---
socnav_add_test(socnav_test_render sim/render_test.cc LIBS socnav_sim_render ${OpenCV_LIBS})
target_include_directories(socnav_test_render SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
# --- end render ---

# --- env and CLI ---
socnav_add_test(socnav_test_env sim/crowd_env_test.cc sim/socnav_sim_cli_test.cc LIBS socnav_sim)
target_compile_definitions(socnav_test_env PRIVATE SOCNAV_SIM_BIN="$<TARGET_FILE:socnav-sim>")
add_dependencies(socnav_test_env socnav-sim)
# --- end env and CLI ---
