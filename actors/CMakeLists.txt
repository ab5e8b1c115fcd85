# --- actor ---
# socnav-actor. socnav_actor_loop (DDS-free): sim worlds on the shared policy, the LibTorch policy
# it runs, and the resend buffer's acknowledgement protocol. socnav_actor: the DDS adapter
# (transitions with resend, episode results, stats, weight hot-swap).
if(Torch_FOUND)
find_package(ZLIB REQUIRED)
add_library(socnav_actor_loop STATIC actor_loop.cc torch_policy.cc resend_buffer.cc)
target_include_directories(socnav_actor_loop PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_actor_loop PUBLIC socnav_sim socnav_policy socnav_bundle
                                               PRIVATE ZLIB::ZLIB)
target_precompile_headers(socnav_actor_loop PRIVATE <torch/torch.h>)

add_library(socnav_actor STATIC dds_actor.cc)
target_link_libraries(socnav_actor PUBLIC socnav_actor_loop socnav_weights socnav_dds
                                          spdlog::spdlog)

add_executable(socnav-actor socnav_actor_main.cc)
target_link_libraries(socnav-actor PRIVATE socnav_actor socnav_process)
endif()
# --- end actor ---

# --- robot ---
# socnav-robot: a fixed-rate control loop over a RobotDriver (sim-backed or ROS 2) on the newest
# policy. socnav_robot_core (DDS-free): drivers' interface, the sim driver, observation,
# controller, and the ROS 2 driver's scan resampling and robot state; socnav_robot: the node,
# whose weights come through common/weights (socnav_weights), as for the actor;
# socnav_robot_ros2: the ROS 2 driver over common/dds.
if(Torch_FOUND)
add_library(socnav_robot_core STATIC robot_sim_driver.cc robot_observation.cc robot_controller.cc
                                     ros2_scan.cc ros2_robot_state.cc)
target_link_libraries(socnav_robot_core PUBLIC socnav_actor_loop socnav_sim
                                        PRIVATE spdlog::spdlog)

add_library(socnav_robot_ros2 STATIC ros2_driver.cc ros2_driver_config.cc)
target_link_libraries(socnav_robot_ros2 PUBLIC socnav_robot_core socnav_dds
                                        PRIVATE spdlog::spdlog fmt::fmt)

add_library(socnav_robot STATIC robot_node.cc)
target_link_libraries(socnav_robot PUBLIC socnav_robot_core socnav_weights spdlog::spdlog
                                    PRIVATE socnav_realtime)

add_executable(socnav-robot socnav_robot_main.cc)
target_link_libraries(socnav-robot PRIVATE socnav_robot socnav_robot_ros2 socnav_process)
endif()
# --- end robot ---
