# Google Benchmark suites, one binary per area; names stay put (DESIGN.md §9). Each area adds its
# sources with target_sources in its block. socnav_bench_main is their shared main: it applies the
# processes' malloc settings (common/process/malloc_tuning.h) so benchmarks time what the processes run.
add_library(socnav_bench_main STATIC bench_main.cc)
target_link_libraries(socnav_bench_main PUBLIC benchmark::benchmark socnav_common socnav_malloc
                                         PRIVATE socnav_build_info)

add_executable(socnav_bench_sim sim_step_bench.cc)
target_link_libraries(socnav_bench_sim PRIVATE socnav_bench_main)

# --- world (Bullet) ---
target_link_libraries(socnav_bench_sim PRIVATE socnav_sim_world)
# --- end world ---

# --- encoders ---
target_sources(socnav_bench_sim PRIVATE encoders_bench.cc)
target_link_libraries(socnav_bench_sim PRIVATE socnav_sim_encoders)
# --- end encoders ---

# --- pedestrians ---
target_sources(socnav_bench_sim PRIVATE orca_bench.cc)
target_link_libraries(socnav_bench_sim PRIVATE socnav_sim_pedestrians)
# --- end pedestrians ---

if(Torch_FOUND)
# Learning benchmarks: BM_PolicyInference, BM_TD3Update (socnav_bench_learn), BM_WorldModelTrain,
# BM_WorldModelRollout (socnav_bench_model), the sparse first layer against torch::conv3d.
# --- learn ---
add_executable(socnav_bench_learn learn_bench.cc)
target_link_libraries(socnav_bench_learn PRIVATE socnav_bench_main socnav_td3)
target_compile_definitions(socnav_bench_learn PRIVATE SOCNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# socnav-td3-profile: operator profile of one TD3 update (docs/results/learner-speed/).
add_executable(socnav-td3-profile td3_profile_main.cc op_profile.cc)
target_link_libraries(socnav-td3-profile PRIVATE socnav_td3 socnav_common socnav_malloc socnav_build_info fmt::fmt CLI11::CLI11)
# --- end learn ---

# --- sparse first layer ---
add_executable(socnav_bench_sparse sparse_conv3d_bench.cc)
target_link_libraries(socnav_bench_sparse PRIVATE socnav_bench_main socnav_sparse_conv)
# --- end sparse first layer ---

# --- model ---
add_executable(socnav_bench_model model_bench.cc)
target_link_libraries(socnav_bench_model PRIVATE socnav_bench_main socnav_world_model socnav_policy)
# --- end model ---
endif()

# --- dds ---
# BM_TransitionThroughput (in-process) and socnav_dds_perf (two processes); bench/dds_vs_ddsperf.sh
# runs both next to ddsperf at the same sample size.
add_executable(socnav_bench_dds dds_bench.cc)
target_link_libraries(socnav_bench_dds PRIVATE socnav_bench_main socnav_dds)
add_executable(socnav_dds_perf dds_perf_main.cc)
target_link_libraries(socnav_dds_perf PRIVATE socnav_dds socnav_malloc socnav_build_info CLI11::CLI11)
# --- end dds ---

# --- actor bench ---
# BM_ActorStep: the real ActorLoop with batched inference of the default policy, without DDS.
if(Torch_FOUND)
add_executable(socnav_bench_actor actor_bench.cc)
target_link_libraries(socnav_bench_actor PRIVATE socnav_bench_main socnav_actor)
endif()
# --- end actor bench ---

# --- replay ---
add_executable(socnav_bench_replay replay_bench.cc)
target_link_libraries(socnav_bench_replay PRIVATE socnav_bench_main socnav_replay)
# --- end replay ---

# --- weights broadcast ---
# socnav_weights_perf (robot node | weights publisher, two processes); bench/weights_broadcast.sh
# runs it next to ddsperf's ping/pong at the same sample size.
if(Torch_FOUND)
add_executable(socnav_weights_perf weights_perf_main.cc)
target_link_libraries(socnav_weights_perf PRIVATE socnav_robot socnav_malloc socnav_build_info
                                                  CLI11::CLI11)
endif()
# --- end weights broadcast ---

# --- soak plot ---
# socnav-soak-plot: bench/soak.sh's soak.png (resident memory and throughput per process against
# time) from its soak.csv; no DDS, no LibTorch.
add_executable(socnav-soak-plot soak_plot_main.cc)
target_link_libraries(socnav-soak-plot PRIVATE socnav_plot socnav_build_info fmt::fmt CLI11::CLI11)
# --- end soak plot ---
