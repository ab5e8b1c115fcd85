# What every part shares, one folder per job (docs/ARCHITECTURE.md §6): common/ itself holds config
# loading, Algorithm 1's schedule, the transition record and whole-file text I/O; nn/ the networks
# and kernels; weights/ tensor bundles, signatures and the weights broadcast; dds/ the DDS wrappers;
# process/ what every process main shares; tensorboard/ TensorBoard's event files.
add_library(socnav_common STATIC config_loader.cc config_field.cc schedule.cc text_file.cc)
target_include_directories(socnav_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_common PUBLIC socnav_idl_proto fmt::fmt)
# Config fields for scripts (deploy/, bench/): socnav-config --config F --print-field PATH.
add_executable(socnav-config socnav_config_main.cc)
target_link_libraries(socnav-config PRIVATE socnav_common socnav_build_info CLI11::CLI11)

# Provenance: the commit and build of each binary (--version, every process's first log line).
# The values header is rewritten at every build (only when they change), not at configure time.
get_filename_component(SOCNAV_BUILD_FOLDER "${CMAKE_BINARY_DIR}" NAME)
add_custom_target(socnav_build_info_values
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/common/build_info_values.h
          -DVERSION=${PROJECT_VERSION} "-DPRESET=${SOCNAV_BUILD_FOLDER} (${CMAKE_BUILD_TYPE})"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/build_info.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/common/build_info_values.h
  COMMENT "build info: commit of ${PROJECT_SOURCE_DIR}"
  VERBATIM)
add_library(socnav_build_info STATIC build_info.cc)
add_dependencies(socnav_build_info socnav_build_info_values)
target_include_directories(socnav_build_info PUBLIC ${PROJECT_SOURCE_DIR}
                           PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(socnav_build_info PUBLIC CLI11::CLI11 PRIVATE fmt::fmt)

# The malloc settings every process and benchmark applies (DDS-free, so benchmarks link it alone).
add_library(socnav_malloc STATIC process/malloc_tuning.cc)
target_include_directories(socnav_malloc PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_malloc PUBLIC ${CMAKE_DL_LIBS})  # dlsym: is jemalloc the malloc

# LibTorch pieces live in their own libraries so that sim and DDS code never pull in torch.
if(Torch_FOUND)
# --- tensor bundles ---
# CRC-32 comes from zlib (zlib1g-dev, already in deploy/setup.sh).
find_package(ZLIB REQUIRED)
add_library(socnav_bundle STATIC weights/tensor_bundle.cc)
target_include_directories(socnav_bundle PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_bundle PUBLIC socnav_idl_proto ${TORCH_LIBRARIES}
                      PRIVATE ZLIB::ZLIB fmt::fmt)
# --- end tensor bundles ---

# --- sparse first layer ---
# at::parallel_for is inline OpenMP: without -fopenmp in this TU it silently runs on one thread.
find_package(OpenMP)
add_library(socnav_sparse_conv STATIC nn/sparse_conv3d.cc)
target_include_directories(socnav_sparse_conv PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_sparse_conv PUBLIC ${TORCH_LIBRARIES})
if(OpenMP_CXX_FOUND)
  target_link_libraries(socnav_sparse_conv PRIVATE OpenMP::OpenMP_CXX)
endif()
# --- end sparse first layer ---

# --- policy networks ---
add_library(socnav_policy STATIC nn/policy_net.cc nn/compute.cc nn/conv_leaky_pool3d.cc)
target_link_libraries(socnav_policy PUBLIC socnav_common socnav_sparse_conv
                                           ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS})
# conv_leaky_pool3d.cc runs at::parallel_for (see the sparse first layer above).
if(OpenMP_CXX_FOUND)
  target_link_libraries(socnav_policy PRIVATE OpenMP::OpenMP_CXX)
endif()
# --- end policy networks ---
endif()

# --- dds wrappers ---
# Thin RAII over the Cyclone DDS C API, QoS profiles, config XML, the wire codec (TransitionBatch),
# ROS 2's wire types and topic names; no LibTorch.
add_library(socnav_dds STATIC dds/cyclone_config.cc dds/security.cc dds/wire_codec.cc
                              dds/dds_error.cc dds/participant.cc dds/qos.cc dds/reader_core.cc
                              dds/matching.cc dds/open_domain.cc dds/stats_publisher.cc
                              dds/ros2_topics.cc)
target_include_directories(socnav_dds PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_dds PUBLIC socnav_idl_dds socnav_idl_ros2 socnav_common
                                        CycloneDDS::ddsc PRIVATE fmt::fmt spdlog::spdlog)
# --- end dds wrappers ---

# --- policy weights ---
# PolicyWeights over DDS: verify (wire CRC-32, Ed25519 signature under DDS Security, architecture,
# bundle), restore into a standby actor network on a loader thread, publish from the learner.
# Ed25519 comes from OpenSSL 3 (libssl-dev, in deploy/setup.sh).
if(Torch_FOUND)
find_package(ZLIB REQUIRED)
find_package(OpenSSL REQUIRED)
add_library(socnav_signing STATIC weights/weights_signature.cc)
target_link_libraries(socnav_signing PUBLIC socnav_bundle PRIVATE fmt::fmt OpenSSL::Crypto)
add_library(socnav_weights STATIC weights/policy_weights.cc)
target_link_libraries(socnav_weights PUBLIC socnav_policy socnav_bundle socnav_signing socnav_dds
                                            spdlog::spdlog PRIVATE ZLIB::ZLIB fmt::fmt)
target_precompile_headers(socnav_weights PRIVATE <torch/torch.h>)
endif()
# --- end policy weights ---

# --- tensorboard ---
# TensorBoard event files (idl/tensorboard.proto in TFRecord framing with masked CRC-32C): the
# writer a process owns and the reader the tests check them with; no LibTorch, no DDS.
add_library(socnav_tensorboard STATIC tensorboard/crc32c.cc tensorboard/tfrecord.cc
                                      tensorboard/event_writer.cc tensorboard/event_reader.cc)
target_link_libraries(socnav_tensorboard PUBLIC socnav_common socnav_idl_proto PRIVATE fmt::fmt)
# --- end tensorboard ---

# --- process support ---
# What every process main shares: options, config, domain, stop signals, exit codes.
add_library(socnav_process STATIC process/process_main.cc)
target_link_libraries(socnav_process PUBLIC socnav_dds socnav_malloc socnav_build_info CLI11::CLI11)
# A control thread's real-time class and locked memory (DDS-free).
add_library(socnav_realtime STATIC process/realtime.cc)
target_include_directories(socnav_realtime PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_realtime PRIVATE fmt::fmt)
# --- end process support ---
