# --- actor ---
# socnav-actor: sim worlds on the shared policy (actor_loop, DDS-free), the LibTorch policy it
# runs, and the DDS adapter (transitions with resend, episode results, stats, weight hot-swap).
if(Torch_FOUND)
find_package(ZLIB REQUIRED)
add_library(socnav_actor STATIC actor_loop.cc torch_policy.cc resend_buffer.cc dds_actor.cc)
target_include_directories(socnav_actor PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_actor PUBLIC socnav_sim socnav_policy socnav_td3 socnav_bundle
                                          socnav_dds spdlog::spdlog PRIVATE ZLIB::ZLIB)
target_precompile_headers(socnav_actor PRIVATE <torch/torch.h>)

add_executable(socnav-actor socnav_actor_main.cc)
target_link_libraries(socnav-actor PRIVATE socnav_actor socnav_process)
endif()
# --- end actor ---

# --- robot ---
# socnav-robot: a fixed-rate control loop over a RobotDriver (sim-backed here) on the newest
# policy; weights come through common/policy_weights (socnav_weights), as for the actor.
if(Torch_FOUND)
target_link_libraries(socnav_actor PUBLIC socnav_weights)

add_library(socnav_robot STATIC robot_sim_driver.cc robot_observation.cc robot_controller.cc
                                robot_node.cc)
target_link_libraries(socnav_robot PUBLIC socnav_actor socnav_weights socnav_sim spdlog::spdlog)

add_executable(socnav-robot socnav_robot_main.cc)
target_link_libraries(socnav-robot PRIVATE socnav_robot socnav_process)
endif()
# --- end robot ---
