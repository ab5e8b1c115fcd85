# GoogleTest suites. socnav_add_test(NAME src... LIBS lib... [TIMEOUT s]) builds one executable
# per area and registers its tests with ctest (each may take TIMEOUT seconds, 300 by default);
# each test runs from the build folder with the source tree in SOCNAV_SOURCE_DIR (for presets and
# fixtures).
include(GoogleTest)

function(socnav_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "LIBS" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE SOCNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${ARG_TIMEOUT})
endfunction()

socnav_add_test(socnav_test_config common/config_loader_test.cc common/config_field_test.cc
                LIBS socnav_common)
# TensorBoard event files: CRC-32C, TFRecord framing, the writer and the reader.
socnav_add_test(socnav_test_tensorboard common/tensorboard_test.cc LIBS socnav_tensorboard)
socnav_add_test(socnav_test_malloc common/process/malloc_tuning_test.cc LIBS socnav_malloc)
# jemalloc, as the replay links it: compiled from malloc_tuning.cc itself and without the
# sanitizers, whose allocator and jemalloc cannot both be the malloc (so also in debug-asan).
if(JEMALLOC_LIBRARY)
  add_executable(socnav_test_jemalloc common/process/jemalloc_test.cc
                                      ${PROJECT_SOURCE_DIR}/common/process/malloc_tuning.cc)
  target_include_directories(socnav_test_jemalloc PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_options(socnav_test_jemalloc PRIVATE -fno-sanitize=all)
  target_link_options(socnav_test_jemalloc PRIVATE -fno-sanitize=all)
  target_link_libraries(socnav_test_jemalloc PRIVATE ${JEMALLOC_LIBRARY} ${CMAKE_DL_LIBS}
                                                     GTest::gtest_main)
  gtest_discover_tests(socnav_test_jemalloc DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)
endif()
socnav_add_test(socnav_test_realtime common/process/realtime_test.cc LIBS socnav_realtime)
socnav_add_test(socnav_test_kinematics sim/kinematics_test.cc sim/scan_codec_test.cc
                LIBS socnav_sim_core)

# --- world (Bullet) ---
socnav_add_test(socnav_test_crowd_world sim/crowd_world_test.cc sim/pedestrian_world_test.cc
                LIBS socnav_sim_world)
# --- end world ---

# --- encoders ---
socnav_add_test(socnav_test_encoders sim/encoders_test.cc LIBS socnav_sim_encoders)
# --- end encoders ---

# --- pedestrians ---
socnav_add_test(socnav_test_pedestrians sim/orca_test.cc sim/social_force_test.cc
                LIBS socnav_sim_pedestrians TIMEOUT 60)
# --- end pedestrians ---

# --- scenarios, reward, metrics ---
socnav_add_test(socnav_test_scenario sim/scenario_test.cc sim/reward_test.cc sim/metrics_test.cc
                LIBS socnav_sim_scenario)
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

if(Torch_FOUND)
# --- tensor bundles ---
socnav_add_test(socnav_test_bundle common/weights/tensor_bundle_test.cc LIBS socnav_bundle)
# --- end tensor bundles ---

# --- sparse first layer ---
socnav_add_test(socnav_test_sparse_conv common/nn/sparse_conv3d_test.cc LIBS socnav_sparse_conv)
# --- end sparse first layer ---

# --- policy networks and td3 ---
socnav_add_test(socnav_test_td3 common/nn/policy_net_test.cc learner/td3_test.cc
                learner/flat_parameters_test.cc LIBS socnav_td3)
# --- end policy networks and td3 ---

# --- world model ---
socnav_add_test(socnav_test_world_model modelserver/world_model_test.cc
                modelserver/ensemble_rollout_test.cc LIBS socnav_world_model socnav_sim)
# --- end world model ---
endif()

# --- dds wrappers ---
socnav_add_test(socnav_test_dds dds/dds_test.cc dds/security_test.cc LIBS socnav_dds)
# --- end dds wrappers ---

# --- replay library ---
socnav_add_test(socnav_test_replay replay/episode_store_test.cc replay/rate_limiter_test.cc
                replay/rebuild_stacks_test.cc replay/replay_service_test.cc
                replay/sample_batch_test.cc
                replay/selectors/selector_test.cc replay/segment_log_test.cc
                replay/log_codec_test.cc replay/table_test.cc replay/table_memory_test.cc
                replay/fifo_bytes_test.cc
                LIBS socnav_replay socnav_sim)
# --- end replay library ---

# --- actor ---
if(Torch_FOUND)
socnav_add_test(socnav_test_actor actors/actor_loop_test.cc actors/dds_actor_test.cc
                actors/resend_buffer_test.cc
                LIBS socnav_actor)
endif()
# --- end actor ---

# --- replay process ---
socnav_add_test(socnav_test_replay_dds replay/dds_replay_server_test.cc LIBS socnav_replay_dds)
socnav_add_test(socnav_test_replay_process replay/socnav_replay_process_test.cc
                LIBS socnav_replay_dds)
target_compile_definitions(socnav_test_replay_process
                           PRIVATE SOCNAV_REPLAY_BIN="$<TARGET_FILE:socnav-replay>")
add_dependencies(socnav_test_replay_process socnav-replay)
# --- end replay process ---

# --- replay client ---
socnav_add_test(socnav_test_replay_imagined replay/imagined_codec_test.cc
                replay/reorder_buffer_test.cc replay/ingest_queue_test.cc LIBS socnav_replay)
socnav_add_test(socnav_test_replay_client replay/replay_client_test.cc
                LIBS socnav_replay_client socnav_replay_dds)
# --- end replay client ---

# --- process support ---
socnav_add_test(socnav_test_process common/process_main_test.cc LIBS socnav_process socnav_common)
# Provenance: the commit and build every binary reports (--version of a tool, a process, the sim).
socnav_add_test(socnav_test_build_info common/build_info_test.cc LIBS socnav_build_info)
target_compile_definitions(socnav_test_build_info
                           PRIVATE SOCNAV_CONFIG_BIN="$<TARGET_FILE:socnav-config>"
                                   SOCNAV_REPLAY_BIN="$<TARGET_FILE:socnav-replay>"
                                   SOCNAV_SIM_BIN="$<TARGET_FILE:socnav-sim>")
add_dependencies(socnav_test_build_info socnav-config socnav-replay socnav-sim)
# --- end process support ---

# --- monitor ---
socnav_add_test(socnav_test_monitor monitor/monitor_test.cc LIBS socnav_monitor)
# --- end monitor ---

# --- modelserver process ---
if(Torch_FOUND)
socnav_add_test(socnav_test_modelserver modelserver/model_server_core_test.cc
                LIBS socnav_modelserver)
socnav_add_test(socnav_test_modelserver_process modelserver/socnav_modelserver_process_test.cc
                LIBS socnav_weights socnav_dds)
target_compile_definitions(socnav_test_modelserver_process
                           PRIVATE SOCNAV_MODELSERVER_BIN="$<TARGET_FILE:socnav-modelserver>"
                                   SOCNAV_REPLAY_BIN="$<TARGET_FILE:socnav-replay>")
add_dependencies(socnav_test_modelserver_process socnav-modelserver socnav-replay)
socnav_add_test(socnav_test_prediction modelserver/prediction_study_test.cc
                LIBS socnav_prediction_study socnav_sim)
target_compile_definitions(socnav_test_prediction
                           PRIVATE SOCNAV_PREDICT_BIN="$<TARGET_FILE:socnav-predict>")
add_dependencies(socnav_test_prediction socnav-predict)
endif()
# --- end modelserver process ---

# --- policy weights ---
if(Torch_FOUND)
find_package(ZLIB REQUIRED)
socnav_add_test(socnav_test_weights common/weights/policy_weights_test.cc LIBS socnav_weights ZLIB::ZLIB)
endif()
# --- end policy weights ---

# --- robot ---
if(Torch_FOUND)
socnav_add_test(socnav_test_robot actors/robot_test.cc LIBS socnav_robot ZLIB::ZLIB)
target_compile_definitions(socnav_test_robot PRIVATE SOCNAV_ROBOT_BIN="$<TARGET_FILE:socnav-robot>")
add_dependencies(socnav_test_robot socnav-robot)
# The ROS 2 driver: its DDS-free parts, the driver on loopback sharing the test's domain (194,
# 195), and socnav-robot --driver ROS2 against a stand-in ROS 2 robot (196, ROS 2 domain 197).
socnav_add_test(socnav_test_ros2 actors/ros2_scan_test.cc actors/ros2_robot_state_test.cc
                actors/ros2_driver_test.cc LIBS socnav_robot_ros2 socnav_weights ZLIB::ZLIB)
target_compile_definitions(socnav_test_ros2 PRIVATE SOCNAV_ROBOT_BIN="$<TARGET_FILE:socnav-robot>")
add_dependencies(socnav_test_ros2 socnav-robot)
endif()
# --- end robot ---

# --- learner process ---
if(Torch_FOUND)
socnav_add_test(socnav_test_learner learner/batch_assembly_test.cc learner/baseline_batches_test.cc
                learner/checkpoint_test.cc learner/checkpoint_eval_test.cc
                learner/evaluation_test.cc learner/mixed_sampler_test.cc
                learner/paper_report_test.cc learner/tensorboard_sink_test.cc
                LIBS socnav_learner_dds socnav_paper_report socnav_actor socnav_tensorboard
                     ${OpenCV_LIBS})
target_include_directories(socnav_test_learner SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
socnav_add_test(socnav_test_learner_process learner/socnav_learner_process_test.cc
                learner/socnav_eval_process_test.cc LIBS socnav_learner)
target_compile_definitions(socnav_test_learner_process
                           PRIVATE SOCNAV_LEARNER_BIN="$<TARGET_FILE:socnav-learner>"
                                   SOCNAV_REPLAY_BIN="$<TARGET_FILE:socnav-replay>"
                                   SOCNAV_EVAL_BIN="$<TARGET_FILE:socnav-eval>")
add_dependencies(socnav_test_learner_process socnav-learner socnav-replay socnav-eval)
endif()
# --- end learner process ---

# --- integration ---
# Multi-process tests over the built binaries (domains 60-79): deploy/launch.sh (and a cluster
# that loses each process), actors
# streaming into a replay whose log is then checked offline, and the paper harness
# (bench/paper/run_all.sh).
if(Torch_FOUND)
find_package(ZLIB REQUIRED)
socnav_add_test(socnav_test_launch integration/launch_test.cc LIBS socnav_common)
target_include_directories(socnav_test_launch PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(socnav_test_launch PRIVATE SOCNAV_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(socnav_test_launch socnav-replay socnav-actor socnav-monitor)
# The whole cluster under launch.sh loses each process to SIGKILL in turn (domain 69).
socnav_add_test(socnav_test_survive_kills integration/survive_kills_test.cc
                LIBS socnav_replay ZLIB::ZLIB TIMEOUT 480)
target_include_directories(socnav_test_survive_kills PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(socnav_test_survive_kills
                           PRIVATE SOCNAV_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(socnav_test_survive_kills socnav-replay socnav-actor socnav-monitor
                 socnav-learner socnav-modelserver socnav-robot)
socnav_add_test(socnav_test_actor_replay integration/actor_replay_test.cc
                LIBS socnav_replay socnav_sim ZLIB::ZLIB)
target_compile_definitions(socnav_test_actor_replay
                           PRIVATE SOCNAV_REPLAY_BIN="$<TARGET_FILE:socnav-replay>"
                                   SOCNAV_ACTOR_BIN="$<TARGET_FILE:socnav-actor>")
add_dependencies(socnav_test_actor_replay socnav-replay socnav-actor)
# Seven whole trainings one after the other (Ours w/o-20 makes 800 updates; one seed is stopped and
# continued): about 150 s under ASan on 2 cores, more on a loaded machine.
socnav_add_test(socnav_test_paper_harness integration/paper_harness_test.cc LIBS socnav_common
                TIMEOUT 600)
target_include_directories(socnav_test_paper_harness PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(socnav_test_paper_harness PRIVATE SOCNAV_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(socnav_test_paper_harness socnav-replay socnav-actor socnav-monitor socnav-learner
                 socnav-modelserver socnav-eval socnav-paper-report socnav-predict
                 socnav-config)
endif()
# --- end integration ---

# --- cluster e2e ---
# Every process of Algorithm 1 on loopback (domain 80) with the smoke world and small networks.
if(Torch_FOUND)
socnav_add_test(socnav_test_cluster_e2e e2e/cluster_e2e_test.cc LIBS socnav_replay_client)
target_compile_definitions(socnav_test_cluster_e2e
                           PRIVATE SOCNAV_REPLAY_BIN="$<TARGET_FILE:socnav-replay>"
                                   SOCNAV_ACTOR_BIN="$<TARGET_FILE:socnav-actor>"
                                   SOCNAV_MODELSERVER_BIN="$<TARGET_FILE:socnav-modelserver>"
                                   SOCNAV_LEARNER_BIN="$<TARGET_FILE:socnav-learner>"
                                   SOCNAV_ROBOT_BIN="$<TARGET_FILE:socnav-robot>"
                                   SOCNAV_EVAL_BIN="$<TARGET_FILE:socnav-eval>")
add_dependencies(socnav_test_cluster_e2e socnav-replay socnav-actor socnav-modelserver
                 socnav-learner socnav-robot socnav-eval)
endif()
# --- end cluster e2e ---

# --- strict schedule ---
# mbpo.schedule STRICT holds G updates per stored env step across processes (domains 83, 84).
if(Torch_FOUND)
socnav_add_test(socnav_test_strict_schedule e2e/strict_schedule_test.cc LIBS socnav_dds)
target_compile_definitions(socnav_test_strict_schedule
                           PRIVATE SOCNAV_REPLAY_BIN="$<TARGET_FILE:socnav-replay>"
                                   SOCNAV_ACTOR_BIN="$<TARGET_FILE:socnav-actor>"
                                   SOCNAV_MODELSERVER_BIN="$<TARGET_FILE:socnav-modelserver>"
                                   SOCNAV_LEARNER_BIN="$<TARGET_FILE:socnav-learner>")
add_dependencies(socnav_test_strict_schedule socnav-replay socnav-actor socnav-modelserver
                 socnav-learner)
endif()
# --- end strict schedule ---

# --- methods e2e ---
# The paper's five methods each train end to end and their checkpoints load in socnav-eval
# (domains 85-89).
if(Torch_FOUND)
socnav_add_test(socnav_test_methods e2e/methods_e2e_test.cc LIBS socnav_dds)
target_compile_definitions(socnav_test_methods
                           PRIVATE SOCNAV_REPLAY_BIN="$<TARGET_FILE:socnav-replay>"
                                   SOCNAV_ACTOR_BIN="$<TARGET_FILE:socnav-actor>"
                                   SOCNAV_MODELSERVER_BIN="$<TARGET_FILE:socnav-modelserver>"
                                   SOCNAV_LEARNER_BIN="$<TARGET_FILE:socnav-learner>"
                                   SOCNAV_EVAL_BIN="$<TARGET_FILE:socnav-eval>")
add_dependencies(socnav_test_methods socnav-replay socnav-actor socnav-modelserver socnav-learner
                 socnav-eval)
endif()
# --- end methods e2e ---

# --- slurm ---
# The smoke cluster as one Slurm job (deploy/slurm/socnav.sbatch) under a munged, slurmctld and
# slurmd the test starts on loopback (domain 90); and as one job over two slurmd, each in its own
# network-namespace host on 10.207.0.0/24 (tests/support/netns_hosts.sh), domain 207: the
# services and actor-0 on one node, actor-1 on the other. Both use tests/slurm/slurm_lib.sh.
# Needs Debian's slurm-wlm and munge, which deploy/setup.sh installs. Both tests are always
# registered: without those tools (looked for at configure time) each is a stand-in that says so
# and exits 77, so the run lists them as skipped (deploy/test.sh counts skips; under SOCNAV_CI=1 a
# skip fails CI) instead of leaving them out unseen. Exit 77 from the scripts (not root: slurmd
# runs jobs as their user; no namespaces) shows as skipped too.
if(Torch_FOUND)
find_program(SLURMCTLD slurmctld PATHS /usr/sbin)
find_program(SLURMD slurmd PATHS /usr/sbin)
find_program(MUNGED munged PATHS /usr/sbin)
find_program(SBATCH sbatch)
set(slurm_missing "no slurmctld, slurmd, munged or sbatch when this build was configured "
                  "(apt-get install slurm-wlm munge, as deploy/setup.sh does)")
string(CONCAT slurm_missing ${slurm_missing})
# socnav_add_slurm_test(NAME SCRIPT): tests/slurm/SCRIPT BUILD_DIR SOURCE_DIR, or the stand-in.
function(socnav_add_slurm_test name script)
  if(SLURMCTLD AND SLURMD AND MUNGED AND SBATCH)
    add_test(NAME ${name}
             COMMAND bash ${PROJECT_SOURCE_DIR}/tests/slurm/${script} ${CMAKE_BINARY_DIR}
                     ${PROJECT_SOURCE_DIR})
  else()
    add_test(NAME ${name} COMMAND sh -c "echo '${name}: SKIPPED: ${slurm_missing}'; exit 77")
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
endfunction()
socnav_add_slurm_test(Slurm.SmokeClusterRunsAsOneJob slurm_job_test.sh)
socnav_add_slurm_test(Slurm.SmokeClusterSpansTwoNodes slurm_two_nodes_test.sh)
if(NOT (SLURMCTLD AND SLURMD AND MUNGED AND SBATCH))
  message(STATUS "Slurm.SmokeClusterRunsAsOneJob and Slurm.SmokeClusterSpansTwoNodes skip "
                 "(exit 77): ${slurm_missing}")
endif()
endif()
# --- end slurm ---

# --- multihost ---
# The multi-host DDS path (dds.peers, dds.interface) across three network-namespace hosts on
# 10.193.0.0/24 (tests/support/netns_hosts.sh), domain 193: the replay and the learner on one
# host, an actor on each of the two others. Exit 77 (no namespaces: not root) shows as skipped.
if(Torch_FOUND)
  add_test(NAME MultiHost.ActorsOnTwoHostsReachTheReplayAndWeightsReachThem
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/multihost/multihost_test.sh
                   ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties(MultiHost.ActorsOnTwoHostsReachTheReplayAndWeightsReachThem
                       PROPERTIES TIMEOUT 240 SKIP_RETURN_CODE 77)
endif()
# --- end multihost ---
# Include layering (docs/ARCHITECTURE.md's layers block): the checker on this tree, and its own test.
add_test(NAME Layering.SourceTreeFollowsTheRules
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layering.sh ${PROJECT_SOURCE_DIR})
add_test(NAME Layering.CheckerReportsPlantedViolations
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layering_test.sh
                 ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_layering.sh)

# Lock annotations (common/thread_annotations.h) checked by clang's -Wthread-safety on every file
# that uses them, with this build's include flags; and a planted violation that must be reported.
add_test(NAME ThreadSafety.AnnotatedLocksAreHeld
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/thread_safety/check_thread_safety.sh
                 ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
add_test(NAME ThreadSafety.CheckerReportsAPlantedViolation
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/thread_safety/check_thread_safety.sh
                 --expect-violation ${CMAKE_CURRENT_SOURCE_DIR}/thread_safety/violation.cc
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(ThreadSafety.AnnotatedLocksAreHeld PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
set_tests_properties(ThreadSafety.CheckerReportsAPlantedViolation PROPERTIES SKIP_RETURN_CODE 77)

# --- docs ---
# The user's docs (tests/docs/, no build needed for the first two): every section README.md had
# when its text moved into docs/ is still a heading of README.md or docs/*.md; every relative link
# of those files resolves; and every shell block in them either runs here, on this build
# (```sh runnable), or names the ctest tests that cover it (a not-run comment).
add_test(NAME Docs.ReadmeHeadingsLiveOn
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_headings.sh ${PROJECT_SOURCE_DIR})
add_test(NAME Docs.RelativeLinksResolve
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_links.sh ${PROJECT_SOURCE_DIR})
if(Torch_FOUND)
  # The runnable blocks call socnav-config, socnav-sim, socnav-eval and deploy/launch.sh --dry-run.
  add_test(NAME Docs.CommandsRun
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/docs/run_doc_commands.sh ${CMAKE_BINARY_DIR}
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(Docs.CommandsRun PROPERTIES TIMEOUT 180)
endif()
# --- end docs ---
