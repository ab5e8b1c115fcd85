# TD3 and the socnav-learner process.
if(Torch_FOUND)
# --- td3 ---
add_library(socnav_td3 STATIC td3.cc)
target_include_directories(socnav_td3 PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_td3 PUBLIC socnav_policy)
# --- end td3 ---
endif()

# --- learner process ---
# Batch assembly, checkpoints, evaluation and the training core (DDS-free, LibTorch); the mixed
# sampler over replay replies; the socnav-learner executable; socnav-eval, which evaluates a
# checkpoint with the same evaluation code.
if(Torch_FOUND)
add_library(socnav_learner STATIC batch_split.cc batch_assembly.cc checkpoint.cc
                                  checkpoint_eval.cc evaluation.cc eval_report.cc learner.cc)
target_link_libraries(socnav_learner PUBLIC socnav_td3 socnav_bundle socnav_signing socnav_replay
                                     socnav_sim spdlog::spdlog PRIVATE fmt::fmt ${OpenCV_LIBS})
target_include_directories(socnav_learner SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_precompile_headers(socnav_learner PRIVATE <torch/torch.h>)

add_library(socnav_learner_sampler STATIC mixed_sampler.cc)
target_link_libraries(socnav_learner_sampler PUBLIC socnav_learner socnav_replay_client)

add_executable(socnav-learner socnav_learner_main.cc)
target_link_libraries(socnav-learner PRIVATE socnav_learner_sampler socnav_weights socnav_process)

add_executable(socnav-eval socnav_eval_main.cc)
target_link_libraries(socnav-eval PRIVATE socnav_learner socnav_process)
endif()
# --- end learner process ---
