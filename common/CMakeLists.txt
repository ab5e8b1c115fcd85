# Config loading and validation, tensor bundles, the policy networks, DDS wrappers.
# socnav_common: config loading and the malloc settings every process and benchmark applies.
add_library(socnav_common STATIC config_loader.cc malloc_tuning.cc schedule.cc text_file.cc)
target_include_directories(socnav_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_common PUBLIC socnav_idl_proto fmt::fmt)

# LibTorch pieces live in their own libraries so that sim and DDS code never pull in torch.
if(Torch_FOUND)
# --- tensor bundles ---
# CRC-32 comes from zlib (zlib1g-dev, already in deploy/setup.sh).
find_package(ZLIB REQUIRED)
add_library(socnav_bundle STATIC tensor_bundle.cc)
target_include_directories(socnav_bundle PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_bundle PUBLIC socnav_idl_proto ${TORCH_LIBRARIES}
                      PRIVATE ZLIB::ZLIB fmt::fmt)
# --- end tensor bundles ---

# --- sparse first layer ---
# at::parallel_for is inline OpenMP: without -fopenmp in this TU it silently runs on one thread.
find_package(OpenMP)
add_library(socnav_sparse_conv STATIC sparse_conv3d.cc)
target_include_directories(socnav_sparse_conv PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_sparse_conv PUBLIC ${TORCH_LIBRARIES})
if(OpenMP_CXX_FOUND)
  target_link_libraries(socnav_sparse_conv PRIVATE OpenMP::OpenMP_CXX)
endif()
# --- end sparse first layer ---

# --- policy networks ---
add_library(socnav_policy STATIC policy_net.cc compute.cc conv_leaky_pool3d.cc)
target_link_libraries(socnav_policy PUBLIC socnav_common socnav_sim_core socnav_sparse_conv
                                           ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS})
# conv_leaky_pool3d.cc runs at::parallel_for (see the sparse first layer above).
if(OpenMP_CXX_FOUND)
  target_link_libraries(socnav_policy PRIVATE OpenMP::OpenMP_CXX)
endif()
# --- end policy networks ---
endif()

# --- dds wrappers ---
# Thin RAII over the Cyclone DDS C API, QoS profiles, config XML, StepRecord codec; no LibTorch.
add_library(socnav_dds STATIC dds/cyclone_config.cc dds/security.cc dds/step_codec.cc
                              dds/dds_error.cc dds/participant.cc dds/qos.cc dds/reader_core.cc
                              dds/matching.cc dds/open_domain.cc dds/stats_publisher.cc)
target_include_directories(socnav_dds PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_dds PUBLIC socnav_idl_dds socnav_common CycloneDDS::ddsc
                      PRIVATE fmt::fmt spdlog::spdlog)
# --- end dds wrappers ---

# --- policy weights ---
# PolicyWeights over DDS: verify (wire CRC-32, Ed25519 signature under DDS Security, architecture,
# bundle), restore into a standby actor network on a loader thread, publish from the learner.
# Ed25519 comes from OpenSSL 3 (libssl-dev, in deploy/setup.sh).
if(Torch_FOUND)
find_package(ZLIB REQUIRED)
find_package(OpenSSL REQUIRED)
add_library(socnav_signing STATIC weights_signature.cc)
target_link_libraries(socnav_signing PUBLIC socnav_bundle PRIVATE fmt::fmt OpenSSL::Crypto)
add_library(socnav_weights STATIC policy_weights.cc)
target_link_libraries(socnav_weights PUBLIC socnav_policy socnav_bundle socnav_signing socnav_dds
                                            spdlog::spdlog PRIVATE ZLIB::ZLIB fmt::fmt)
target_precompile_headers(socnav_weights PRIVATE <torch/torch.h>)
endif()
# --- end policy weights ---

# --- monitor ---
# Latest Stats per process and recent EpisodeResults: live table and CSV (DDS-free), plus the
# socnav-monitor executable that feeds them from DDS.
add_library(socnav_monitor STATIC monitor/monitor_state.cc monitor/monitor_render.cc
                                  monitor/csv_sink.cc monitor/from_wire.cc)
target_link_libraries(socnav_monitor PUBLIC socnav_dds PRIVATE fmt::fmt)
add_executable(socnav-monitor monitor/socnav_monitor_main.cc)
target_link_libraries(socnav-monitor PRIVATE socnav_monitor socnav_process spdlog::spdlog)
# --- end monitor ---

# --- process support ---
# What every process main shares: options, config, domain, stop signals, exit codes.
add_library(socnav_process STATIC process/process_main.cc)
target_link_libraries(socnav_process PUBLIC socnav_dds CLI11::CLI11)
# --- end process support ---
