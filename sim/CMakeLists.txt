# The crowd simulator, its observation encoders and renderers. One library per job so that a
# process links only what it uses; socnav_sim gathers them all.

add_library(socnav_sim_core STATIC geometry.cc kinematics.cc laser_geometry.cc scan_codec.cc
                                   state_normalization.cc)
target_include_directories(socnav_sim_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_sim_core PUBLIC socnav_idl_proto)

# --- world (Bullet) ---
add_library(socnav_sim_world STATIC crowd_world.cc pedestrian_crowd.cc)
target_link_libraries(socnav_sim_world PUBLIC socnav_sim_core socnav_sim_scenario
                                              socnav_sim_pedestrians PRIVATE socnav_bullet)
# --- end world ---

# --- encoders ---
add_library(socnav_sim_encoders STATIC encoders.cc)
target_link_libraries(socnav_sim_encoders PUBLIC socnav_sim_core)
# --- end encoders ---

# --- pedestrians ---
# ORCA and social-force pedestrian models on Eigen vectors: no Bullet, no config, no DDS.
add_library(socnav_sim_pedestrians STATIC pedestrian_geometry.cc orca_program.cc orca.cc
                                          social_force.cc)
target_include_directories(socnav_sim_pedestrians PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_sim_pedestrians PUBLIC Eigen3::Eigen PRIVATE fmt::fmt)
# --- end pedestrians ---

# --- scenarios, reward, metrics ---
add_library(socnav_sim_scenario STATIC scenario.cc reward.cc metrics.cc)
target_link_libraries(socnav_sim_scenario PUBLIC socnav_sim_core fmt::fmt)
# --- end scenarios, reward, metrics ---

# --- render ---
add_library(socnav_sim_render STATIC render.cc)
target_link_libraries(socnav_sim_render PUBLIC socnav_sim_core PRIVATE ${OpenCV_LIBS})
target_include_directories(socnav_sim_render SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
# --- end render ---

# --- env and CLI ---
add_library(socnav_sim STATIC crowd_env.cc scripted_policy.cc episode_runner.cc)
target_link_libraries(socnav_sim PUBLIC socnav_sim_world socnav_sim_encoders socnav_sim_scenario
                                        socnav_sim_render socnav_common)

add_executable(socnav-sim socnav_sim_main.cc)
target_link_libraries(socnav-sim PRIVATE socnav_sim socnav_build_info CLI11::CLI11)
# --- end env and CLI ---
