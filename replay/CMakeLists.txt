# Replay tables, samplers, rate limiter, segment log (DDS-free); later the socnav-replay process.
# --- replay library ---
# CRC-32 comes from zlib (zlib1g-dev, already in deploy/setup.sh).
find_package(ZLIB REQUIRED)
add_library(socnav_replay STATIC
  env_table.cc episode_store.cc fifo_sampler.cc imagined_codec.cc model_table.cc rate_limiter.cc
  reorder_buffer.cc replay_service.cc sample.cc sample_batch.cc sampler.cc segment_log.cc
  step_record_codec.cc table.cc uniform_sampler.cc)
target_include_directories(socnav_replay PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(socnav_replay PUBLIC socnav_sim_encoders socnav_common ZLIB::ZLIB)
# --- end replay library ---

# --- replay process ---
# The DDS adapter around ReplayService and the socnav-replay executable.
add_library(socnav_replay_dds STATIC dds_replay_server.cc policy_version_watch.cc)
target_link_libraries(socnav_replay_dds PUBLIC socnav_replay socnav_dds spdlog::spdlog)
add_executable(socnav-replay socnav_replay_main.cc)
target_link_libraries(socnav-replay PRIVATE socnav_replay_dds socnav_process)
# --- end replay process ---

# --- replay client ---
# The learner's and the modelserver's side: sample requests and replies, imagined inserts.
add_library(socnav_replay_client STATIC replay_client.cc)
target_link_libraries(socnav_replay_client PUBLIC socnav_replay_dds)
# --- end replay client ---
