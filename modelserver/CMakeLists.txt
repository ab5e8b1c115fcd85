# World transition model ensemble, imagined rollouts and (later) the socnav-modelserver process.
if(Torch_FOUND)
# --- world model ---
add_library(socnav_world_model STATIC ego_motion.cc world_model.cc lean_map_net.cc reference_map_net.cc
                                      early_stop.cc ensemble.cc rollout.cc angle_range_lstm.cc
                                      map_metrics.cc)
target_include_directories(socnav_world_model PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_world_model PUBLIC socnav_sim_core socnav_sim_encoders
                                                ${TORCH_LIBRARIES})
target_precompile_headers(socnav_world_model PRIVATE <torch/torch.h>)
# --- end world model ---
endif()

# --- modelserver process ---
# Fig. 5 PNGs of the learned model (OpenCV, no LibTorch).
add_library(socnav_modelserver_figure STATIC model_figure.cc)
target_include_directories(socnav_modelserver_figure PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(socnav_modelserver_figure SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(socnav_modelserver_figure PRIVATE ${OpenCV_LIBS})
if(Torch_FOUND)
# Env samples as training rows, training, checkpoints, imagined items (DDS-free).
add_library(socnav_modelserver STATIC dataset.cc imagined_items.cc actor_policy.cc checkpoint.cc
                                      model_server_core.cc)
target_link_libraries(socnav_modelserver PUBLIC socnav_world_model socnav_replay socnav_bundle
                                                socnav_signing socnav_policy
                                                socnav_modelserver_figure)
target_precompile_headers(socnav_modelserver PRIVATE <torch/torch.h>)
# The DDS loop (replay client, policy weights, Stats) and the socnav-modelserver executable.
add_library(socnav_modelserver_dds STATIC dds_model_server.cc)
target_link_libraries(socnav_modelserver_dds PUBLIC socnav_modelserver socnav_replay_client
                                                    socnav_weights socnav_dds spdlog::spdlog)
target_precompile_headers(socnav_modelserver_dds PRIVATE <torch/torch.h>)
add_executable(socnav-modelserver socnav_modelserver_main.cc)
target_link_libraries(socnav-modelserver PRIVATE socnav_modelserver_dds socnav_process)
endif()
# --- end modelserver process ---

# --- prediction study ---
# The paper's Table I from a replay log (obstacle-map world models vs the angle-range LSTM) and
# the socnav-predict executable.
if(Torch_FOUND)
add_library(socnav_prediction_study STATIC prediction_study.cc)
target_link_libraries(socnav_prediction_study PUBLIC socnav_modelserver socnav_world_model
                                                     socnav_replay PRIVATE fmt::fmt)
target_precompile_headers(socnav_prediction_study PRIVATE <torch/torch.h>)
add_executable(socnav-predict socnav_predict_main.cc)
target_link_libraries(socnav-predict PRIVATE socnav_prediction_study socnav_process)
endif()
# --- end prediction study ---
