# TD3 and the socnav-learner process.
if(Torch_FOUND)
# --- td3 ---
add_library(socnav_td3 STATIC td3.cc flat_parameters.cc)
target_include_directories(socnav_td3 PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_td3 PUBLIC socnav_policy)
# --- end td3 ---
endif()

# --- plots ---
# Line charts with bands (learning_curve.png, the paper report's Fig. 6); no LibTorch.
add_library(socnav_plot STATIC plot.cc)
target_include_directories(socnav_plot PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(socnav_plot SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(socnav_plot PUBLIC ${OpenCV_LIBS} PRIVATE fmt::fmt)
# --- end plots ---

# --- learner process ---
# Batch assembly, checkpoints, evaluation, TensorBoard scalars and the training core (DDS-free,
# LibTorch); the mixed sampler over replay replies; the socnav-learner executable; socnav-eval,
# which evaluates a checkpoint with the same evaluation code; socnav-paper-report, Table II and
# Fig. 6 over the paper harness's runs (bench/paper/run_all.sh).
if(Torch_FOUND)
add_library(socnav_learner STATIC batch_split.cc batch_assembly.cc checkpoint.cc
                                  checkpoint_eval.cc evaluation.cc eval_report.cc learner.cc
                                  mixed_sampler.cc tensorboard_sink.cc)
target_link_libraries(socnav_learner PUBLIC socnav_td3 socnav_bundle socnav_signing socnav_replay
                                     socnav_sim spdlog::spdlog PRIVATE socnav_plot
                                     socnav_tensorboard fmt::fmt ${OpenCV_LIBS})
target_include_directories(socnav_learner SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_precompile_headers(socnav_learner PRIVATE <torch/torch.h>)

add_library(socnav_paper_report STATIC paper_report.cc)
target_link_libraries(socnav_paper_report PUBLIC socnav_learner socnav_plot PRIVATE fmt::fmt)

add_executable(socnav-paper-report socnav_paper_report_main.cc)
target_link_libraries(socnav-paper-report PRIVATE socnav_paper_report socnav_process)

# The DDS adapter: Learner and MixedSampler over the replay client, weights and Stats publishers.
add_library(socnav_learner_dds STATIC dds_learner.cc)
target_link_libraries(socnav_learner_dds PUBLIC socnav_learner socnav_replay_client socnav_weights
                                         socnav_dds spdlog::spdlog)

add_executable(socnav-learner socnav_learner_main.cc)
target_link_libraries(socnav-learner PRIVATE socnav_learner_dds socnav_process)

add_executable(socnav-eval socnav_eval_main.cc)
target_link_libraries(socnav-eval PRIVATE socnav_learner socnav_process)
endif()
# --- end learner process ---
