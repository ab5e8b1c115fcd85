# World transition model ensemble, imagined rollouts and (later) the socnav-modelserver process.
if(Torch_FOUND)
# --- world model ---
add_library(socnav_world_model STATIC ego_motion.cc world_model.cc ensemble.cc rollout.cc
                                      angle_range_lstm.cc)
target_include_directories(socnav_world_model PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_world_model PUBLIC socnav_sim_core socnav_sim_encoders
                                                ${TORCH_LIBRARIES})
target_precompile_headers(socnav_world_model PRIVATE <torch/torch.h>)
# --- end world model ---
endif()
